/* Bench image: 6-axis filter updates between bench_mark() pairs on bench/motion_table.h (a consistent sway of
 * +-15 deg at 5 Hz, up to 470 deg/s, 1 kHz, 2000 dps / 16 g counts), after 0.6 s to settle: NS samples are 2 s,
 * twenty estimator blocks and a hundred inclination blocks at the defaults (100 ms, 20 ms), so the mean includes
 * every phase's share and the max is the costliest step of their deferred work. Each count is the update alone (from
 * its mark to the next, less one mark's cost): reading and converting the table is not counted. Four entries:
 * Q16 from counts and from rate25 / Q16 g, float from counts and from rad/s / g. */
#include "bench_mark.h"
#include "imuq/imuq.h"
#include "motion_table.h"

#define NS 2000
#define SETTLE 600
volatile imuq_quat_q16_t out_q16;
volatile imuq_quat_f32_t out_f32;
static imuq_ahrs_q16_t fq, fqs;
static imuq_ahrs_f32_t ff, fs;

static imuq_raw_t sample(int i) { return imuq_raw_from_counts(motion_table[i % MOTION_N]); }
static imuq_rate25_t gyro25(imuq_raw_t r) { return imuq_gyro_raw_to_rate25(r, IMUQ_GYRO_2000DPS); }
static imuq_vec3_q16_t accel_q16(imuq_raw_t r) { return imuq_accel_raw_to_g_q16(r, IMUQ_ACCEL_16G); }
static imuq_vec3_f32_t gyro_si(imuq_raw_t r) { return imuq_gyro_raw_to_rads_f32(r, IMUQ_GYRO_2000DPS); }
static imuq_vec3_f32_t accel_g(imuq_raw_t r)
{
    imuq_vec3_f32_t a;
    a.x = (float)r.ax / 2048.0f; a.y = (float)r.ay / 2048.0f; a.z = (float)r.az / 2048.0f;
    return a;
}

int main(void)
{
    int i;
    imuq_ahrs_init_q16(&fq, NULL);
    imuq_ahrs_init_q16(&fqs, NULL);
    imuq_ahrs_init_f32(&ff, NULL);
    imuq_ahrs_init_f32(&fs, NULL);
    for (i = 0; i < SETTLE; i++) {
        imuq_raw_t r = sample(i);
        uint32_t dt = i ? 1000u : 0u;
        imuq_ahrs_update_raw_q16(&fq, r, dt);
        imuq_ahrs_update_q16(&fqs, gyro25(r), accel_q16(r), dt);
        imuq_ahrs_update_raw_f32(&ff, r, dt);
        imuq_ahrs_update_f32(&fs, gyro_si(r), accel_g(r), dt);
    }
    bench_mark(0); bench_mark(1); /* id 0: marker overhead */
    for (i = SETTLE; i < SETTLE + NS; i++) {
        imuq_raw_t r = sample(i);
        bench_mark(10000u + (uint32_t)(i - SETTLE));
        imuq_ahrs_update_raw_q16(&fq, r, 1000u);
        bench_mark(1); /* the harness's next sample and its conversion are not counted */
    }
    bench_mark(2);
    out_q16 = imuq_ahrs_get_quat_q16(&fq);
    for (i = SETTLE; i < SETTLE + NS; i++) {
        imuq_raw_t r = sample(i);
        imuq_rate25_t g = gyro25(r);
        imuq_vec3_q16_t a = accel_q16(r);
        bench_mark(20000u + (uint32_t)(i - SETTLE));
        imuq_ahrs_update_q16(&fqs, g, a, 1000u);
        bench_mark(1); /* the harness's next sample and its conversion are not counted */
    }
    bench_mark(3);
    out_q16 = imuq_ahrs_get_quat_q16(&fqs);
    for (i = SETTLE; i < SETTLE + NS; i++) {
        imuq_raw_t r = sample(i);
        bench_mark(30000u + (uint32_t)(i - SETTLE));
        imuq_ahrs_update_raw_f32(&ff, r, 1000u);
        bench_mark(1); /* the harness's next sample and its conversion are not counted */
    }
    bench_mark(4);
    out_f32 = imuq_ahrs_get_quat_f32(&ff);
    for (i = SETTLE; i < SETTLE + NS; i++) {
        imuq_raw_t r = sample(i);
        imuq_vec3_f32_t g = gyro_si(r), a = accel_g(r);
        bench_mark(40000u + (uint32_t)(i - SETTLE));
        imuq_ahrs_update_f32(&fs, g, a, 1000u);
        bench_mark(1); /* the harness's next sample and its conversion are not counted */
    }
    bench_mark(5);
    out_f32 = imuq_ahrs_get_quat_f32(&fs);
    bench_mark(99);
    return 0;
}
