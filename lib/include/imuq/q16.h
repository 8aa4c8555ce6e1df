/** @file
 * Q16.16 fixed-point scalar arithmetic: conversions, rounded and saturating mul/div, sqrt and trigonometry.
 *
 * Rounding rule of the whole Q16 path: round to nearest, ties away from zero; results outside the range
 * saturate to IMUQ_Q16_MAX / IMUQ_Q16_MIN (never wrap). All functions are total: no input traps. */
#ifndef IMUQ_Q16_H
#define IMUQ_Q16_H

#include "imuq/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/** A Q16.16 constant from a real constant expression x (|x| < 32768): round(x * 2^16), ties away from zero, at
 * compile time (a constant expression: usable in static initialisers; no float code is emitted). */
#define IMUQ_Q16_C(x) ((imuq_q16_t)((x) >= 0 ? (x) * 65536.0 + 0.5 : (x) * 65536.0 - 0.5))

#define IMUQ_Q16_ONE ((imuq_q16_t)0x00010000)               /**< 1.0 */
#define IMUQ_Q16_MAX ((imuq_q16_t)0x7FFFFFFF)               /**< largest value, 32768 - 2^-16 */
#define IMUQ_Q16_MIN ((imuq_q16_t)(-0x7FFFFFFF - 1))        /**< smallest value, -32768 */
#define IMUQ_Q16_PI IMUQ_Q16_C(3.14159265358979323846)      /**< pi (205887) */
#define IMUQ_Q16_HALF_PI IMUQ_Q16_C(1.57079632679489661923) /**< pi / 2 (102944) */
#define IMUQ_Q16_TWO_PI IMUQ_Q16_C(6.28318530717958647692)  /**< 2 pi (411775) */

/** float -> Q16: round(f * 2^16) from the exact float value, ties away from zero (no float arithmetic used, so no
 * soft-float on M0). NaN -> 0; +-Inf and out-of-range values saturate; |f| < 2^-17 (and subnormals) -> 0. */
imuq_q16_t imuq_f32_to_q16(float f);
/** Q16 -> float, correctly rounded (to nearest, ties to even, as IEEE conversion does); exact for |raw| < 2^24. */
float imuq_q16_to_f32(imuq_q16_t a);
/** Integer -> Q16 (i * 65536): exact for i in [-32768, 32767], saturating outside. */
imuq_q16_t imuq_int_to_q16(int32_t i);

imuq_q16_t imuq_add_q16(imuq_q16_t a, imuq_q16_t b); /**< a + b: exact, saturating */
imuq_q16_t imuq_sub_q16(imuq_q16_t a, imuq_q16_t b); /**< a - b: exact, saturating */
imuq_q16_t imuq_neg_q16(imuq_q16_t a);          /**< -a: exact; -IMUQ_Q16_MIN saturates to IMUQ_Q16_MAX */
imuq_q16_t imuq_abs_q16(imuq_q16_t a);          /**< |a|: exact; |IMUQ_Q16_MIN| saturates to IMUQ_Q16_MAX */
/** a * b from the exact 64-bit product, rounded to nearest (ties away from zero), saturating. */
imuq_q16_t imuq_mul_q16(imuq_q16_t a, imuq_q16_t b);
/** a / b rounded to nearest (ties away from zero), saturating. b == 0: IMUQ_Q16_MAX for a > 0, IMUQ_Q16_MIN for
 * a < 0, 0 for a == 0 (no trap). */
imuq_q16_t imuq_div_q16(imuq_q16_t a, imuq_q16_t b);
/** sqrt(a), correctly rounded to nearest (never a tie); a <= 0 gives 0 (no NaN in Q16). */
imuq_q16_t imuq_sqrt_q16(imuq_q16_t a);

/** sin(a), a in rad: result in [-1, 1], within 4 LSB of exact (measured: <= 1 LSB). Any input is accepted: the
 * argument is reduced modulo 2 pi in 46-bit precision, so accuracy is the same for every input. */
imuq_q16_t imuq_sin_q16(imuq_q16_t a);
/** cos(a), a in rad: as imuq_sin_q16 (result in [-1, 1], within 4 LSB, any input). */
imuq_q16_t imuq_cos_q16(imuq_q16_t a);
/** atan2(y, x) in rad, in (-pi, pi], within 4 LSB for every input pair; atan2(0, 0) = 0, atan2(0, x < 0) = pi. */
imuq_q16_t imuq_atan2_q16(imuq_q16_t y, imuq_q16_t x);
/** asin(a) in rad, in [-pi/2, pi/2], within 4 LSB on [-1, 1] including near +-1; inputs outside [-1, 1] are
 * clamped to it. */
imuq_q16_t imuq_asin_q16(imuq_q16_t a);

#ifdef __cplusplus
}
#endif

#endif
