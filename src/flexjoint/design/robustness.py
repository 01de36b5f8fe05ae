"""Robust stability of the DOB loop by the small-gain test ``‖W Q‖∞ < 1``.

Two uncertainties: a multiplicative weight ``W`` (:func:`robust_stability_margin`) and
a measurement delay, ``W = e^{-s T_d} - 1`` (:func:`delay_effect`).  The H∞ norms are
computed on a dense frequency grid refined by a bounded scalar search.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import control
import numpy as np

from flexjoint.errors import ParameterError, check_nonnegative

from . import _poly as P
from .responses import rejection_bandwidth

__all__ = ["RobustMargin", "robust_stability_margin", "DelayEffect", "delay_effect"]


# --------------------------------------------------------------------------- #
# multiplicative uncertainty
# --------------------------------------------------------------------------- #
@dataclass(frozen=True)
class RobustMargin:
    """Result of :func:`robust_stability_margin`.

    Attributes
    ----------
    peak : float
        ``‖W Q‖∞``.
    omega_peak : float
        Frequency of the peak [rad/s].
    robust : bool
        ``peak < 1`` (small-gain condition holds).
    margin : float
        ``1/peak``: the factor by which the uncertainty weight may grow.
    """

    peak: float
    omega_peak: float
    robust: bool
    margin: float


def robust_stability_margin(Q: Any, W: float | Any) -> RobustMargin:
    r"""Robust stability of the DOB loop against multiplicative uncertainty.

    For a real plant ``P = P_n (1 + Δ W)`` with any stable ``‖Δ‖∞ <= 1``, the
    ideal DOB inner loop stays stable iff (small-gain theorem, ``T = Q``)

    .. math::

        \| W(j\omega) Q(j\omega) \|_\infty < 1 .

    Parameters
    ----------
    Q : control.TransferFunction
        Continuous Q-filter.
    W : float or control.TransferFunction
        Uncertainty weight (a constant relative error, or a frequency-dependent
        stable weight, typically growing at high frequency).

    Returns
    -------
    RobustMargin

    References
    ----------
    H. Shim, Y. Joo / Choi et al., "On the robustness and performance of
    disturbance observers for second-order systems", IEEE TAC 48(2), 2003
    (Lee & Jung ref. [23]); Kim & Chung eq. (3).

    Examples
    --------
    >>> import control
    >>> from flexjoint.design.qfilter import binomial_q
    >>> W = control.tf([0.05, 0.1], [0.005, 1])      # 10 % at DC, 1000 % at high frequency
    >>> r = robust_stability_margin(binomial_q(2, 0, 0.2), W)
    >>> r.robust, round(r.peak, 3)
    (True, 0.136)
    """
    qn, qd = P.tf_coeffs(Q, "Q")
    if isinstance(W, (control.TransferFunction, control.StateSpace)):
        wn, wd = P.tf_coeffs(W, "W")
        if len(wn) > len(wd):
            raise ParameterError("W", W, "a proper uncertainty weight")
        num, den = P.polymul(qn, wn), P.polymul(qd, wd)
    else:
        w = check_nonnegative("W", W)
        num, den = qn * w, qd
    peak, wpk = P.peak_gain(num, den, P.timebase(Q))
    return RobustMargin(peak, wpk, bool(peak < 1.0), (1.0 / peak) if peak > 0 else math.inf)


# --------------------------------------------------------------------------- #
# measurement delay
# --------------------------------------------------------------------------- #
@dataclass(frozen=True)
class DelayEffect:
    """Result of :func:`delay_effect`.

    Attributes
    ----------
    delay : float
        Measurement delay tested [s].
    peak : float
        ``‖(e^{-jωT_d} - 1) Q‖∞``.
    omega_peak : float
        Frequency of the peak [rad/s].
    robust : bool
        ``peak < 1``: the delayed DOB loop is guaranteed stable.
    max_delay : float
        Largest delay for which the small-gain test still holds [s].
    phase_lag_deg_at_bandwidth : float
        Phase lag ``ω_b T_d`` of the delay at the rejection bandwidth [deg].
    """

    delay: float
    peak: float
    omega_peak: float
    robust: bool
    max_delay: float
    phase_lag_deg_at_bandwidth: float


def _delay_peak(qn, qd, dt, delay, w):
    x = P.freq_points(w, dt)
    g = np.abs((np.exp(-1j * w * delay) - 1.0) * P.evaluate(qn, qd, x))
    k = int(np.argmax(g))
    return float(g[k]), float(w[k])


def delay_effect(Q: Any, delay: float) -> DelayEffect:
    r"""Effect of a measurement delay ``T_d`` on the DOB inner loop.

    A delayed measurement ``y(t - T_d)`` is the multiplicative uncertainty
    ``Δ(s) = e^{-s T_d} - 1`` on the plant, so (small gain, as in
    :func:`robust_stability_margin`) the loop stays stable if

    .. math::

        \sup_\omega |(e^{-j\omega T_d} - 1)\,Q(j\omega)| < 1 .

    Parameters
    ----------
    Q : control.TransferFunction
        Q-filter (continuous, or discrete: then ``ω`` up to Nyquist).
    delay : float
        Measurement delay [s], >= 0.

    Returns
    -------
    DelayEffect

    References
    ----------
    Lee & Jung sec. II-D (digital loop at 0.01 s); SPEC §2 "discrete-time
    effects (sampling, delay)".

    Examples
    --------
    >>> from flexjoint.design.qfilter import binomial_q
    >>> e = delay_effect(binomial_q(2, 0, 0.2), 0.01)
    >>> e.robust, round(e.max_delay, 3)
    (True, 0.478)
    """
    delay = check_nonnegative("delay", delay, "s")
    qn, qd = P.tf_coeffs(Q, "Q")
    dt = P.timebase(Q)
    wb = rejection_bandwidth(Q)
    roots = np.roots(qd) if len(qd) > 1 else np.array([1.0])
    scale = float(np.max(np.abs(roots)))
    top = math.pi / dt if dt else scale * 1e3
    w = np.concatenate([np.logspace(math.log10(scale * 1e-4), math.log10(top), 4000)])
    peak, wpk = _delay_peak(qn, qd, dt, delay, w)
    # largest delay passing the test: scan, then bisect
    grid = np.logspace(-6, 2, 161) / max(scale, 1e-12)
    lo, hi = 0.0, None
    for T in grid:
        if _delay_peak(qn, qd, dt, T, w)[0] < 1.0:
            lo = float(T)
        else:
            hi = float(T)
            break
    if hi is None:
        max_d = math.inf
    else:
        a, b = lo, hi
        while b - a > 1e-9 * b:
            mid = 0.5 * (a + b)
            if _delay_peak(qn, qd, dt, mid, w)[0] < 1.0:
                a = mid
            else:
                b = mid
        max_d = a
    lag = math.degrees(wb * delay) if math.isfinite(wb) else math.nan
    return DelayEffect(delay, peak, wpk, bool(peak < 1.0), max_d, lag)
