"""An independent generator of a joint log (numpy and scipy's matrix exponential, its
own truth): a motor ``B`` and a link ``J`` joined by a spring ``K`` and a damper ``D``,
driven open loop by a multisine torque through the joint resonance, integrated exactly
for the command held over each tick; both angles quantised by their encoders, the
joint torque measured with noise.  Nothing of flexjoint is used."""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm


def generate(
    seed: int = 0,
    B: float = 2.3,
    J: float = 1.0,
    K: float = 2.0e4,
    D: float = 18.9,
    Ts: float = 1e-3,
    duration: float = 30.0,
    counts: int = 2**13,
    tau_noise: float = 0.01,
):
    """``dict(t, u, theta, q, tau_s, truth)``: ``theta`` and ``q`` quantised to
    ``counts`` per turn (no delay), ``tau_s = K (theta - q) + D (dtheta - dq)`` of the
    true states plus white noise of ``tau_noise`` Nm."""
    rng = np.random.default_rng(seed)
    n = int(round(duration / Ts))
    t = np.arange(n) * Ts
    freqs = np.linspace(0.5, 60.0, 40)
    ph = rng.uniform(0, 2 * math.pi, freqs.size)
    u = 40.0 * np.sum(np.sin(2 * math.pi * freqs[:, None] * t[None, :] + ph[:, None]), 0)
    u /= math.sqrt(freqs.size / 2.0)
    # x = (theta, q, dtheta, dq); a small centring spring keeps the pair from drifting
    k0 = 1.0
    A = np.array(
        [
            [0, 0, 1, 0],
            [0, 0, 0, 1],
            [-K / B, K / B, -D / B, D / B],
            [K / J, -(K + k0) / J, D / J, -D / J],
        ],
        float,
    )
    Bu = np.array([0, 0, 1 / B, 0], float)
    M = np.zeros((5, 5))
    M[:4, :4], M[:4, 4] = A * Ts, Bu * Ts
    E = expm(M)
    Phi, G = E[:4, :4], E[:4, 4]
    x = np.zeros(4)
    X = np.empty((n, 4))
    for k in range(n):
        X[k] = x
        x = Phi @ x + G * u[k]
    qz = 2 * math.pi / counts
    tau = K * (X[:, 0] - X[:, 1]) + D * (X[:, 2] - X[:, 3])
    return {
        "t": t,
        "u": u,
        "theta": np.round(X[:, 0] / qz) * qz,
        "q": np.round(X[:, 1] / qz) * qz,
        "tau_s": tau + tau_noise * rng.standard_normal(n),
        "truth": {"K": K, "D": D},
        "quantum": qz,
    }
