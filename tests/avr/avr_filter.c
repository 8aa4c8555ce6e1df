/* AVR test and bench program: the 6-axis filter's four entries (as bench/filter_bench.c) and the Q16 9-axis
 * update (6-axis + heading) one sample at a time through the mailbox; each update alone sits between a START and an END ring (the runner counts its cycles), the
 * conversion of the counts before it. The runner runs the host build on the same samples and compares. */
#include "avr_mailbox_dev.h"

#include "imuq/imuq.h"

/* one twin per image (both do not fit 32 KB of flash): AVR_FILTER_F32 builds the float one; and one filter state
 * for both of its entries (two states, 1.4 KB, beside the stack do not fit the ATmega328P's 2 KB of RAM: the
 * stack grew into the second): each entry's first sample starts it afresh, as the runner's host filters start */
#ifndef AVR_FILTER_F32
static imuq_ahrs_q16_t fq;
#define fqs fq
static imuq_heading_q16_t hh; /* the 9-axis entry's heading, beside fq */
static const imuq_heading_settings_t hs = MB_HEADING_SETTINGS;
#else
static imuq_ahrs_f32_t ff;
#define fs ff
#endif

#ifndef AVR_FILTER_F32
static void put_q16(imuq_quat_q16_t q)
{
    mb[MB_F_Q + 0u] = q.w; mb[MB_F_Q + 1u] = q.x; mb[MB_F_Q + 2u] = q.y; mb[MB_F_Q + 3u] = q.z;
}
#else

typedef union { float f; int32_t i; } bits_t;

static int32_t fbits(float f)
{
    bits_t b;
    b.f = f;
    return b.i;
}

static void put_f32(imuq_quat_f32_t q)
{
    mb[MB_F_Q + 0u] = fbits(q.w); mb[MB_F_Q + 1u] = fbits(q.x);
    mb[MB_F_Q + 2u] = fbits(q.y); mb[MB_F_Q + 3u] = fbits(q.z);
}
#endif

int main(void)
{
    int32_t entry = MB_F_INIT; /* the entry of the last sample */
    mb_announce();
    for (;;) {
        int16_t c[6];
        imuq_raw_t r;
        uint32_t dt, fl = 0;
        int32_t cmd;
        unsigned i;
        mb_ring(MB_RING_NEXT);
        cmd = mb[MB_CMD];
        if (cmd == MB_STOP) break;
        if (cmd != MB_F_INIT && cmd != MB_F_NOP && cmd != entry) { /* a new entry: a fresh filter */
#ifndef AVR_FILTER_F32
            imuq_ahrs_init_q16(&fq, NULL);
            imuq_heading_init_q16(&hh, &hs);
#else
            imuq_ahrs_init_f32(&ff, NULL);
#endif
            entry = cmd;
        }
        for (i = 0; i < 6u; i++) c[i] = (int16_t)mb[MB_F_RAW + i];
        r = imuq_raw_from_counts(c);
        dt = (uint32_t)mb[MB_F_DT];
        switch (cmd) {
#ifndef AVR_FILTER_F32
        case MB_F_INIT:
            imuq_ahrs_init_q16(&fq, NULL);
            imuq_ahrs_init_q16(&fqs, NULL);
            break;
        case MB_F_Q16_RAW:
            mb_ring(MB_RING_START);
            fl = imuq_ahrs_update_raw_q16(&fq, r, dt);
            mb_ring(MB_RING_END);
            put_q16(imuq_ahrs_get_quat_q16(&fq));
            break;
        case MB_F_Q16: {
            const imuq_rate25_t g = imuq_gyro_raw_to_rate25(r, IMUQ_GYRO_2000DPS);
            const imuq_vec3_q16_t a = imuq_accel_raw_to_g_q16(r, IMUQ_ACCEL_16G);
            mb_ring(MB_RING_START);
            fl = imuq_ahrs_update_q16(&fqs, g, a, dt);
            mb_ring(MB_RING_END);
            put_q16(imuq_ahrs_get_quat_q16(&fqs));
            break;
        }
        case MB_F_Q16_MAG: {
            const uint32_t mdt = (uint32_t)mb[MB_F_MDT];
            imuq_vec3_q16_t m;
            m.x = mb[MB_F_MAG]; m.y = mb[MB_F_MAG + 1u]; m.z = mb[MB_F_MAG + 2u];
            mb_ring(MB_RING_START);
            fl = imuq_ahrs_update_raw_q16(&fq, r, dt);
            if (mdt != 0u) (void)imuq_heading_update_q16(&hh, &fq, m, mdt);
            mb_ring(MB_RING_END);
            put_q16(imuq_heading_get_quat_q16(&hh, &fq));
            mb[MB_F_HFLAGS] = (int32_t)imuq_heading_get_flags_q16(&hh);
            break;
        }
#else
        case MB_F_INIT:
            imuq_ahrs_init_f32(&ff, NULL);
            imuq_ahrs_init_f32(&fs, NULL);
            break;
        case MB_F_F32_RAW:
            mb_ring(MB_RING_START);
            fl = imuq_ahrs_update_raw_f32(&ff, r, dt);
            mb_ring(MB_RING_END);
            put_f32(imuq_ahrs_get_quat_f32(&ff));
            break;
        case MB_F_F32: {
            const imuq_vec3_f32_t g = imuq_gyro_raw_to_rads_f32(r, IMUQ_GYRO_2000DPS);
            imuq_vec3_f32_t a;
            a.x = (float)r.ax / 2048.0f; a.y = (float)r.ay / 2048.0f; a.z = (float)r.az / 2048.0f;
            mb_ring(MB_RING_START);
            fl = imuq_ahrs_update_f32(&fs, g, a, dt);
            mb_ring(MB_RING_END);
            put_f32(imuq_ahrs_get_quat_f32(&fs));
            break;
        }
#endif
        case MB_F_NOP: /* the two rings alone: their own cost, taken off every count */
            mb_ring(MB_RING_START);
            mb_ring(MB_RING_END);
            break;
        default:
            break;
        }
        mb[MB_F_FLAGS] = (int32_t)fl;
        mb_ring(MB_RING_RESULT);
    }
    mb_halt();
}
