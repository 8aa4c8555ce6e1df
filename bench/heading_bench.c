/* Bench image: the 9-axis update (the 6-axis update of bench/motion_table.h at 1 kHz, and on every 10th sample a
 * magnetometer sample at 100 Hz into the heading module) between bench_mark() pairs, both twins, after 2 s to
 * settle; NS = 2000 updates (200 magnetometer samples). The field is the Earth's (48 uT, dip 65 deg) seen through
 * the filter's own attitude (computed outside the marks), so the undisturbed path (reference learning, heading
 * correction, the bias term) is the one measured: default settings but for new_field_first_us (0.2 s instead of
 * 5 s) and tau_mag_us (1 s instead of 9 s), so that the field is accepted and the fast start over within the
 * settling time (neither value changes a sample's work);
 * the 9-axis quaternion (imuq_heading_get_quat_*) is counted on its own. */
#include "bench_mark.h"
#include "imuq/imuq.h"
#include "motion_table.h"

#define NS 2000
#define SETTLE 2000
#define MAG_EVERY 10
volatile imuq_quat_q16_t out_q16;
volatile imuq_quat_f32_t out_f32;
static imuq_ahrs_q16_t fq;
static imuq_heading_q16_t hq;
static imuq_ahrs_f32_t ff;
static imuq_heading_f32_t hf;

static imuq_raw_t sample(int i) { return imuq_raw_from_counts(motion_table[i % MOTION_N]); }

/* the Earth's field in body axes of the filter's attitude (uT, Q16): R^T m_e */
static imuq_vec3_q16_t field_q16(void)
{
    imuq_vec3_q16_t me = {0, 1329634, -2851232}; /* 48 uT: (0, cos 65, -sin 65) x 48 x 2^16 */
    return imuq_quat_rotate_q16(imuq_quat_conj_q16(imuq_ahrs_get_quat_q16(&fq)), me);
}
static imuq_vec3_f32_t field_f32(void)
{
    imuq_vec3_f32_t me = {0.0f, 20.2856f, -43.5032f};
    return imuq_quat_rotate_f32(imuq_quat_conj_f32(imuq_ahrs_get_quat_f32(&ff)), me);
}

int main(void)
{
    int i;
    imuq_heading_settings_t hs = imuq_heading_settings_default_value;
    hs.new_field_first_us = 200000u;
    hs.tau_mag_us = 1000000u;
    imuq_ahrs_init_q16(&fq, NULL);
    imuq_heading_init_q16(&hq, &hs);
    imuq_ahrs_init_f32(&ff, NULL);
    imuq_heading_init_f32(&hf, &hs);
    for (i = 0; i < SETTLE; i++) {
        imuq_raw_t r = sample(i);
        uint32_t dt = i ? 1000u : 0u;
        imuq_ahrs_update_raw_q16(&fq, r, dt);
        imuq_ahrs_update_raw_f32(&ff, r, dt);
        if (i % MAG_EVERY == 0) {
            imuq_heading_update_q16(&hq, &fq, field_q16(), 10000u);
            imuq_heading_update_f32(&hf, &ff, field_f32(), 10000u);
        }
    }
    bench_mark(0); bench_mark(1); /* id 0: marker overhead */
    for (i = SETTLE; i < SETTLE + NS; i++) {
        imuq_raw_t r = sample(i);
        const int has_mag = i % MAG_EVERY == 0;
        imuq_vec3_q16_t m = field_q16();
        bench_mark(10000u + (uint32_t)(i - SETTLE));
        imuq_ahrs_update_raw_q16(&fq, r, 1000u);
        if (has_mag) imuq_heading_update_q16(&hq, &fq, m, 10000u);
        bench_mark(1);
        bench_mark(20000u + (uint32_t)(i - SETTLE));
        out_q16 = imuq_heading_get_quat_q16(&hq, &fq);
        bench_mark(1);
    }
    bench_mark(2);
    for (i = SETTLE; i < SETTLE + NS; i++) {
        imuq_raw_t r = sample(i);
        const int has_mag = i % MAG_EVERY == 0;
        imuq_vec3_f32_t m = field_f32();
        bench_mark(30000u + (uint32_t)(i - SETTLE));
        imuq_ahrs_update_raw_f32(&ff, r, 1000u);
        if (has_mag) imuq_heading_update_f32(&hf, &ff, m, 10000u);
        bench_mark(1);
        bench_mark(40000u + (uint32_t)(i - SETTLE));
        out_f32 = imuq_heading_get_quat_f32(&hf, &ff);
        bench_mark(1);
    }
    bench_mark(3);
    out_q16.x = (int32_t)imuq_heading_get_flags_q16(&hq);
    out_f32.x = (float)imuq_heading_get_flags_f32(&hf);
    bench_mark(99);
    return 0;
}
