/* sensors.c - the simulated gyro, accelerometer and heading sensor (tt_sensors.h). */
#include "tiltri/world/tt_sensors.h"

#include "tiltri/tt_check.h"

#define NS 3 /* sensors: gyro, accel, heading */

/* one sensor seen through the members the model reads */
typedef struct {
    int n, ch;                  /* axes; its first channel (TT_SENSORS_*)             */
    double N, K;                /* noise density, bias walk density                   */
    const double *bias;         /* b_0 (n)                                            */
    const double *scale_error;  /* scale-factor error s - 1 (n); NULL: none           */
    int period, delay;          /* [controller samples]                               */
    uint64_t seed, stream;
} sensor_view;

/* the names of the members, in the order they are checked */
enum { F_NOISE, F_BIAS, F_WALK, F_SCALE, F_PERIOD, F_DELAY, F_STREAM, F_COUNT };
static const char *const field_names[NS][F_COUNT] = {
    {"gyro.noise_density", "gyro.bias", "gyro.bias_walk", "gyro.scale_error", "gyro.period", "gyro.delay", "gyro.stream"},
    {"accel.noise_density", "accel.bias", "accel.bias_walk", "accel.scale_error", "accel.period", "accel.delay",
     "accel.stream"},
    {"heading.noise_density", "heading.bias", "heading.bias_walk", "heading.scale_error", "heading.period",
     "heading.delay", "heading.stream"},
};

/* the view of the gyro or the accelerometer q (same members, their own units) */
#define VIEW3(q, channel, v)                \
    do {                                    \
        (v)->n = 3;                         \
        (v)->ch = (channel);                \
        (v)->N = (q)->noise_density;        \
        (v)->K = (q)->bias_walk;            \
        (v)->bias = (q)->bias;              \
        (v)->scale_error = (q)->scale_error; \
        (v)->period = (q)->period;          \
        (v)->delay = (q)->delay;            \
        (v)->seed = (q)->seed;              \
        (v)->stream = (q)->stream;          \
    } while (0)

static void view(const tt_sensors_params *p, int i, sensor_view *v)
{
    if (i == 0) {
        VIEW3(&p->gyro, TT_SENSORS_GYRO, v);
    } else if (i == 1) {
        VIEW3(&p->accel, TT_SENSORS_ACCEL, v);
    } else {
        const tt_heading_params *q = &p->heading;
        v->n = 1;
        v->ch = TT_SENSORS_HEADING;
        v->N = q->noise_density;
        v->K = q->bias_walk;
        v->bias = &q->bias;
        v->scale_error = 0;
        v->period = q->period;
        v->delay = q->delay;
        v->seed = q->seed;
        v->stream = q->stream;
    }
}

/* the sensor's sample period T_s [s] */
static double sample_period(const tt_sensors_params *p, const sensor_view *v) { return (double)v->period * p->dt; }

void tt_sensors_ideal(tt_sensors_params *p, double dt)
{
    int i;
    if (!p) return;
    p->dt = dt;
    p->gyro.noise_density = p->gyro.bias_walk = 0.0;
    p->accel.noise_density = p->accel.bias_walk = 0.0;
    for (i = 0; i < 3; ++i) {
        p->gyro.bias[i] = p->accel.bias[i] = 0.0;
        p->gyro.scale_error[i] = p->accel.scale_error[i] = 0.0;
    }
    p->gyro.period = p->accel.period = 1;
    p->gyro.delay = p->accel.delay = 0;
    p->gyro.seed = p->accel.seed = 0;
    p->gyro.stream = 1;
    p->accel.stream = 2;
    p->heading.noise_density = p->heading.bias = p->heading.bias_walk = 0.0;
    p->heading.period = 1;
    p->heading.delay = 0;
    p->heading.seed = 0;
    p->heading.stream = 3;
}

tt_status tt_sensors_check(const tt_sensors_params *p, const char **field)
{
    sensor_view v[NS];
    int i, a, o;
    if (!p) return TT_ERR_NULL;
    if (!(p->dt > 0) || !isfinite(p->dt)) return tt_reject(field, "dt");
    for (i = 0; i < NS; ++i) {
        const char *const *f = field_names[i];
        double ts;
        view(p, i, &v[i]);
        if (!(v[i].N >= 0) || !isfinite(v[i].N)) return tt_reject(field, f[F_NOISE]);
        for (a = 0; a < v[i].n; ++a)
            if (!isfinite(v[i].bias[a])) return tt_reject(field, f[F_BIAS]);
        if (!(v[i].K >= 0) || !isfinite(v[i].K)) return tt_reject(field, f[F_WALK]);
        for (a = 0; v[i].scale_error && a < v[i].n; ++a)
            if (!(v[i].scale_error[a] > -1.0) || !isfinite(v[i].scale_error[a])) return tt_reject(field, f[F_SCALE]);
        if (v[i].period < 1) return tt_reject(field, f[F_PERIOD]);
        ts = sample_period(p, &v[i]);
        if (!isfinite(ts)) return tt_reject(field, f[F_PERIOD]);
        if (!isfinite(v[i].N / sqrt(ts))) return tt_reject(field, f[F_NOISE]);
        if (!isfinite(v[i].K * sqrt(ts))) return tt_reject(field, f[F_WALK]);
        if (v[i].delay < 0 || v[i].delay > TT_SENSOR_MAX_DELAY) return tt_reject(field, f[F_DELAY]);
        if (v[i].stream >= TT_SENSOR_STREAM_MAX) return tt_reject(field, f[F_STREAM]);
        for (o = 0; o < i; ++o)
            if (v[o].seed == v[i].seed && v[o].stream == v[i].stream) return tt_reject(field, f[F_STREAM]);
    }
    return TT_OK;
}

/* 1 when d was derived from the params of sensor v */
static int draws_hold(const tt_sensors_params *p, const sensor_view *v, const tt_sensor_draws *d)
{
    return d->ts == sample_period(p, v) && d->N == v->N && d->K == v->K && d->seed == v->seed
           && d->stream == v->stream;
}

/* d from the params of sensor v */
static void draws_derive(const tt_sensors_params *p, const sensor_view *v, tt_sensor_draws *d)
{
    const double ts = sample_period(p, v);
    int a, kind;
    d->N = v->N;
    d->K = v->K;
    d->ts = ts;
    d->seed = v->seed;
    d->stream = v->stream;
    d->sigma = v->N > 0 ? v->N / sqrt(ts) : 0.0; /* N sqrt(f_s) */
    d->walk = v->K > 0 ? v->K * sqrt(ts) : 0.0;  /* K sqrt(T_s) */
    for (a = 0; a < 3; ++a)
        for (kind = 0; kind < 2; ++kind)
            d->key[kind][a] = a < v->n ? tt_rng_key(v->seed, TT_SENSOR_STREAM(v->stream, a, kind)) : 0;
}

void tt_sensors_reset(const tt_sensors_params *p, tt_sensors_state *s)
{
    int i, a, c;
    if (!p || !s) return;
    s->k = 0;
    for (c = 0; c < TT_SENSORS_NCH; ++c) {
        s->held[c] = 0.0;
        for (i = 0; i < TT_SENSOR_RING; ++i) s->ring[i][c] = 0.0;
    }
    for (i = 0; i < NS; ++i) {
        sensor_view v;
        view(p, i, &v);
        for (a = 0; a < v.n; ++a) s->bias[v.ch + a] = v.bias[a];
        draws_derive(p, &v, &s->draws[i]);
    }
    for (a = 0; a < 3; ++a) s->last.gyro[a] = s->last.accel[a] = 0.0;
    s->last.heading = 0.0;
}

tt_status tt_sensors_init(const tt_sensors_params *p, tt_sensors_state *s)
{
    tt_status st;
    if (!p || !s) return TT_ERR_NULL;
    st = tt_sensors_check(p, 0);
    if (st != TT_OK) return st;
    tt_sensors_reset(p, s);
    return TT_OK;
}

/* sample j of sensor v with its draws d, ck = tt_rng_counter(j): new biases and measurements of
 * its channels from the truth x (the normal of each axis and kind is tt_rng_normal of its stream
 * at counter j) */
static void measure(const sensor_view *v, const tt_sensor_draws *d, uint64_t j, uint64_t ck, const double *x,
                    double *bias, double *held)
{
    const int n = v->n;
    const int walk = d->walk > 0 && j > 0, noise = d->sigma > 0;
    double zw[3], zn[3];
    int a;
    if (walk) tt_rng_normals_at(d->key[TT_SENSOR_WALK], n, ck, zw);
    if (noise) tt_rng_normals_at(d->key[TT_SENSOR_NOISE], n, ck, zn);
    for (a = 0; a < n; ++a) {
        const int c = v->ch + a;
        double y = x[c];
        if (walk) bias[c] += d->walk * zw[a];
        if (v->scale_error && v->scale_error[a] != 0.0) y *= 1.0 + v->scale_error[a];
        if (bias[c] != 0.0) y += bias[c];
        if (noise) y += d->sigma * zn[a];
        held[c] = y;
    }
}

tt_status tt_sensors_step(const tt_sensors_params *p, tt_sensors_state *s, const tt_sensors_input *in,
                          tt_sensors_output *out)
{
    sensor_view v[NS];
    tt_sensor_draws fresh[NS];
    const tt_sensor_draws *d[NS];
    double x[TT_SENSORS_NCH], bias[TT_SENSORS_NCH], held[TT_SENSORS_NCH];
    uint64_t ck = 0, ck_j = 0;
    int i, c, have_ck = 0, w, slot[NS];

    if (!p || !s || !in || !out) return TT_ERR_NULL;
    for (c = 0; c < 3; ++c) {
        x[TT_SENSORS_GYRO + c] = in->rate[c];
        x[TT_SENSORS_ACCEL + c] = in->specific_force[c];
    }
    x[TT_SENSORS_HEADING] = in->yaw;
    for (c = 0; c < TT_SENSORS_NCH; ++c) {
        if (!isfinite(x[c])) {
            *out = s->last;
            return TT_ERR_INPUT_NONFINITE;
        }
    }
    for (i = 0; i < NS; ++i) {
        view(p, i, &v[i]);
        if (v[i].period < 1 || v[i].delay < 0 || v[i].delay > TT_SENSOR_MAX_DELAY) {
            *out = s->last;
            return TT_ERR_PARAM;
        }
    }

    for (c = 0; c < TT_SENSORS_NCH; ++c) {
        bias[c] = s->bias[c];
        held[c] = s->held[c];
    }
    for (i = 0; i < NS; ++i) {
        const uint64_t period = (uint64_t)v[i].period;
        uint64_t j = s->k;
        d[i] = &s->draws[i];
        if (!draws_hold(p, &v[i], d[i])) { /* other params: their draws */
            draws_derive(p, &v[i], &fresh[i]);
            d[i] = &fresh[i];
        }
        if (period != 1) { /* no division for the common period */
            if (s->k % period != 0) continue;
            j = s->k / period;
        }
        if (!have_ck || ck_j != j) { /* the counter's hash, shared by the sensors of one j */
            ck = tt_rng_counter(j);
            ck_j = j;
            have_ck = 1;
        }
        measure(&v[i], d[i], j, ck, x, bias, held);
    }
    for (c = 0; c < TT_SENSORS_NCH; ++c) {
        if (!isfinite(held[c]) || !isfinite(bias[c])) {
            *out = s->last;
            return TT_ERR_OUTPUT_NONFINITE;
        }
    }

    /* commit */
    for (c = 0; c < TT_SENSORS_NCH; ++c) {
        s->bias[c] = bias[c];
        s->held[c] = held[c];
    }
    for (i = 0; i < NS; ++i)
        if (d[i] == &fresh[i]) s->draws[i] = fresh[i];
    w = (int)(s->k % TT_SENSOR_RING);
    if (s->k == 0) { /* the past before sample 0 is taken to be sample 0 */
        for (i = 0; i < TT_SENSOR_RING; ++i)
            for (c = 0; c < TT_SENSORS_NCH; ++c) s->ring[i][c] = held[c];
    } else {
        for (c = 0; c < TT_SENSORS_NCH; ++c) s->ring[w][c] = held[c];
    }
    /* the slot of sample k - delay of each sensor: w - delay, wrapped */
    for (i = 0; i < NS; ++i) {
        slot[i] = w - v[i].delay;
        if (slot[i] < 0) slot[i] += TT_SENSOR_RING;
    }
    { /* last and out from the same values (no copy of what was just stored) */
        const double *g = s->ring[slot[0]], *acc = s->ring[slot[1]], *h = s->ring[slot[2]];
        for (c = 0; c < 3; ++c) {
            s->last.gyro[c] = out->gyro[c] = g[TT_SENSORS_GYRO + c];
            s->last.accel[c] = out->accel[c] = acc[TT_SENSORS_ACCEL + c];
        }
        s->last.heading = out->heading = h[TT_SENSORS_HEADING];
    }
    ++s->k;
    return TT_OK;
}
