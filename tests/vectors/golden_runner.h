/* Golden-vector replay: runs every case of golden.c through the Q16 library (integer only, no stdio). */
#ifndef IMUQ_GOLDEN_RUNNER_H
#define IMUQ_GOLDEN_RUNNER_H

#include <stdint.h>

enum golden_op {
    G_Q16_MUL, G_Q16_DIV, G_Q16_SQRT, G_Q16_ADD, G_Q16_SUB, G_Q16_FROM_INT, G_Q16_FROM_FLOAT, G_Q16_TO_FLOAT,
    G_Q16_SIN, G_Q16_COS, G_Q16_ATAN2, G_Q16_ASIN,
    G_QUAT_MUL, G_QUAT_DOT, G_QUAT_NORM, G_QUAT_SCALE, G_QUAT_ROTATE, G_QUAT_MATRIX,
    G_QUAT_NORMALIZE, G_QUAT_INVERSE, G_QUAT_DIV, G_QUAT_AXIS_ANGLE,
    G_MAG_COUNTS_TO_UT, /* in: counts x, y, z, num, den (uint32 bits): imuq_mag_counts_to_ut_q16 */
    G_MAGCAL_APPLY,     /* in: m x, y, z, offset x, y, z, a, b: matrix [[a, b, -b], [b, a, b], [-b, b, a]] */
    G_OP_COUNT
};

/* One case: inputs and the reference output (exact arithmetic, rounded), with the allowed error in LSB
 * (0 = bit for bit). Float inputs/outputs are IEEE-754 bit patterns. */
typedef struct {
    uint8_t op, tol, n_out;
    int32_t in[8];
    int32_t out[9];
} golden_case_t;

extern const golden_case_t golden_cases[];
extern const unsigned golden_case_count;

/* Number of cases whose result is off by more than its tolerance (0 = all pass). */
unsigned golden_run_all(void);
/* FNV-1a digest of every result the library produced: host and device builds must agree bit for bit. */
uint32_t golden_digest(void);

#endif
