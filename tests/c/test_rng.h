/* xorshift32 (Marsaglia 2003) for the C tests: fixed seeds, so every run tests the same cases. Define
 * TEST_RNG_SEED before including; rng_state may be reassigned to restart a stream. */
#ifndef IMUQ_TEST_RNG_H
#define IMUQ_TEST_RNG_H

#include <stdint.h>

#ifndef TEST_RNG_SEED
#define TEST_RNG_SEED 0x12345678u
#endif

static uint32_t rng_state = TEST_RNG_SEED;

static inline uint32_t rnd(void)
{
    uint32_t x = rng_state;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    rng_state = x;
    return x;
}

#endif
