"""The navigation filter (core/include/tiltri/flight/tt_eskf.h) through ctypes: its consistency in a
Monte Carlo of 100 seeded runs of 20 s (NEES of all 19 error states, the GNSS and baro bias states
included, at 200 epochs of 10 Hz and NIS of the GNSS innovations of 198 fixes per run, each average
inside its chi-square 95 % bounds; the runs are the independent draws, the epochs of a run are
correlated through its slow states), the plain-numpy transcription (tests/reference/numpy_eskf.py)
against the C filter in double over 5 s (every kind of update, the bias states and the delayed
horizon in use), and the float32 build against the double one over 600 s.

The truth: a vehicle flying a smooth 3D path with turns (Euler angles and world acceleration given
as sinusoids; about 8 m/s on a circle of 80 m) integrated with the filter's own discrete kinematics
at 200 Hz, so the model is exact and only noise and estimation remain; IMU from the truth with white
noise at the params' densities and constant biases drawn from the initial std devs; GNSS 10 Hz
with 150 ms delay (30 samples), its position off by a Gauss-Markov wander, baro 50 Hz with 10 ms
delay (2 samples) off by a Gauss-Markov bias, both of the params' sigma and tau, drawn at 200 Hz by
the exact discretisation the filter uses (stationary from the first sample), mag heading 50 Hz
current.

Speed: the truth (600 s, shared by every test through a module fixture) and every sensor reading are
generated vectorised up front; the C filter is driven by a loop of pre-bound ctypes calls on raw
addresses into the input arrays (no per-call argument objects), and the state is read through numpy
views made once, snapshots of which are reduced vectorised after each run.
"""

from __future__ import annotations

import ctypes as C

import numpy as np
import pytest
from scipy.special import chdtri  # chdtri(k, 1 - P) = chi2.ppf(P, k); scipy.special imports in a third of the time

from reference.numpy_eskf import NumpyEskf, qmul
from tiltri import _core

DT = 0.005
G0 = 9.80665
GNSS_EVERY, GNSS_DELAY = 20, 30
BARO_EVERY, BARO_DELAY = 4, 2
MAG_EVERY = 4

PARAMS = dict(gyro_noise=3e-3, accel_noise=3e-2, gyro_bias_rw=1e-5, accel_bias_rw=1e-4, gnss_pos=0.5, gnss_vel=0.3,
              baro=1.0, mag_yaw=0.05, gate=5.0, init_att_std=0.05, init_vel_std=0.5, init_pos_std=1.0,
              init_gyro_bias_std=0.01, init_accel_bias_std=0.1, delay=32, g=G0, tilt_align_std=0.05235987755982988,
              gnss_reject_k=10, std_max_att=0.5, std_max_vel=20.0, std_max_pos=200.0, std_max_gyro_bias=0.05,
              std_max_accel_bias=1.0, gnss_wander_h=1.0, gnss_wander_v=2.0, gnss_wander_tau=10.0, baro_bias_std=0.5,
              baro_bias_tau=30.0)
NX = 19  # error states

RUNS, T_MC = 100, 20.0  # Monte Carlo: runs, seconds each
T_REF = 5.0  # numpy transcription against C
T_F32 = 600.0  # float32 against double; also the length of the shared truth


def qexp_rows(th: np.ndarray) -> np.ndarray:
    """q{theta} of each row of th (n, 3), the header's closed form (small-angle branch below 1e-10 rad)."""
    a = np.linalg.norm(th, axis=1, keepdims=True)
    small = a < 1e-10
    k = np.where(small, 0.5, np.sin(0.5 * a) / np.where(small, 1.0, a))
    return np.concatenate([np.where(small, 1.0, np.cos(0.5 * a)), k * th], 1)


def rot_rows(q: np.ndarray) -> np.ndarray:
    """R(q) of each row of q (n, 4): (n, 3, 3)."""
    w, x, y, z = q.T
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                     np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                     np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def truth_path(n: int):
    """q, v, p at samples 0..n, and the body rate and specific force of each sample interval.

    The filter's discrete kinematics, vectorised: v[k+1] = v[k] + a[k] dt and p[k+1] = p[k] + v[k] dt
    + a[k] dt^2 / 2 as cumulative sums; q[k+1] = q[k] (x) q{w[k] dt} as a prefix product (a
    Hillis-Steele scan: the Hamilton product is associative, so q[k] = q[0] (x) q{w[0] dt} (x) ... in
    log2(n) vectorised passes, normalised after each; the same quaternions as the step-by-step
    recursion to rounding)."""
    t = np.arange(n) * DT
    ph, th = 0.3 * np.sin(0.7 * t), 0.25 * np.sin(0.5 * t + 1)
    dph, dth, dps = 0.21 * np.cos(0.7 * t), 0.125 * np.cos(0.5 * t + 1), 0.1 + 0.1 * np.cos(0.2 * t)
    w = np.stack([dph - np.sin(th) * dps, np.cos(ph) * dth + np.cos(th) * np.sin(ph) * dps,
                  -np.sin(ph) * dth + np.cos(th) * np.cos(ph) * dps], 1)
    a = np.stack([-0.8 * np.sin(0.1 * t), 0.8 * np.cos(0.1 * t), 0.15 * np.cos(0.3 * t)], 1)
    th0 = 0.25 * np.sin(1.0)
    q = np.concatenate([[[np.cos(th0 / 2), 0, np.sin(th0 / 2), 0]], qexp_rows(w * DT)])
    d = 1
    while d < len(q):
        q[d:] = qmul(q[:-d], q[d:])
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        d *= 2
    v = np.cumsum(np.concatenate([[[8.0, 0, 0]], a * DT]), 0)
    p = np.cumsum(np.concatenate([[[0.0, 0, 0]], v[:-1] * DT + 0.5 * a * DT * DT]), 0)
    f = np.einsum("kji,kj->ki", rot_rows(q[:-1]), a - [0, 0, G0])  # R(q)^T (a - g_vec)
    return q, v, p, w, f


def prefix(truth, n: int):
    """The first n samples of a truth_path (the same numbers as truth_path(n))."""
    q, v, p, w, f = truth
    return q[:n + 1], v[:n + 1], p[:n + 1], w[:n], f[:n]


def gauss_markov(rng, sigma: np.ndarray, tau: np.ndarray, n: int) -> np.ndarray:
    """(n + 1, m) samples at DT of m first-order Gauss-Markov processes, stationary from sample 0:
    x_0 = sigma z_0, x_k = phi x_(k-1) + sigma sqrt(1 - phi^2) z_k, phi = exp(-DT / tau). Vectorised
    as x_k = phi^k (x_0 + sum_j phi^-j e_j) over blocks short enough (phi^-L <= e^4) to keep the
    scaled sums exact to rounding."""
    phi = np.exp(-DT / tau)
    e = sigma * np.sqrt(1 - phi**2) * rng.normal(size=(n, len(sigma)))
    x = np.empty((n + 1, len(sigma)))
    x[0] = sigma * rng.normal(size=len(sigma))
    L = max(1, int(4 * tau.min() / DT))
    for a in range(0, n, L):
        k = np.arange(1, min(L, n - a) + 1)[:, None]
        x[a + 1:a + 1 + len(k)] = phi**k * (x[a] + np.cumsum(e[a:a + len(k)] * phi**-k, 0))
    return x


def yaw(q: np.ndarray) -> np.ndarray:
    q = np.atleast_2d(q)
    return np.arctan2(2 * (q[:, 1] * q[:, 2] + q[:, 0] * q[:, 3]), 1 - 2 * (q[:, 2] ** 2 + q[:, 3] ** 2))


def run_inputs(truth, seed: int, n: int):
    """One run's sensor readings and the filter's initial estimate (errors drawn from P0)."""
    q, v, p, w, f = truth
    rng = np.random.default_rng(seed)
    c = PARAMS
    bg = rng.normal(0, c["init_gyro_bias_std"], 3)
    ba = rng.normal(0, c["init_accel_bias_std"], 3)
    gyro = w[:n] + bg + rng.normal(0, c["gyro_noise"] / np.sqrt(DT), (n, 3))
    accel = f[:n] + ba + rng.normal(0, c["accel_noise"] / np.sqrt(DT), (n, 3))
    bias = gauss_markov(rng, np.array([c["gnss_wander_h"], c["gnss_wander_h"], c["gnss_wander_v"], c["baro_bias_std"]]),
                        np.array([c["gnss_wander_tau"]] * 3 + [c["baro_bias_tau"]]), len(p) - 1)
    gnss = np.concatenate([p + bias[:, :3], v], 1) + np.concatenate([rng.normal(0, c["gnss_pos"], p.shape),
                                                                      rng.normal(0, c["gnss_vel"], v.shape)], 1)
    baro = -p[:, 2] + bias[:, 3] + rng.normal(0, c["baro"], len(p))
    mag = yaw(q) + rng.normal(0, c["mag_yaw"], len(q))
    dth = rng.normal(0, c["init_att_std"], 3)
    q0 = qmul(q[0], qexp_rows(-dth[None])[0])  # q_true = q0 (x) q{dth}
    p0 = p[0] - rng.normal(0, c["init_pos_std"], 3)
    v0 = v[0] - rng.normal(0, c["init_vel_std"], 3)
    return dict(bg=bg, ba=ba, bias=bias, gyro=gyro, accel=accel, gnss=gnss, baro=baro, mag=mag, q0=q0, p0=p0, v0=v0)


class CEskf:
    """The C filter of one precision: functions bound, structs and numpy views of their members made
    once; start() loads one run's inputs (kept alive here, passed to C by address)."""

    STATE = ("q", "v", "p", "bg", "ba", "bp", "oq", "ov", "op", "fused", "rejected", "q_n", "innov_pos", "var_pos",
             "innov_vel", "var_vel")
    OUTPUT = ("q", "pos", "gyro_bias", "fused", "rejected")

    def __init__(self, precision: str, params: dict = PARAMS):
        core = _core.load(precision)
        T, lib = core.T.by_c_name, core.lib
        real = core.T.real
        self.np_real = np.float64 if real is C.c_double else np.float32
        self.esz = np.dtype(self.np_real).itemsize
        fns = {}
        for name, args in (("tt_eskf_init", [C.c_void_p] * 5), ("tt_eskf_predict", [C.c_void_p] * 4 + [real]),
                           ("tt_eskf_fuse_gnss", [C.c_void_p] * 4 + [C.c_int]),
                           ("tt_eskf_fuse_baro", [C.c_void_p, C.c_void_p, real, C.c_int]),
                           ("tt_eskf_fuse_mag_yaw", [C.c_void_p, C.c_void_p, real, C.c_int]),
                           ("tt_eskf_output_get", [C.c_void_p] * 3)):
            fn = getattr(lib, name)
            fn.argtypes, fn.restype = args, C.c_int
            fns[name] = fn
        self.fns = fns
        self.p = T["tt_eskf_params"]()
        for k, v in params.items():
            setattr(self.p, k, v)
        self.s = T["tt_eskf_state"]()
        self.o = T["tt_eskf_output"]()
        self.pp, self.sp, self.op = C.addressof(self.p), C.addressof(self.s), C.addressof(self.o)
        self.P = np.ctypeslib.as_array(self.s.P)
        self.view = {k: np.ctypeslib.as_array(getattr(self.s, k)) for k in self.STATE}
        self.out = {k: np.ctypeslib.as_array(getattr(self.o, k)) for k in self.OUTPUT}

    def start(self, inp: dict) -> CEskf:
        self.inp = {k: np.ascontiguousarray(inp[k], self.np_real) for k in ("gyro", "accel", "gnss", "q0", "p0", "v0")}
        a = self.inp
        self.g0, self.a0, self.z0 = a["gyro"].ctypes.data, a["accel"].ctypes.data, a["gnss"].ctypes.data
        self.baro, self.mag = inp["baro"].tolist(), inp["mag"].tolist()
        assert self.fns["tt_eskf_init"](self.pp, self.sp, a["q0"].ctypes.data, a["p0"].ctypes.data,
                                        a["v0"].ctypes.data) == 0
        return self

    def run(self, j0: int, j1: int):
        """IMU samples j0+1 .. j1 (input rows j0 .. j1-1), each followed by the measurements of the
        module docstring that fall on it; every call must return TT_OK."""
        f = self.fns
        predict, gnss, baro_f, mag_f = f["tt_eskf_predict"], f["tt_eskf_fuse_gnss"], f["tt_eskf_fuse_baro"], \
            f["tt_eskf_fuse_mag_yaw"]
        pp, sp, g0, a0, z0 = self.pp, self.sp, self.g0, self.a0, self.z0
        st3, st6 = 3 * self.esz, 6 * self.esz
        baro, mag = self.baro, self.mag
        rc = 0
        for j in range(j0 + 1, j1 + 1):
            k = (j - 1) * st3
            rc |= predict(pp, sp, g0 + k, a0 + k, DT)
            if j % GNSS_EVERY == 0 and j >= GNSS_DELAY:
                z = z0 + (j - GNSS_DELAY) * st6
                rc |= gnss(pp, sp, z, z + st3, GNSS_DELAY)
            if j % BARO_EVERY == 0 and j >= BARO_DELAY:
                rc |= baro_f(pp, sp, baro[j - BARO_DELAY], BARO_DELAY)
            if j % MAG_EVERY == 0:
                rc |= mag_f(pp, sp, mag[j], 0)
        assert rc == 0

    def output(self) -> dict:
        """tt_eskf_output_get; views of the output's members (copy what must outlive the next call)."""
        self.fns["tt_eskf_output_get"](self.pp, self.sp, self.op)
        return self.out

    def nominal(self):
        return [self.view[k].astype(float) for k in ("q", "v", "p", "bg", "ba", "bp", "oq", "ov", "op")] + \
            [np.array([self.s.bb])]


class NumpyDriver:
    """NumpyEskf on the same inputs as CEskf."""

    def __init__(self, inp):
        self.inp = inp
        self.f = NumpyEskf(PARAMS, inp["q0"], inp["p0"], inp["v0"])

    def run(self, j0: int, j1: int):
        """The call sequence of CEskf.run, written independently as plain calls."""
        f, inp = self.f, self.inp
        for k in range(j0, j1):
            f.predict(inp["gyro"][k], inp["accel"][k], DT)
            j = k + 1  # samples consumed: the truth now is index j
            if j % GNSS_EVERY == 0 and j >= GNSS_DELAY:
                f.fuse_gnss(inp["gnss"][j - GNSS_DELAY, :3], inp["gnss"][j - GNSS_DELAY, 3:], GNSS_DELAY)
            if j % BARO_EVERY == 0 and j >= BARO_DELAY:
                f.fuse_baro(float(inp["baro"][j - BARO_DELAY]), BARO_DELAY)
            if j % MAG_EVERY == 0:
                f.fuse_mag_yaw(float(inp["mag"][j]), 0)


def qlog_err(q_est: np.ndarray, q_true: np.ndarray) -> np.ndarray:
    """dtheta with q_true = q_est (x) q{dtheta}; rows of (..., 4) stacks or single quaternions."""
    e = qmul(np.asarray(q_est) * [1, -1, -1, -1], q_true)
    e = np.where(e[..., :1] < 0, -e, e)
    n = np.linalg.norm(e[..., 1:], axis=-1, keepdims=True)
    return 2 * np.arctan2(n, e[..., :1]) * np.divide(e[..., 1:], n, out=np.zeros_like(e[..., 1:]), where=n > 0)


@pytest.fixture(scope="module")
def truth():
    return truth_path(int(round(T_F32 / DT)))


@pytest.fixture(scope="module")
def monte_carlo(truth):
    """NEES (RUNS, epochs) at every GNSS epoch (10 Hz) and NIS (RUNS, fixes) of every GNSS fix fused."""
    n = int(round(T_MC / DT))
    tr = prefix(truth, n)
    q, v, p = tr[:3]
    E = n // GNSS_EVERY
    f = CEskf("float64")
    V = f.view
    sq, sv, sp, sbg, sba = np.empty((E, 4)), np.empty((E, 3)), np.empty((E, 3)), np.empty((E, 3)), np.empty((E, 3))
    sb = np.empty((E, 4))
    sP, h, cnt, y, S = np.empty((E, NX, NX)), np.empty(E, int), np.empty(E, int), np.empty((E, 6)), np.empty((E, 6))
    nees, nis = np.empty((RUNS, E)), []
    for seed in range(RUNS):
        inp = run_inputs(tr, seed, n)
        f.start(inp)
        for e in range(E):
            j = (e + 1) * GNSS_EVERY
            f.run(j - GNSS_EVERY, j)
            sq[e], sv[e], sp[e], sbg[e], sba[e], sP[e] = V["q"], V["v"], V["p"], V["bg"], V["ba"], f.P
            sb[e, :3], sb[e, 3] = V["bp"], f.s.bb
            h[e] = j - f.s.buf_n  # the horizon's sample
            cnt[e] = V["fused"][0] + V["rejected"][0]
            y[e, :3], y[e, 3:], S[e, :3], S[e, 3:] = V["innov_pos"], V["innov_vel"], V["var_pos"], V["var_vel"]
        assert f.s.status == 0 and V["rejected"].sum() < 5
        dx = np.concatenate([qlog_err(sq, q[h]), v[h] - sv, p[h] - sp, inp["bg"] - sbg, inp["ba"] - sba,
                             inp["bias"][h] - sb], 1)
        nees[seed] = np.einsum("ei,ei->e", dx, np.linalg.solve(sP, dx[..., None])[..., 0])
        new = np.diff(cnt, prepend=0)
        assert set(new.tolist()) <= {0, 3}  # at most one fix (3 position scalars) reached the horizon per epoch
        nis.append(np.sum(y[new > 0] ** 2 / S[new > 0], 1))
    assert len({len(x) for x in nis}) == 1  # the same fixes in every run
    return nees, np.array(nis)


def test_monte_carlo_nees(monte_carlo):
    nees, _ = monte_carlo
    anees = nees.mean(0)  # over the runs, at each 10 Hz epoch
    lo, hi = chdtri(NX * RUNS, [0.975, 0.025]) / RUNS  # 19 dof per run
    inside = np.mean((anees >= lo) & (anees <= hi))
    print(f"ANEES over {RUNS} runs, {len(anees)} epochs: mean {anees.mean():.2f}, 95 % bounds [{lo:.2f}, {hi:.2f}]"
          f" (chi2 of {NX * RUNS} dof / {RUNS}), inside {100 * inside:.1f} % of epochs")
    assert len(anees) == 200
    assert lo <= anees.mean() <= hi
    assert inside >= 0.90


def test_monte_carlo_nis(monte_carlo):
    _, nis = monte_carlo
    anis = nis.mean(0)
    lo, hi = chdtri(6 * RUNS, [0.975, 0.025]) / RUNS  # 6 sequential scalar innovations per fix
    inside = np.mean((anis >= lo) & (anis <= hi))
    print(f"ANIS (GNSS) over {RUNS} runs, {len(anis)} fixes: mean {anis.mean():.2f}, 95 % bounds [{lo:.2f}, {hi:.2f}]"
          f" (chi2 of {6 * RUNS} dof / {RUNS}), inside {100 * inside:.1f} % of fixes")
    assert len(anis) == 198
    assert lo <= anis.mean() <= hi
    assert inside >= 0.90


def test_numpy_transcription_matches_c(truth):
    n = int(round(T_REF / DT))
    tr = prefix(truth, n)
    inp = run_inputs(tr, 123, n)
    c, r = CEskf("float64").start(inp), NumpyDriver(inp)
    g = r.f
    worst, queued = 0.0, np.zeros(3, int)
    for j in range(0, n, 10):  # the same call sequence on both, compared every 50 ms
        c.run(j, j + 10)
        r.run(j, j + 10)
        for a, b in zip(c.nominal(), [g.q, g.v, g.p, g.bg, g.ba, g.bp, g.oq, g.ov, g.op, np.array([g.bb])], strict=True):
            worst = max(worst, float(np.max(np.abs(a - b) / np.maximum(1, np.abs(b)))))
        worst = max(worst, float(np.max(np.abs(c.P - g.P))) / float(np.max(np.abs(g.P))))
        assert c.s.buf_n == len(g.buf)
        q_n = [len(g.queues[k]) for k in ("gnss", "baro", "mag")]
        assert c.view["q_n"].tolist() == q_n
        queued = np.maximum(queued, q_n)
    o = c.output()
    assert o["fused"].tolist() == list(g.fused) and o["rejected"].tolist() == list(g.rejected)
    assert (o["fused"] > 0).all()  # GNSS position, GNSS velocity, baro and mag all fused
    assert c.s.buf_n == PARAMS["delay"] and (queued > 0).all()  # the horizon D behind, every kind waited in its queue
    print(f"numpy transcription vs C (double), {T_REF:g} s: worst relative difference {worst:.2e};"
          f" fused {o['fused'].tolist()}, most queued {queued.tolist()}")
    assert worst < 1e-9


def test_float32_against_double_600s(truth):
    q, v, p = truth[:3]
    n = len(truth[3])
    inp = run_inputs(truth, 7, n)
    every = 200
    E = n // every
    rec = {}
    for prec in ("float64", "float32"):
        f = CEskf(prec).start(inp)
        pos, qq, bg = np.empty((E, 3)), np.empty((E, 4)), np.empty((E, 3))
        for e in range(E):
            f.run(e * every, (e + 1) * every)
            o = f.output()
            pos[e], qq[e], bg[e] = o["pos"], o["q"], o["gyro_bias"]
        assert f.s.status == 0
        rec[prec] = pos, qq, bg
    (p64, q64, b64), (p32, q32, b32) = rec["float64"], rec["float32"]
    dpos = np.max(np.abs(p64 - p32), 1)
    datt = np.linalg.norm(qlog_err(q64, q32), axis=1)
    dbg = np.max(np.abs(b64 - b32), 1)
    errs = np.max(np.abs(p64 - p[every::every]), 1)
    print(f"float32 vs double over {T_F32:g} s: max |dpos| {dpos.max():.3e} m, max attitude {datt.max():.3e} rad,"
          f" max |db_g| {dbg.max():.3e} rad/s (double's own max position error {errs.max():.3f} m)")
    assert len(dpos) == 600
    assert dpos.max() < 5e-3  # measured 1.8e-4 m
    assert datt.max() < 1e-4  # 6.9e-6 rad
    assert dbg.max() < 2e-5  # 1.4e-6 rad/s
