"""L2 gain (H∞ figure) of Kim & Chung's PD/PID inner controller (Remarks 2-3).

The H∞ norm of the difference dynamics is computed on a frequency grid refined by a
bounded scalar search (no slycot needed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexjoint.errors import ParameterError, check_nonnegative, check_positive

from .qfilter import kim_gains

__all__ = ["L2Gain", "l2_gain"]


@dataclass(frozen=True)
class L2Gain:
    """Result of :func:`l2_gain`.

    Attributes
    ----------
    gain : float
        ``‖T_{w->z}‖∞``, L2 gain from the extended disturbance ``w`` to
        ``z = [S^{1/2} x; R^{1/2} a]``.
    gamma : float
        Prescribed ``γ``.
    satisfied : bool
        ``gain <= γ (1 + 1e-6)``: the criterion of eq. (13)/(15) holds.
    K : float
        ``K = k - 1/γ^2`` (>= 0).
    k : float
        Overall controller gain.
    gain_w_to_e : float
        ``‖T_{w->e}‖∞`` [rad/(N m)], worst-case position-error amplification.
    S, R : numpy.ndarray, float
        Weights used.
    """

    gain: float
    gamma: float
    satisfied: bool
    K: float
    k: float
    gain_w_to_e: float
    S: np.ndarray = field(repr=False)
    R: float = 0.0


def l2_gain(
    order: str,
    tau: float,
    Bn: float,
    Dn: float,
    gamma: float,
    B: float | None = None,
    D: float | None = None,
    S: Any = None,
    R: float | None = None,
) -> L2Gain:
    r"""L2-gain (H∞) figure of Kim & Chung's PD/PID inner controller for a ``γ``.

    Difference dynamics (Kim & Chung eq. 19) with ``e = θ_n - θ``, real
    inertia ``B`` and damping ``D``, compensation ``a`` and extended
    disturbance ``w``:

    .. math::

        B\ddot e + D\dot e = -a + w,\qquad
        a = k(\dot e + K_P e\,[+K_I\textstyle\int e]),\quad k = K + 1/\gamma^2

    Criterion (eq. 13/15): ``∫(xᵀ S x + aᵀ R a) dt <= γ² ∫ wᵀw dt`` with
    ``x = [e, ė]`` (PD) or ``[∫e, e, ė]`` (PID), i.e. ``‖T_{w->z}‖∞ <= γ``.

    The extraction of the paper loses ``S`` and ``R``; the defaults are the
    inverse-optimal weights ``R = 1/k`` and ``S = γ² K k v vᵀ`` with
    ``v = [K_P, 1]`` (``[K_I, K_P, 1]``).  For order ``"1"`` on the nominal
    plant (``K_P = D/B``) the loop is ``B ṡ = -k s + w`` with
    ``s = vᵀx``, and the gain equals ``γ`` exactly; for the other orders the
    number is computed, not guaranteed.  The paper prints
    ``k = K + 1/γ^2`` (SPEC §2 writes ``1/(2γ^2)``; the paper is followed).

    Parameters
    ----------
    order : {"1", "2-1", "3-2"}
        Remark 2 (PD) or 3 (PID) controller, gains from :func:`kim_gains`.
    tau : float
        Q time constant [s].
    Bn, Dn : float
        Nominal inertia [kg m^2] and damping [N m s/rad].
    gamma : float
        Attenuation level ``γ`` > 0, with ``1/γ^2 <= k``.
    B, D : float, optional
        Real inertia and damping (default nominal).
    S : array_like, optional
        State weight (2x2 or 3x3, symmetric positive semidefinite).
    R : float, optional
        Input weight, >= 0.

    Returns
    -------
    L2Gain

    Raises
    ------
    ParameterError
        Order ``"3-1"`` (no H∞ statement in the paper), ``γ`` too small
        (``K < 0``), bad weights.

    References
    ----------
    Kim & Chung, IROS 2014, Remarks 2-3, eq. (11)-(15), (19); J. Park and
    W. K. Chung, "Analytic nonlinear H∞ inverse-optimal control for
    Euler-Lagrange system", IEEE T-RA 16(6), 2000.

    Examples
    --------
    >>> r = l2_gain("1", 0.05, 2.3, 0.01, gamma=0.5)
    >>> r.satisfied, round(r.gain, 6)
    (True, 0.5)
    """
    if order not in ("1", "2-1", "3-2"):
        raise ParameterError("order", order, "'1', '2-1' or '3-2' (Remarks 2-3)")
    g = kim_gains(order, tau, Bn, Dn)
    gamma = check_positive("gamma", gamma)
    B = Bn if B is None else check_positive("B", B, "kg m^2")
    D = Dn if D is None else check_nonnegative("D", D, "N m s/rad")
    k = g.k
    K = k - 1.0 / gamma**2
    if K < -1e-12 * k:
        raise ParameterError(
            "gamma",
            gamma,
            f"gamma >= 1/sqrt(k) = {1.0 / math.sqrt(k):.6g} (K = k - 1/gamma^2 >= 0)",
        )
    K = max(K, 0.0)
    if order == "3-2":
        v = np.array([g.KI, g.KP, 1.0])
        # states [ie, e, de]
        A = np.array(
            [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-k * g.KI / B, -k * g.KP / B, -(D + k) / B]]
        )
        Bw = np.array([[0.0], [0.0], [1.0 / B]])
    else:
        v = np.array([g.KP, 1.0])
        A = np.array([[0.0, 1.0], [-k * g.KP / B, -(D + k) / B]])
        Bw = np.array([[0.0], [1.0 / B]])
    n = len(v)
    Rw = 1.0 / k if R is None else check_nonnegative("R", R)
    if S is None:
        Sw = gamma**2 * K * k * np.outer(v, v)
    else:
        Sw = np.asarray(S, dtype=float)
        if (
            Sw.shape != (n, n)
            or not np.allclose(Sw, Sw.T)
            or np.min(np.linalg.eigvalsh(Sw)) < -1e-12
        ):
            raise ParameterError("S", S, f"a symmetric positive semidefinite {n}x{n} matrix")
    evals, evecs = np.linalg.eigh(0.5 * (Sw + Sw.T))
    Sh = (evecs * np.sqrt(np.clip(evals, 0.0, None))) @ evecs.T
    Cz = np.vstack([Sh, math.sqrt(Rw) * k * v.reshape(1, n)])
    Ce = np.zeros((1, n))
    Ce[0, n - 2] = 1.0
    gain = _hinf_ss(A, Bw, Cz)
    ge = _hinf_ss(A, Bw, Ce)
    return L2Gain(gain, gamma, bool(gain <= gamma * (1 + 1e-6)), K, k, ge, Sw, Rw)


def _hinf_ss(A: np.ndarray, Bw: np.ndarray, Cz: np.ndarray) -> float:
    """Peak over ω of ‖Cz (jωI - A)^{-1} Bw‖ (single input), grid + refinement."""
    from scipy.optimize import minimize_scalar

    ev = np.linalg.eigvals(A)
    if np.max(ev.real) >= 0:
        return math.inf
    scale = float(np.max(np.abs(ev)))
    I = np.eye(A.shape[0])

    def g(w: float) -> float:
        x = np.linalg.solve(1j * w * I - A, Bw)
        return float(np.linalg.norm(Cz @ x))

    grid = np.concatenate([[0.0], np.logspace(math.log10(scale) - 5, math.log10(scale) + 4, 600)])
    vals = np.array([g(w) for w in grid])
    i = int(np.argmax(vals))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    best = vals[i]
    if b > a:
        res = minimize_scalar(
            lambda w: -g(w), bounds=(a, b), method="bounded", options={"xatol": 1e-12 * max(b, 1.0)}
        )
        best = max(best, -res.fun)
    return float(best)
