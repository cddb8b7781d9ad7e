/* rng.c - the counter-based generator of the simulated world (tt_rng.h). */
#include "tiltri/world/tt_rng.h"

#include <math.h>

#include "rng_ziggurat.h"

#define GOLDEN UINT64_C(0x9e3779b97f4a7c15)

uint64_t tt_splitmix64(uint64_t x)
{
    uint64_t z = x + GOLDEN;
    z = (z ^ (z >> 30)) * UINT64_C(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94d049bb133111eb);
    return z ^ (z >> 31);
}

static uint64_t stream_key(uint64_t seed, uint64_t stream) { return tt_splitmix64(tt_splitmix64(seed) ^ stream); }

/* (m + 1/2) 2^-52 of the top 52 bits m: exact in double, in [2^-53, 1 - 2^-53] */
static double to_uniform(uint64_t v) { return ((double)(v >> 12) + 0.5) * (1.0 / 4503599627370496.0); }

uint64_t tt_rng_counter(uint64_t k) { return tt_splitmix64(k); }

uint64_t tt_rng_key(uint64_t seed, uint64_t stream) { return stream_key(seed, stream); }

uint64_t tt_rng_u64(uint64_t seed, uint64_t stream, uint64_t k) { return tt_splitmix64(stream_key(seed, stream) ^ tt_splitmix64(k)); }

double tt_rng_uniform(uint64_t seed, uint64_t stream, uint64_t k) { return to_uniform(tt_rng_u64(seed, stream, k)); }

/* The rare branch of the ziggurat: the wedge of layer i > 0 or the base layer's tail, for the
 * draw v that missed the inner rectangles, then whole new draws until one is accepted. The
 * further values are the outputs of SplitMix64 from the state u (tt_rng.h). */
static double ziggurat_slow(uint64_t u, uint64_t v)
{
    uint64_t st = u;
    for (;;) {
        const unsigned i = (unsigned)(v & 0xffu);
        const uint64_t m = v >> 12;
        const int neg = (int)((v >> 8) & 1u);
        double x = (double)m * zig_w[i];
        if (m < zig_k[i]) return neg ? -x : x;
        if (i == 0) { /* the tail beyond R (Marsaglia 1964) */
            for (;;) {
                double a, b;
                a = -log(to_uniform(tt_splitmix64(st))) * ZIG_INV_R;
                st += GOLDEN;
                b = -log(to_uniform(tt_splitmix64(st)));
                st += GOLDEN;
                if (b + b > a * a) {
                    x = ZIG_R + a;
                    return neg ? -x : x;
                }
            }
        }
        {
            const double y = zig_f[i] + (zig_f[i - 1] - zig_f[i]) * to_uniform(tt_splitmix64(st));
            st += GOLDEN;
            if (y < exp(-0.5 * x * x)) return neg ? -x : x;
        }
        v = tt_splitmix64(st);
        st += GOLDEN;
    }
}

/* the sign of bit 8 of a draw as a factor: a product by +-1 is exact, where a branch on a random
 * bit would be mispredicted half the time */
static const double sign_of_bit[2] = {1.0, -1.0};

/* the normal of the draw u: inside the layer's rectangle (98.5 % of the draws) +-m W[i]; inline, so
 * that tt_rng_normals_at's loop keeps the fast path in line (GCC calls it otherwise) */
static inline double ziggurat(uint64_t u)
{
    const unsigned i = (unsigned)(u & 0xffu);
    const uint64_t m = u >> 12;
    if (m < zig_k[i]) return (double)m * zig_w[i] * sign_of_bit[(u >> 8) & 1u];
    return ziggurat_slow(u, u);
}

double tt_rng_normal_at(uint64_t key, uint64_t counter_hash) { return ziggurat(tt_splitmix64(key ^ counter_hash)); }

void tt_rng_normals_at(const uint64_t *key, int n, uint64_t counter_hash, double *z)
{
    int a;
    for (a = 0; a < n; ++a) z[a] = ziggurat(tt_splitmix64(key[a] ^ counter_hash));
}

double tt_rng_normal(uint64_t seed, uint64_t stream, uint64_t k)
{
    return tt_rng_normal_at(stream_key(seed, stream), tt_splitmix64(k));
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
