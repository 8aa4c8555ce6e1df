/* ImuqStream: an MPU-6050 on Wire -> imuq's Q16 attitude filter -> imuq's wire protocol on Serial.
 *
 * Wiring (GY-521 breakout): VCC 5V (the breakout's regulator), GND, SDA to A4 (Uno) / 20 (Mega), SCL to A5 / 21,
 * INT to pin 2, AD0 to GND (address 0x68).
 *
 * On the computer, with the host tool (pip install ./host):
 *   imuq stream /dev/ttyACM0 --baud 500000                 live attitude, rates, drops
 *   imuq log /dev/ttyACM0 --baud 500000 --raw -o flight.csv --duration 60
 *   imuq replay flight.raw.csv -o est.csv                  the board's filter again, bit for bit
 *   imuq view /dev/ttyACM0 --baud 500000                   the attitude in 3D in a web page
 *
 * 50 samples per second, boot gyro calibration (keep the board still for the first second). The code is the
 * imuq firmware's application (HELLO, RAW, ORIENTATION, STATUS frames; imuq send commands), so the sketch is one
 * call. It needs the Q16 filter's ~40 KB of flash: an ATmega2560 (Mega) or larger; on an Uno (32 KB) use
 * ImuqRollPitchYaw. */
#include <imuq_device.h>

void setup()
{
    imuq_device_run(); /* does not return */
}

void loop()
{
}
