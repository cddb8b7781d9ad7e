"""Plain-numpy reference of the navigation filter, written from the equations of
core/include/tiltri/flight/tt_eskf.h (its header comment), not from eskf.c.

Nominal x = (q, v, p, b_g, b_a, b_p, b_b) at the horizon; error state (dtheta local, dv, dp, db_g,
db_a, db_p, db_b); P 19x19, the GNSS position bias b_p and the barometer bias b_b first-order
Gauss-Markov states. Prediction (Sola (260), (268)-(269), and b <- exp(-dt/tau) b with
Q = sigma^2 (1 - exp(-2 dt/tau))) as one dense F P F^T, scalar updates (GNSS position h = p + b_p,
baro h = -p_D + b_b) with gate, Joseph form, injection and reset (Sola 7.1, 7.2), the delayed
horizon of D samples with a FIFO queue per measurement kind, and the output predictor by
re-propagation through the buffered samples.
"""

from __future__ import annotations

from collections import deque

import numpy as np

SMALL_ANGLE = 1e-10
N = 19  # error states: dtheta 0-2, dv 3-5, dp 6-8, db_g 9-11, db_a 12-14, db_p 15-17, db_b 18


def skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a (x) b, Hamilton: [w1 w2 - v1.v2, w1 v2 + w2 v1 + v1 x v2], written out by component (np.cross
    costs tens of microseconds on 3-vectors); a and b may also be stacks (..., 4)."""
    aw, ax, ay, az = np.asarray(a).T
    bw, bx, by, bz = np.asarray(b).T
    return np.array([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw]).T


def qexp(th: np.ndarray) -> np.ndarray:
    a = np.linalg.norm(th)
    if a < SMALL_ANGLE:
        return np.concatenate(([1.0], 0.5 * th))
    return np.concatenate(([np.cos(a / 2)], np.sin(a / 2) / a * th))


def rot(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def euler(q: np.ndarray) -> np.ndarray:
    R = rot(q)
    return np.array([np.arctan2(R[2, 1], R[2, 2]), np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0])),
                     np.arctan2(R[1, 0], R[0, 0])])


class NumpyEskf:
    """p: a mapping of the params' names (tt_eskf_params) to values."""

    def __init__(self, p: dict, q0, p0, v0):
        self.c = dict(p)
        c = self.c
        q = np.asarray(q0, float)
        self.q = q / np.linalg.norm(q)
        self.v = np.asarray(v0, float).copy()
        self.p = np.asarray(p0, float).copy()
        self.bg = np.zeros(3)
        self.ba = np.zeros(3)
        self.bp = np.zeros(3)
        self.bb = 0.0
        # the sensor biases' std and correlation time, per state 15..18
        self.b_sigma = np.array([c["gnss_wander_h"], c["gnss_wander_h"], c["gnss_wander_v"], c["baro_bias_std"]])
        self.b_tau = np.array([c["gnss_wander_tau"]] * 3 + [c["baro_bias_tau"]])
        sd = np.concatenate([np.repeat([c["init_att_std"], c["init_vel_std"], c["init_pos_std"],
                                        c["init_gyro_bias_std"], c["init_accel_bias_std"]], 3), self.b_sigma])
        self.P = np.diag(sd**2)  # the biases at their stationary variance
        self.D = int(c["delay"])
        self.buf: deque = deque()
        self.queues = {"gnss": deque(), "baro": deque(), "mag": deque()}  # [wait, z]
        self.fused = np.zeros(4, int)
        self.rejected = np.zeros(4, int)
        self.gnss_run = 0
        self.innov = {"pos": np.zeros(3), "vel": np.zeros(3), "baro": 0.0, "mag": 0.0}
        self.var = {"pos": np.zeros(3), "vel": np.zeros(3), "baro": 0.0, "mag": 0.0}
        self.ratio = {"pos": np.zeros(3), "vel": np.zeros(3), "baro": 0.0, "mag": 0.0}
        self.gyro_last = np.zeros(3)
        self._output()

    # -- model ------------------------------------------------------------------------------
    def _nominal(self, q, v, p, imu):
        w_m, a_m, dt = imu
        R = rot(q)
        acc = R @ (a_m - self.ba) + np.array([0.0, 0.0, self.c["g"]])
        p = p + v * dt + 0.5 * acc * dt * dt
        v = v + acc * dt
        q = qmul(q, qexp((w_m - self.bg) * dt))
        return q / np.linalg.norm(q), v, p

    def _predict_horizon(self, imu):
        w_m, a_m, dt = imu
        c = self.c
        R = rot(self.q)
        a = a_m - self.ba
        phi = np.exp(-dt / self.b_tau)
        F = np.eye(N)
        F[0:3, 0:3] = rot(qexp((w_m - self.bg) * dt)).T
        F[0:3, 9:12] = -np.eye(3) * dt
        F[3:6, 0:3] = -R @ skew(a) * dt
        F[3:6, 12:15] = -R * dt
        F[6:9, 3:6] = np.eye(3) * dt
        F[15:19, 15:19] = np.diag(phi)
        Q = np.diag(np.concatenate([np.repeat([c["gyro_noise"]**2 * dt, c["accel_noise"]**2 * dt, 0.0,
                                               c["gyro_bias_rw"]**2 * dt, c["accel_bias_rw"]**2 * dt], 3),
                                    self.b_sigma**2 * (1 - np.exp(-2 * dt / self.b_tau))]))
        P = F @ self.P @ F.T + Q
        self.P = 0.5 * (P + P.T)
        self.q, self.v, self.p = self._nominal(self.q, self.v, self.p, imu)
        self.bp = phi[:3] * self.bp
        self.bb = phi[3] * self.bb

    def _scalar(self, H, y, r2):
        S = H @ self.P @ H + r2
        ratio = y * y / (self.c["gate"] ** 2 * S)
        if not (S > 0) or not (ratio <= 1):
            return False, S, ratio
        K = self.P @ H / S
        dx = K * y
        IKH = np.eye(N) - np.outer(K, H)
        P = IKH @ self.P @ IKH.T + r2 * np.outer(K, K)
        G = np.eye(N)
        G[0:3, 0:3] = np.eye(3) - skew(0.5 * dx[0:3])
        P = G @ P @ G.T
        self.P = 0.5 * (P + P.T)
        q = qmul(self.q, qexp(dx[0:3]))
        self.q = q / np.linalg.norm(q)
        self.v = self.v + dx[3:6]
        self.p = self.p + dx[6:9]
        self.bg = self.bg + dx[9:12]
        self.ba = self.ba + dx[12:15]
        self.bp = self.bp + dx[15:18]
        self.bb = self.bb + dx[18]
        return True, S, ratio

    def _count(self, kind, ok):
        (self.fused if ok else self.rejected)[kind] += 1

    def _fuse(self, which, z):
        c = self.c
        if which == "gnss":
            bad = False
            for i in range(6):
                H = np.zeros(N)
                ax = i % 3
                if i < 3:
                    H[6 + ax] = 1.0
                    H[15 + ax] = 1.0
                    y = z[i] - (self.p[ax] + self.bp[ax])
                    ok, S, r = self._scalar(H, y, c["gnss_pos"] ** 2)
                    key = "pos"
                else:
                    H[3 + ax] = 1.0
                    y = z[i] - self.v[ax]
                    ok, S, r = self._scalar(H, y, c["gnss_vel"] ** 2)
                    key = "vel"
                self.innov[key][ax], self.var[key][ax], self.ratio[key][ax] = y, S, r
                self._count(0 if i < 3 else 1, ok)
                bad |= not ok
            self.gnss_run = self.gnss_run + 1 if bad else 0
        elif which == "baro":
            H = np.zeros(N)
            H[8] = -1.0
            H[18] = 1.0
            y = z - (-self.p[2] + self.bb)
            ok, S, r = self._scalar(H, y, c["baro"] ** 2)
            self.innov["baro"], self.var["baro"], self.ratio["baro"] = y, S, r
            self._count(2, ok)
        else:
            R = rot(self.q)
            n = R[0, 0] ** 2 + R[1, 0] ** 2
            d = z - np.arctan2(R[1, 0], R[0, 0])
            y = np.arctan2(np.sin(d), np.cos(d))
            self.innov["mag"] = y
            if n < 1e-6:
                self.var["mag"], self.ratio["mag"] = 0.0, 0.0
                self._count(3, False)
                return
            H = np.zeros(N)
            H[1] = (R[1, 0] * R[0, 2] - R[0, 0] * R[1, 2]) / n
            H[2] = (R[0, 0] * R[1, 1] - R[1, 0] * R[0, 1]) / n
            ok, S, r = self._scalar(H, y, c["mag_yaw"] ** 2)
            self.var["mag"], self.ratio["mag"] = S, r
            self._count(3, ok)

    # -- horizon ----------------------------------------------------------------------------
    def _serve(self, advance: bool) -> bool:
        any_fused = False
        for which in ("gnss", "baro", "mag"):
            qu = self.queues[which]
            if advance:
                for e in qu:
                    e[0] -= 1
            while qu and qu[0][0] <= 0:
                self._fuse(which, qu.popleft()[1])
                any_fused = True
        return any_fused

    def _output(self):
        q, v, p = self.q, self.v, self.p
        for imu in self.buf:
            q, v, p = self._nominal(q, v, p, imu)
        self.oq, self.ov, self.op = q, v, p

    def predict(self, gyro, accel, dt):
        imu = (np.asarray(gyro, float), np.asarray(accel, float), float(dt))
        self.gyro_last = imu[0]
        self.buf.append(imu)
        fused = False
        while len(self.buf) > self.D:
            self._predict_horizon(self.buf.popleft())
            fused |= self._serve(True)
        if fused or self.D == 0:
            self._output()  # re-propagation from the horizon through the buffer
        else:  # the new sample alone: the same numbers as re-propagating (the header)
            self.oq, self.ov, self.op = self._nominal(self.oq, self.ov, self.op, imu)

    def _measure(self, which, z, delay):
        wait = len(self.buf) - delay
        if wait <= 0 and not self.queues[which]:
            self._fuse(which, z)
        else:
            self.queues[which].append([wait, z])
            if wait <= 0:
                self._serve(False)
        self._output()

    def fuse_gnss(self, pos, vel, delay):
        self._measure("gnss", np.concatenate((pos, vel)).astype(float), delay)

    def fuse_baro(self, h_up, delay):
        self._measure("baro", float(h_up), delay)

    def fuse_mag_yaw(self, yaw, delay):
        self._measure("mag", float(yaw), delay)

    @property
    def std(self) -> np.ndarray:
        return np.sqrt(np.diag(self.P))
