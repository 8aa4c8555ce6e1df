/* Private: high-precision (Q30) trigonometry cores shared by q16.c and quat_q16.c, and the small-integer
 * quaternion product the filter's modules share. */
#ifndef IMUQ_Q16_INTERNAL_H
#define IMUQ_Q16_INTERNAL_H

#include <stdint.h>

#define IMUQ_Q30_ONE ((int64_t)1 << 30)

/* sin and cos of an angle given in Q46 radians (any int64 with |x| < 2^62), as Q30, error < 2^-29. */
void imuq_sincos_q46(int64_t x_q46, int64_t *sin_q30, int64_t *cos_q30);
/* atan(num/den) for magnitudes num, den < 2^33, in [0, pi/2] as Q30; (0, 0) gives 0. */
int64_t imuq_atan_ratio_q30(uint64_t num, uint64_t den);
/* atan2 of signed magnitudes (|y|, |x| < 2^33) in (-pi, pi] as Q30. */
int64_t imuq_atan2_q30(int64_t y, int64_t x);

/* The Hamilton product a (x) b of small-integer quaternions, exact in 32 bits: for |a| |b| < 2^31 (e.g. two
 * near-unit quaternions in Q15) every partial sum is below 2^31 by Cauchy-Schwarz, so no rounding and no order
 * dependence; p may not alias a or b. */
void imuq_qmul_i32(const int32_t a[4], const int32_t b[4], int32_t p[4]);
/* The Hamilton product's table: (a (x) b)[i] = sum over k of t[2] a[t[0]] b[t[1]], t = imuq_qmul_table[i][k]. */
extern const signed char imuq_qmul_table[4][4][3];

#endif
