"""An independent generator of a motor log (plain numpy, its own truth): the motor side
``B theta'' + D theta' = u - tau_s`` under a PD with a multisine added to the command,
discretised exactly for the command held over each tick, a joint torque ``tau_s`` that
is a smooth load, logged with a noisy sensor, and the angle quantised and measured one
tick late.  Nothing of flexjoint is used."""

from __future__ import annotations

import math

import numpy as np


def generate(
    seed: int = 0,
    B: float = 0.8,
    D: float = 0.05,
    Ts: float = 1e-3,
    duration: float = 40.0,
    tau_noise: float = 0.5,
    counts: int = 2**17,
    delay: int = 1,
    latency: float = 0.0,
):
    """``dict(t, u, theta, tau_s, truth)``; ``tau_s`` carries white noise of
    ``tau_noise`` Nm RMS (the torque input ``u - tau_s`` of the motor model is then
    noisy), ``theta[k]`` is the angle of tick ``k - delay`` quantised, latched
    ``latency`` ticks (a fraction, 0 <= latency < 1) before that tick: a sensor whose
    latency is not a whole number of ticks."""
    rng = np.random.default_rng(seed)
    n = int(round(duration / Ts))
    t = np.arange(n) * Ts
    freqs = np.linspace(0.2, 15.0, 30)
    phases = rng.uniform(0, 2 * math.pi, freqs.size)
    r = 3.0 * np.sum(np.sin(2 * math.pi * freqs[:, None] * t[None, :] + phases[:, None]), 0)
    r /= math.sqrt(freqs.size / 2.0)
    load = 2.0 * np.sin(2 * math.pi * 0.37 * t) + 0.8 * np.sin(2 * math.pi * 2.3 * t + 1.0)
    q = 2 * math.pi / counts
    e = math.exp(-D * Ts / B)
    g_v = (1.0 - e) / D
    g_tv = (B / D) * (1.0 - e)
    g_tw = (Ts - (B / D) * (1.0 - e)) / D
    Kc, Kd = 50.0, 5.0
    th = v = 0.0
    hist = [0.0] * (delay + 1)
    u = np.empty(n)
    meas = np.empty(n)
    prev = 0.0
    latched = 0.0  # the angle `latency` ticks before this tick
    tau = (1.0 - latency) * Ts
    e_l = math.exp(-D * tau / B)
    l_tv = (B / D) * (1.0 - e_l)
    l_tw = (tau - (B / D) * (1.0 - e_l)) / D
    for k in range(n):
        hist = hist[1:] + [round((latched if latency else th) / q) * q]
        m = hist[0]
        vel = (m - prev) / Ts if k else 0.0
        prev = m
        u[k] = -Kc * m - Kd * vel + r[k]
        meas[k] = m
        w = u[k] - load[k]
        latched = th + l_tv * v + l_tw * w  # exact for w held, (1 - latency) Ts on
        th, v = th + g_tv * v + g_tw * w, e * v + g_v * w
    return {
        "t": t,
        "u": u,
        "theta": meas,
        "tau_s": load + tau_noise * rng.standard_normal(n),
        "truth": {"Bn": B, "Dn": D},
    }
