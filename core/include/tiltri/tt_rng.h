/*
 * tt_rng.h - a counter-based random number generator for the simulated world (sensor noise).
 *
 * The k-th value of a stream is a pure function of (seed, stream, k): no state is carried from
 * one draw to the next, so a run gives the same numbers however it is cut into chunks, and a
 * draw that is skipped (a noise term that is zero) shifts nothing else.
 *
 * Mixing function: SplitMix64 (Steele, Lea and Flood, 2014). tt_splitmix64(x) is the output of
 * the published generator whose state is x before the call:
 *   z = x + 0x9e3779b97f4a7c15;
 *   z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9;
 *   z = (z ^ (z >> 27)) * 0x94d049bb133111eb;
 *   return z ^ (z >> 31);
 * so tt_splitmix64(n * 0x9e3779b97f4a7c15) is the generator's (n+1)-th output from state 0
 * (0xe220a8397b1dcdaf, 0x6e789e6aa1b965f4, ...). M below is tt_splitmix64; it is a bijection
 * of the 64-bit integers.
 *
 * Counter to value:
 *   key(seed, stream)  = M(M(seed) ^ stream)
 *   u64(seed, stream, k) = M(key ^ M(k))
 * For a fixed pair of the three arguments the map from the third is a bijection: within a stream
 * no value repeats over the 2^64 counters, and no two streams are shifted copies of one another.
 *
 * Uniform: the top 52 bits m of u64, U = (m + 1/2) 2^-52, in [2^-53, 1 - 2^-53]: never 0 or 1.
 * Normal: Box-Muller on the uniforms of the counter pair j = floor(k / 2), U1 = U(2j),
 * U2 = U(2j + 1): N(k) = sqrt(-2 log U1) cos(2 pi U2) for even k, sqrt(-2 log U1) sin(2 pi U2)
 * for odd k (the two are independent standard normals). |N| <= sqrt(2 * 53 log 2) = 8.57.
 * A stream is meant to serve either uniforms or normals: the normal k reads the uniforms of
 * counters 2j and 2j + 1.
 *
 * Portability: integer arithmetic is exact; the doubles use only +, *, sqrt, log, cos and sin of
 * libm, so two platforms agree to the last bit wherever their log, cos and sin do.
 */
#ifndef TILTRI_TT_RNG_H
#define TILTRI_TT_RNG_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The SplitMix64 output from state x (see above).                                         */
uint64_t tt_splitmix64(uint64_t x);

/* The k-th 64-bit value of stream `stream` under seed `seed`.                             */
uint64_t tt_rng_u64(uint64_t seed, uint64_t stream, uint64_t k);

/* The k-th uniform of the stream, in (0, 1)                                          [-]  */
double tt_rng_uniform(uint64_t seed, uint64_t stream, uint64_t k);

/* The k-th standard normal of the stream (mean 0, variance 1)                        [-]  */
double tt_rng_normal(uint64_t seed, uint64_t stream, uint64_t k);

/* key(seed, stream) above: what the draws of one stream share.                              */
uint64_t tt_rng_key(uint64_t seed, uint64_t stream);

/* The Box-Muller pair j of the stream of key `key`: n[0] = N(2j), n[1] = N(2j + 1), bit for
 * bit tt_rng_normal of those counters, at the cost of one of them.                     [-]  */
void tt_rng_normal_pair(uint64_t key, uint64_t j, double n[2]);

/* A stream read in order: the next draw is the one of counter k, and k advances by one.     */
typedef struct {
    uint64_t seed;   /* the seed                                                       [-]  */
    uint64_t stream; /* the stream id                                                  [-]  */
    uint64_t k;      /* counter of the next draw                                       [-]  */
} tt_rng_stream;

/* Start stream `stream` of seed `seed` at counter 0.                                         */
void tt_rng_stream_init(tt_rng_stream *r, uint64_t seed, uint64_t stream);

/* tt_rng_uniform / tt_rng_normal of the counter k, then k += 1 (r not NULL).                 */
double tt_rng_next_uniform(tt_rng_stream *r);
double tt_rng_next_normal(tt_rng_stream *r);

#ifdef __cplusplus
}
#endif

#endif /* TILTRI_TT_RNG_H */
