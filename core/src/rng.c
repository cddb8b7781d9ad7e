/* rng.c - the counter-based generator of the simulated world (tt_rng.h). */
#include "tiltri/tt_rng.h"

#include <math.h>

#define GOLDEN UINT64_C(0x9e3779b97f4a7c15)
#define TWO_PI 6.283185307179586476925286766559

uint64_t tt_splitmix64(uint64_t x)
{
    uint64_t z = x + GOLDEN;
    z = (z ^ (z >> 30)) * UINT64_C(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94d049bb133111eb);
    return z ^ (z >> 31);
}

static uint64_t stream_key(uint64_t seed, uint64_t stream) { return tt_splitmix64(tt_splitmix64(seed) ^ stream); }

static uint64_t keyed_u64(uint64_t key, uint64_t k) { return tt_splitmix64(key ^ tt_splitmix64(k)); }

/* (m + 1/2) 2^-52 of the top 52 bits m: exact in double, in [2^-53, 1 - 2^-53] */
static double to_uniform(uint64_t v) { return ((double)(v >> 12) + 0.5) * (1.0 / 4503599627370496.0); }

uint64_t tt_rng_u64(uint64_t seed, uint64_t stream, uint64_t k) { return keyed_u64(stream_key(seed, stream), k); }

double tt_rng_uniform(uint64_t seed, uint64_t stream, uint64_t k) { return to_uniform(tt_rng_u64(seed, stream, k)); }

double tt_rng_normal(uint64_t seed, uint64_t stream, uint64_t k)
{
    const uint64_t key = stream_key(seed, stream), j2 = k & ~UINT64_C(1);
    const double u1 = to_uniform(keyed_u64(key, j2)), u2 = to_uniform(keyed_u64(key, j2 | 1u));
    const double r = sqrt(-2.0 * log(u1)), a = TWO_PI * u2;
    return (k & 1u) ? r * sin(a) : r * cos(a);
}

uint64_t tt_rng_key(uint64_t seed, uint64_t stream) { return stream_key(seed, stream); }

void tt_rng_normal_pair(uint64_t key, uint64_t j, double n[2])
{
    const uint64_t j2 = j << 1;
    const double u1 = to_uniform(keyed_u64(key, j2)), u2 = to_uniform(keyed_u64(key, j2 | 1u));
    const double r = sqrt(-2.0 * log(u1)), a = TWO_PI * u2;
    n[0] = r * cos(a);
    n[1] = r * sin(a);
}

void tt_rng_stream_init(tt_rng_stream *r, uint64_t seed, uint64_t stream)
{
    if (!r) return;
    r->seed = seed;
    r->stream = stream;
    r->k = 0;
}

double tt_rng_next_uniform(tt_rng_stream *r)
{
    const double u = tt_rng_uniform(r->seed, r->stream, r->k);
    ++r->k;
    return u;
}

double tt_rng_next_normal(tt_rng_stream *r)
{
    const double n = tt_rng_normal(r->seed, r->stream, r->k);
    ++r->k;
    return n;
}
