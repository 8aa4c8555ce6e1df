/* Private: the integer helpers of every fixed-point module (one set): exact 32x32->64 products (no __aeabi_lmul
 * on Cortex-M0), sign-magnitude rounding shifts (never a shift of a negative value; ties away from zero unless
 * stated), saturation, integer square roots. Not part of the public API. */
#ifndef IMUQ_FIXED_H
#define IMUQ_FIXED_H

#include <stdint.h>

/* round(x 2^q) of a real constant expression x, ties away from zero, as int64 (|x| 2^q < 2^52: exact in double):
 * folded at compile time. Where double has fewer than 53 bits (avr-gcc: 32) the value would be wrong, so there
 * FX_C does not compile: the library's constants are integer literals with their FX_C expression as comment (a
 * host C program of the same FX_C gives the literal). */
#if defined(__DBL_MANT_DIG__) && __DBL_MANT_DIG__ < 53
#define FX_C(x, q) FX_C_needs_a_64_bit_double
#else
#define FX_C(x, q) ((int64_t)((x) >= 0 ? (x) * (double)((int64_t)1 << (q)) + 0.5 : (x) * (double)((int64_t)1 << (q)) - 0.5))
#endif

/* Always inlined (constant shift counts then become plain register moves; no __aeabi_llsl calls on M0). On AVR
 * (8-bit registers: every 64-bit step is eight instructions) left to the compiler, which keeps them out of line
 * at -Os: the Uno's 32 KB of flash. */
#if defined(__AVR__)
#define FX_INLINE static inline
#elif defined(__GNUC__)
#define FX_INLINE static inline __attribute__((always_inline))
#else
#define FX_INLINE static inline
#endif

/* Exact unsigned 32x32 -> 64 product. On ARMv6-M (Cortex-M0: no UMULL, `(uint64_t)a*b` would call
 * __aeabi_lmul) it is built from four 16x16 products and kept out of line (one copy per object: the inlined
 * copies cost ~1.5 KB of the 16 KB M0 image for ~5 instructions of call overhead each); elsewhere the compiler
 * emits one UMULL/MUL inline (on AVR a call of libgcc's widening __umulsidi3, on the hardware MUL: faster there
 * than the four 16x16 products). */
#if defined(__ARM_ARCH_6M__) && defined(__GNUC__)
static __attribute__((noinline, unused)) uint64_t fx_umul64(uint32_t a, uint32_t b)
#else
FX_INLINE uint64_t fx_umul64(uint32_t a, uint32_t b)
#endif
{
#if defined(__ARM_ARCH_6M__)
    uint32_t al = a & 0xFFFFu, ah = a >> 16, bl = b & 0xFFFFu, bh = b >> 16;
    uint32_t ll = al * bl, lh = al * bh, hl = ah * bl, hh = ah * bh;
    uint32_t mid = lh + (ll >> 16);          /* <= 0xFFFE0001 + 0xFFFF: no overflow */
    uint32_t mid2 = (mid & 0xFFFFu) + hl;    /* <= 0xFFFF + 0xFFFE0001: no overflow either */
    uint32_t hi = hh + (mid >> 16) + (mid2 >> 16);
    uint32_t lo = (mid2 << 16) | (ll & 0xFFFFu);
    return ((uint64_t)hi << 32) | lo;
#else
    return (uint64_t)a * b;
#endif
}

/* Normalise a quaternion of any magnitude to unit length in Q2.30 (zero -> identity). In integrate_q16.c. */
void imuq_fx_normalize4(int32_t q[4]);

/* |x| as uint32 (well defined for INT32_MIN). */
FX_INLINE uint32_t fx_uabs(int32_t x) { return x < 0 ? 0u - (uint32_t)x : (uint32_t)x; }

/* floor(x / 3), exact for every uint32_t x. Where the core has no divide instruction (ARMv6-M, AVR: -Os calls
 * __udivsi3, ~150 instructions on the M0) by 32-bit products: 2^16 = 3 * 21845 + 1 gives, for x = 2^16 h + l,
 * x / 3 = 21845 h + (h + l) / 3 (h + l < 2^17), the same once more on y = h + l, and the last quotient of a value
 * z <= 2^16 as floor(z * 43691 / 2^17) (43691 = (2^17 + 1) / 3: the error z / (3 2^17) < 1/3; z 43691 < 2^32);
 * checked for all 2^32 values (tests/c/test_integrate.c). Elsewhere the division. */
FX_INLINE uint32_t fx_udiv3_mul(uint32_t x)
{
    uint32_t h = x >> 16, y = h + (x & 0xFFFFu), h2 = y >> 16;
    return (h + h2) * UINT32_C(21845) + (((h2 + (y & 0xFFFFu)) * UINT32_C(43691)) >> 17);
}
FX_INLINE uint32_t fx_udiv3(uint32_t x)
{
#if defined(__ARM_ARCH_6M__) || defined(__AVR__)
    return fx_udiv3_mul(x);
#else
    return x / 3u;
#endif
}

/* Exact signed 32x32 -> 64 product, as sign and magnitude: returns |a*b|, sets *neg. */
FX_INLINE uint64_t fx_smag64(int32_t a, int32_t b, int *neg)
{
    *neg = (a < 0) != (b < 0);
    return fx_umul64(fx_uabs(a), fx_uabs(b));
}

/* Signed value of (neg ? -m : m) for m < 2^63. */
FX_INLINE int64_t fx_signed64(uint64_t m, int neg) { return neg ? -(int64_t)m : (int64_t)m; }

/* Exact signed 32x32 -> 64 product. */
FX_INLINE int64_t fx_smul64(int32_t a, int32_t b)
{
    int neg;
    uint64_t m = fx_smag64(a, b, &neg);
    return fx_signed64(m, neg);
}

/* round(x / 2^n), ties away from zero, for a signed 64-bit x with |x| / 2^n < 2^31 (caller guarantees). */
FX_INLINE int32_t fx_round64(int64_t x, unsigned n)
{
    uint64_t half = (uint64_t)1 << (n - 1);
    if (x < 0) {
        return -(int32_t)(((uint64_t)(-x) + half) >> n);
    }
    return (int32_t)(((uint64_t)x + half) >> n);
}

#if defined(__AVR__)
/* u >> n (n < 32) on AVR, which has no barrel shifter (a variable shift is a loop of n one-bit steps of four
 * bytes): the byte steps first, then at most 7 bit steps. */
static inline uint32_t fx_shr32(uint32_t u, unsigned n)
{
    if (n & 16u) u >>= 16;
    if (n & 8u) u >>= 8;
    return u >> (n & 7u);
}
#endif

/* round(x / 2^n), ties away from zero, for signed 32-bit x (1 <= n <= 31). */
FX_INLINE int32_t fx_round32(int32_t x, unsigned n)
{
#if defined(__AVR__)
    /* the same value: floor(|x| / 2^(n-1)) + 1, halved (no variable left shift either) */
    const uint32_t m = (fx_shr32(fx_uabs(x), n - 1u) + 1u) >> 1;
    return x < 0 ? -(int32_t)m : (int32_t)m;
#else
    uint32_t half = (uint32_t)1 << (n - 1);
    if (x < 0) {
        return -(int32_t)((fx_uabs(x) + half) >> n);
    }
    return (int32_t)(((uint32_t)x + half) >> n);
#endif
}

/* round(x / 2^n) with ties up, floor((x + 2^(n-1)) / 2^n), branch-free for the per-sample sums (2 <= n <= 30;
 * x < 2^31 - 2^(n-1)). C99 leaves the right shift of a negative value to the implementation: where it
 * sign-extends (GCC, Clang, IAR, Keil: the test is a constant, folded away) the plain shift is the floor, two
 * instructions; elsewhere the same value through the unsigned offset x + 2^31 (no negative value shifted). */
FX_INLINE int32_t fx_round_up32(int32_t x, unsigned n)
{
    if ((-1 >> 1) == -1) return (x + ((int32_t)1 << (n - 1))) >> n;
    {
        uint32_t u = (uint32_t)x + 0x80000000u + ((uint32_t)1 << (n - 1));
        return (int32_t)(u >> n) - (int32_t)(0x80000000u >> n);
    }
}

/* round(a*b / 2^n), ties away from zero; caller guarantees the result fits in int32. */
FX_INLINE int32_t fx_mulr(int32_t a, int32_t b, unsigned n)
{
    int neg;
    uint64_t m = fx_smag64(a, b, &neg);
    uint32_t r = (uint32_t)((m + ((uint64_t)1 << (n - 1))) >> n);
    return neg ? -(int32_t)r : (int32_t)r;
}

/* min(a + b, UINT32_MAX) without wrapping (a time span that saturates), in the form compilers reduce to an add and
 * its carry. */
FX_INLINE uint32_t fx_add_sat32(uint32_t a, uint32_t b)
{
    const uint32_t s = a + b;
    return s < a ? UINT32_MAX : s;
}

/* Saturate a 64-bit value to int32. */
FX_INLINE int32_t fx_sat32(int64_t x)
{
    if (x > INT32_MAX) return INT32_MAX;
    if (x < INT32_MIN) return INT32_MIN;
    return (int32_t)x;
}

/* ---- 64-bit values (inline hints only) ---- */
/* |v| as unsigned, defined for INT64_MIN. */
static inline uint64_t fx_uabs64(int64_t v) { return v < 0 ? (uint64_t)0 - (uint64_t)v : (uint64_t)v; }

/* v / 2^s rounded to nearest, ties away from zero (1 <= s <= 62). No shift of a negative value. */
static inline int64_t fx_rshift64(int64_t v, unsigned s)
{
    uint64_t m = (fx_uabs64(v) + ((uint64_t)1 << (s - 1u))) >> s;
    return v < 0 ? -(int64_t)m : (int64_t)m;
}

/* Q30 product a*b/2^30, rounded (|a|, |b| <= 2^31 so the product fits). */
static inline int64_t fx_mul_q30(int64_t a, int64_t b) { return fx_rshift64(a * b, 30); }

/* Unsigned version: m / 2^s rounded to nearest, ties up. */
static inline uint64_t fx_urshift64(uint64_t m, unsigned s)
{
    return (m >> s) + ((m >> (s - 1u)) & 1u);
}

/* Q32 (int64) -> Q16 rounded, saturating. */
static inline int32_t fx_q32_to_q16(int64_t v) { return fx_sat32(fx_rshift64(v, 16)); }

/* floor(sqrt(n)) for any 64-bit n (bit by bit, no division). */
static inline uint64_t fx_isqrt64(uint64_t n)
{
    uint64_t res = 0, bit = (uint64_t)1 << 62;
    while (bit > n) bit >>= 2;
    while (bit != 0) {
        if (n >= res + bit) {
            n -= res + bit;
            res = (res >> 1) + bit;
        } else {
            res >>= 1;
        }
        bit >>= 2;
    }
    return res;
}

/* floor(sqrt(n)) for a 32-bit n (bit by bit, 32-bit operations only). */
static inline uint32_t fx_isqrt32(uint32_t n)
{
    uint32_t res = 0, bit = (uint32_t)1 << 30;
    while (bit > n) bit >>= 2;
    while (bit != 0) {
        if (n >= res + bit) {
            n -= res + bit;
            res = (res >> 1) + bit;
        } else {
            res >>= 1;
        }
        bit >>= 2;
    }
    return res;
}

/* sqrt(n) rounded to nearest (never a tie for integers). */
static inline uint64_t fx_isqrt64_round(uint64_t n)
{
    uint64_t s = fx_isqrt64(n);
    return (n - s * s > s) ? s + 1u : s;
}

/* Number of significant bits of n (0 for 0). */
static inline unsigned fx_bitlen64(uint64_t n)
{
    unsigned b = 0;
    while (n != 0) { n >>= 1; b++; }
    return b;
}

#endif
