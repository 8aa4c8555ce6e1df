/* ImuqRollPitchYaw: an MPU-6050 on Wire, imuq's float attitude filter, roll/pitch/yaw in degrees on Serial
 * (115200 baud) ten times a second. The float twin is the one that fits an Uno's 32 KB beside Wire and Serial
 * (the Q16 twin needs ~40 KB of AVR code: ImuqStream on a Mega).
 *
 * Wiring (GY-521 breakout): VCC 5V, GND, SDA to A4 (Uno) / 20 (Mega), SCL to A5 / 21, AD0 to GND (0x68).
 * Keep the board still for the first seconds: the filter learns the gyro's bias at rest. */
#include <Wire.h>
#include <imuq.h>

static const uint8_t MPU = 0x68;
static imuq_ahrs_f32_t filter; /* caller-allocated state: no heap */
static uint32_t last_us;
static uint8_t count;
static bool have_last;

static bool mpu_write(uint8_t reg, uint8_t v)
{
    Wire.beginTransmission(MPU);
    Wire.write(reg);
    Wire.write(v);
    return Wire.endTransmission() == 0;
}

/* 14 bytes from ACCEL_XOUT_H: ax ay az temp gx gy gz, big-endian */
static bool mpu_read(int16_t counts[6])
{
    uint8_t b[14];
    Wire.beginTransmission(MPU);
    Wire.write(0x3B);
    if (Wire.endTransmission(false) != 0 || Wire.requestFrom(MPU, (uint8_t)14) != 14) return false;
    for (uint8_t i = 0; i < 14; i++) b[i] = (uint8_t)Wire.read();
    for (uint8_t i = 0; i < 3; i++) {
        counts[i] = (int16_t)((uint16_t)b[2 * i] << 8 | b[2 * i + 1]);         /* accel */
        counts[3 + i] = (int16_t)((uint16_t)b[8 + 2 * i] << 8 | b[9 + 2 * i]); /* gyro */
    }
    return true;
}

/* an angle in rad as degrees with one decimal, by integer printing (Print's float printing would not fit an Uno
 * beside the filter) */
static void print_deg(float rad)
{
    const float t = rad * 572.957795f; /* tenths of a degree */
    long d = (long)(t < 0.0f ? t - 0.5f : t + 0.5f);
    if (d < 0) {
        Serial.print('-');
        d = -d;
    }
    Serial.print(d / 10);
    Serial.print('.');
    Serial.print((char)('0' + d % 10));
}

void setup()
{
    Serial.begin(115200);
    Wire.begin();
    Wire.setClock(400000UL);
    delay(100); /* the MPU-6050's start-up time */
    /* wake on the gyro's PLL, 100 Hz (1 kHz / (1 + 9)), DLPF 44 Hz, +-2000 dps, +-16 g: the filter's default
     * ranges (imuq_ahrs_settings_t gyro_range / accel_range) */
    if (!(mpu_write(0x6B, 0x01) && mpu_write(0x19, 9) && mpu_write(0x1A, 3) && mpu_write(0x1B, 0x18) &&
          mpu_write(0x1C, 0x18))) {
        Serial.println(F("# no MPU-6050 at 0x68"));
    }
    imuq_ahrs_init_f32(&filter, NULL);
    Serial.println(F("roll,pitch,yaw"));
}

void loop()
{
    int16_t c[6];
    const uint32_t now = micros();
    if (have_last && (uint32_t)(now - last_us) < 10000UL) return;
    if (!mpu_read(c)) return;
    imuq_ahrs_update_raw_f32(&filter, imuq_raw_from_counts(c), have_last ? now - last_us : 0);
    last_us = now;
    have_last = true;
    if (++count >= 10) {
        const imuq_vec3_f32_t e = imuq_ahrs_get_euler_f32(&filter);
        count = 0;
        print_deg(e.x);
        Serial.print(',');
        print_deg(e.y);
        Serial.print(',');
        print_deg(e.z);
        Serial.println();
    }
}
