"""An independent generator of a friction bench log (plain Python floats, its own
truth): a motor with LuGre friction, first under a position PD along velocity plateaus
of both signs, then open loop under a small torque oscillation (the pre-sliding test of
docs/identify.md, at a given fraction of the break-away torque).  Controller ticks every
``Ts``, the angle quantised to ``counts`` per turn and measured ``delay`` ticks late,
torque noise on the applied command.  Nothing of flexjoint is used.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Bench:
    B: float = 0.6  # motor inertia [kg m^2]
    f_c: float = 8.0  # Coulomb [Nm]
    f_s: float = 10.0  # static (break-away) [Nm]
    v_s: float = 0.02  # Stribeck velocity [rad/s]
    f_v: float = 10.0  # viscous [Nm s/rad]
    sigma0: float = 1500.0  # bristle stiffness [Nm/rad]
    sigma1: float = 60.0  # bristle damping [Nm s/rad]


SPEEDS = (0.004, 0.008, 0.015, 0.03, 0.06, 0.15, 0.5)  # plateau speeds [rad/s], each sign


def _plateau_reference(hold: float, ramp: float):
    """Velocity reference: each speed of :data:`SPEEDS` for ``hold`` seconds, first
    positive then negative, joined by ramps of ``ramp`` seconds; returns (times, speeds)
    of the corners and the plateau windows."""
    corners = [(0.0, 0.0)]
    windows = []
    t = 0.5
    corners.append((t, 0.0))
    for sign in (1.0, -1.0):
        for v in SPEEDS:
            t += ramp
            corners.append((t, sign * v))
            windows.append((t, t + hold))
            t += hold
            corners.append((t, sign * v))
            t += ramp
            corners.append((t, 0.0))
    corners.append((t + 1.0, 0.0))
    return corners, windows


def generate(
    seed: int = 0,
    bench: Bench = Bench(),
    fraction: float = 0.5,
    Ts: float = 1e-3,
    h: float = 2e-4,
    counts: int = 2**17,
    torque_noise: float = 0.02,
    delay: int = 1,
    presliding: float = 8.0,
    latency: float = 0.0,
):
    """A log ``dict(t, u, theta, plateaus, presliding, truth, delay)``: ``u`` the command
    of each tick, ``theta`` the angle measured ``delay`` ticks before the tick's stamp,
    the plateau windows and the pre-sliding window [s] (ticks times), the truth.  The
    pre-sliding oscillation (0.5, 2 and 6 Hz, faded in and out over 1 s) peaks at
    ``fraction`` of the break-away torque ``f_s``.  ``latency`` (a fraction of a tick,
    a multiple of ``h / Ts``): the encoder latches that long before each tick, on top
    of the ``delay`` whole ticks (a sensor whose latency is not a whole number of
    ticks)."""
    rng = random.Random(seed)
    b = bench
    q = 2.0 * math.pi / counts
    hold = 3.0
    corners, windows = _plateau_reference(hold, 0.3)
    t_pd = corners[-1][0]
    t_end = t_pd + presliding + 0.5
    steps_tick = int(round(Ts / h))
    n_steps = int(round(t_end / h))
    Kp, Kd = 3000.0, 120.0
    th = v = z = 0.0
    ref = 0.0
    u_applied = 0.0
    seen = [0.0] * (delay + 1)
    log_t, log_u, log_th = [], [], []
    lag = int(round(latency * Ts / h))
    past = [0.0] * (lag + 1)  # the angle at the last lag + 1 fine steps, newest last
    ci = 0
    last_seen = vel = 0.0
    for n in range(n_steps):
        t = n * h
        past = past[1:] + [th]
        if n % steps_tick == 0:
            seen = seen[1:] + [round(past[0] / q) * q]
            meas = seen[0]
            if t < t_pd:
                while ci + 1 < len(corners) - 1 and corners[ci + 1][0] <= t:
                    ci += 1
                (ta, va), (tb, vb) = corners[ci], corners[ci + 1]
                vref = va + (vb - va) * (t - ta) / (tb - ta) if tb > ta else vb
                vel += 0.05 * ((meas - last_seen) / Ts - vel)  # a filtered difference
                u = Kp * (ref - meas) + Kd * (vref - vel)
                ref += vref * Ts
            else:
                s = t - t_pd
                y = (
                    math.sin(2 * math.pi * 0.5 * s)
                    + math.sin(2 * math.pi * 2.0 * s + 0.7)
                    + math.sin(2 * math.pi * 6.0 * s + 1.4)
                )
                fade = min(1.0, s, max(presliding - s, 0.0))
                u = fraction * b.f_s * y / 2.6 * fade
            last_seen = meas
            log_t.append(t)
            log_u.append(u)
            log_th.append(meas)
            u_applied = u + torque_noise * rng.gauss(0.0, 1.0)
        g = b.f_c + (b.f_s - b.f_c) * math.exp(-((v / b.v_s) ** 2))
        a_z = b.sigma0 * abs(v) / g
        e = math.exp(-a_z * h)
        gain = h if a_z * h < 1e-12 else (1.0 - e) / a_z
        z_new = e * z + gain * v
        F = b.sigma0 * z_new + b.sigma1 * (z_new - z) / h + b.f_v * v
        v += h * (u_applied - F) / b.B
        th += h * v
        z = z_new
    t = np.array(log_t)
    return {
        "t": t,
        "u": np.array(log_u),
        "theta": np.array(log_th),
        "plateaus": [(a + 0.8, c) for a, c in windows],
        "presliding": (t_pd + 1.0, t_pd + presliding - 1.0),
        "truth": b,
        "delay": delay,
    }
