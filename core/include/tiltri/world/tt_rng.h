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
 * Normal: the 256-layer ziggurat (Marsaglia and Tsang 2000, with 52-bit abscissae as in
 * McFarland 2016 and numpy) on the value u = u64(seed, stream, k) of the same counter: its low
 * 8 bits pick the layer i, bit 8 the sign, its top 52 bits m the abscissa x = m W[i]; when
 * m < K[i] (98.5 % of the draws) N(k) = +-x. Otherwise (the wedge of a layer, or the tail beyond
 * R = 3.6541528853610088 of the base layer) the further values the rejection needs are the
 * outputs of SplitMix64 from the state u: M(u), M(u + G), M(u + 2 G), ... with
 * G = 0x9e3779b97f4a7c15, read in order: a wedge takes one uniform and accepts when
 * F[i] + (F[i-1] - F[i]) U < exp(-x^2/2), else the next value is a new draw (layer, sign,
 * abscissa); the tail takes uniform pairs, a = -log(U1) / R, b = -log(U2), until 2 b > a^2, and
 * gives +-(R + a) with the draw's sign. Tables W, K, F: core/src/world/rng_ziggurat.h, written by
 * core/tools/ziggurat_tables.py. N(k) is thus a function of (seed, stream, k) alone, one normal
 * per counter; |N| < R + 53 log(2) / R = 13.7.
 * A stream is meant to serve either uniforms or normals: the normal k reads the value of
 * counter k.
 * Shared work: the inner hash M(k) of the counter (tt_rng_counter) is the same for every stream,
 * and key(seed, stream) (tt_rng_key) the same for every counter; tt_rng_normal_at takes both.
 *
 * Portability: integer arithmetic is exact; the doubles use only +, *, the tables (exact C99
 * hexadecimal literals) and log and exp of libm, so two platforms agree to the last bit wherever
 * their log and exp do (the 98.5 % of draws inside a rectangle call no libm function).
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

/* M(k), the inner hash of counter k: what the draws of every stream at counter k share.       */
uint64_t tt_rng_counter(uint64_t k);

/* The normal of the stream of key `key` at the counter of hash `counter_hash`:
 * tt_rng_normal_at(tt_rng_key(seed, stream), tt_rng_counter(k)) == tt_rng_normal(seed, stream, k)
 * bit for bit.                                                                          [-]  */
double tt_rng_normal_at(uint64_t key, uint64_t counter_hash);

/* z[a] = tt_rng_normal_at(key[a], counter_hash) for a = 0..n-1 (the streams of one sample).    */
void tt_rng_normals_at(const uint64_t *key, int n, uint64_t counter_hash, double *z);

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
