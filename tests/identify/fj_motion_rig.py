"""An independent generator of real-robot-like friction logs (plain numpy, its own
truth): a motor with LuGre friction and a constant torque offset, driven by a PD along
a sum of sines at jittered controller ticks (4-6 ms), encoder quantisation, actuator
torque noise and a one-tick measurement delay.  Nothing of flexjoint is used, so a fit
that agrees with it is not our simulator agreeing with itself.

Many seeds run side by side (one column each), on a fine grid of ``h`` seconds; every
tick time is a multiple of ``h``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Truth:
    B: float = 0.05  # motor inertia [kg m^2]
    f_c: float = 0.8  # Coulomb [Nm]
    f_s: float = 1.0  # static [Nm]
    v_s: float = 0.05  # Stribeck velocity [rad/s]
    f_v: float = 0.3  # viscous [Nm s/rad]
    sigma0: float = 2000.0  # bristle stiffness [Nm/rad]
    sigma1: float = 20.0  # bristle damping [Nm s/rad]
    bias: float = 0.25  # constant torque the motor must overcome [Nm]

    def steady(self, v):
        v = np.asarray(v, float)
        g = self.f_c + (self.f_s - self.f_c) * np.exp(-((v / self.v_s) ** 2))
        return np.sign(v) * g + self.f_v * v


def generate(
    seeds,
    duration: float = 20.0,
    truth: Truth = Truth(),
    h: float = 4e-4,
    step_ms: tuple = (4.0, 6.0),
    counts: int = 2**17,
    torque_noise: float = 0.02,
    delay: int = 1,
):
    """Logs for each seed: a list of dicts with ``t, u, theta`` (arrays), ``truth`` and
    ``delay`` (row i's angle was measured at the stamp of row i - delay)."""
    seeds = list(seeds)
    S = len(seeds)
    rngs = [np.random.default_rng(s) for s in seeds]
    n_steps = int(round(duration / h))
    lo, hi = int(round(step_ms[0] * 1e-3 / h)), int(round(step_ms[1] * 1e-3 / h))
    gaps = np.stack([r.integers(lo, hi + 1, size=n_steps // lo + 2) for r in rngs])
    noise = np.stack([r.standard_normal(gaps.shape[1]) for r in rngs]) * torque_noise
    phase = np.array([r.uniform(0, 2 * np.pi) for r in rngs])
    amp = np.array([r.uniform(0.6, 1.0) for r in rngs])
    q = 2 * np.pi / counts
    p0 = truth
    Kp, Kd = 40.0, 1.2
    w1, w2 = 2 * np.pi * 0.25, 2 * np.pi * 0.9
    rows = np.arange(S)
    cnt = np.zeros(S, dtype=int)  # ticks so far
    next_tick = np.zeros(S, dtype=int)  # fine step of the next tick
    hist = np.zeros((S, delay + 1))  # the last delay + 1 quantised angles, newest last
    seen_prev = np.zeros(S)
    t_prev = np.zeros(S)
    th = np.zeros(S)
    v = np.zeros(S)
    z = np.zeros(S)
    u_applied = np.zeros(S)
    n_max = gaps.shape[1]
    log_t = np.zeros((S, n_max))
    log_u = np.zeros((S, n_max))
    log_th = np.zeros((S, n_max))
    for n in range(n_steps):
        due = rows[next_tick == n]
        if due.size:
            t = n * h
            hist[due, :-1] = hist[due, 1:]
            hist[due, -1] = np.round(th[due] / q) * q
            seen = hist[due, 0]  # measured `delay` ticks ago
            ref = amp[due] * (np.sin(w1 * t) + 0.4 * np.sin(w2 * t + phase[due]))
            dref = amp[due] * (w1 * np.cos(w1 * t) + 0.4 * w2 * np.cos(w2 * t + phase[due]))
            vel = np.where(
                cnt[due] > 0, (seen - seen_prev[due]) / np.maximum(t - t_prev[due], h), 0.0
            )
            u = Kp * (ref - seen) + Kd * (dref - vel) + 0.9 * p0.steady(dref)
            seen_prev[due], t_prev[due] = seen, t
            k = cnt[due]
            log_t[due, k], log_u[due, k], log_th[due, k] = t, u, seen
            u_applied[due] = u + noise[due, k]
            next_tick[due] = n + gaps[due, k]
            cnt[due] += 1
        # plant over one fine step: LuGre bristles exact for v held, then the motor
        g = p0.f_c + (p0.f_s - p0.f_c) * np.exp(-((v / p0.v_s) ** 2))
        a_z = p0.sigma0 * np.abs(v) / g
        e = np.exp(-a_z * h)
        gain = np.where(a_z * h < 1e-12, h, (1.0 - e) / np.where(a_z > 0, a_z, 1.0))
        z_new = e * z + gain * v
        F = p0.sigma0 * z_new + p0.sigma1 * (z_new - z) / h + p0.f_v * v
        v = v + h * (u_applied - F - p0.bias) / p0.B
        th = th + h * v
        z = z_new
    return [
        {
            "t": log_t[s, : cnt[s]].copy(),
            "u": log_u[s, : cnt[s]].copy(),
            "theta": log_th[s, : cnt[s]].copy(),
            "truth": truth,
            "delay": delay,
        }
        for s in range(S)
    ]
