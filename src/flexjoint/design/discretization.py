"""Discretisation of continuous SISO systems: ``c2d`` by ZOH, FOH, Tustin (optionally
prewarped), matched poles and zeros, backward and forward Euler.

:func:`discretize` is the one discretisation of the design layer: the DOB filters
(:mod:`flexjoint.design.dob`), the noise and response analyses, the plots and the block
specs of :mod:`flexjoint.sim.controllers` all call it.
"""

from __future__ import annotations

import math
from typing import Any

import control
import numpy as np
import scipy.signal as ss

from flexjoint.errors import ParameterError, check_choice, check_positive

from . import _poly as P
from ._common import check_ts
from .specs import METHODS

__all__ = ["discretize", "METHODS"]


def _substitute(num: np.ndarray, den: np.ndarray, a: np.ndarray, b: np.ndarray) -> P.Coeffs:
    """Replace s by a(z)/b(z) (both degree 1) in num(s)/den(s)."""
    M = max(len(num), len(den)) - 1

    def sub(p: np.ndarray) -> np.ndarray:
        out = np.zeros(M + 1)
        deg = len(p) - 1
        for i, c in enumerate(p):
            k = deg - i
            term = np.array([1.0])
            for _ in range(k):
                term = P.conv(term, a)
            for _ in range(M - k):
                term = P.conv(term, b)
            out = np.polyadd(out, c * term)
        return out

    return sub(num), sub(den)


def _matched(num: np.ndarray, den: np.ndarray, Ts: float) -> P.Coeffs:
    zeros = np.roots(num) if len(num) > 1 else np.array([])
    poles = np.roots(den) if len(den) > 1 else np.array([])
    r = len(poles) - len(zeros)
    zd = np.exp(zeros * Ts)
    pd = np.exp(poles * Ts)
    if r > 1:  # keep one sample of delay
        zd = np.concatenate([zd, -np.ones(r - 1)])
    nd = np.real(np.poly(zd)) if zd.size else np.array([1.0])
    dd = np.real(np.poly(pd)) if pd.size else np.array([1.0])
    # gain: match the lowest-order behaviour at s = 0 / z = 1, counting
    # integrators/differentiators l = (#zeros at 0) - (#poles at 0).
    tol = 1e-9
    nz0 = int(np.sum(np.abs(zeros) < tol))
    np0 = int(np.sum(np.abs(poles) < tol))
    num_c = (
        P.trim(np.real(np.poly(zeros[np.abs(zeros) >= tol]))) * num[0] if zeros.size else num.copy()
    )
    den_c = (
        P.trim(np.real(np.poly(poles[np.abs(poles) >= tol]))) * den[0] if poles.size else den.copy()
    )
    zd_r = zd[np.abs(zd - 1.0) >= 1e-12]
    pd_r = pd[np.abs(pd - 1.0) >= 1e-12]
    nd_r = np.real(np.poly(zd_r)) if zd_r.size else np.array([1.0])
    dd_r = np.real(np.poly(pd_r)) if pd_r.size else np.array([1.0])
    kc = np.polyval(num_c, 0.0) / np.polyval(den_c, 0.0)
    # near s = 0: G(s) ~ kc s^(nz0-np0); near z = 1: (z - 1) ~ s Ts
    kd = np.polyval(nd_r, 1.0) / np.polyval(dd_r, 1.0) * Ts ** (nz0 - np0)
    if kd == 0 or not np.isfinite(kd):
        raise ParameterError(
            "sys", "zero gain at DC", "a system with a finite, non-zero matched gain"
        )
    return nd * (kc / kd), dd


def discretize(
    sys: Any, Ts: float, method: str = "zoh", prewarp_hz: float | None = None
) -> control.TransferFunction:
    r"""Discretise a SISO continuous system.

    Methods (``s`` replaced or the system sampled):

    * ``"zoh"`` -- exact for piecewise-constant inputs,
      ``G(z) = (1 - z^{-1}) \mathcal{Z}\{G(s)/s\}``.  Applied to
      ``P_n^{-1} Q`` with Lee & Jung's rounded ``P_n = 0.095/(s^2 - 5.57)`` it
      reproduces their eq. (22)-(23) to the printed digits.
    * ``"foh"`` -- triangle hold.
    * ``"tustin"`` -- ``s = c (z - 1)/(z + 1)``, ``c = 2/T_s`` or, with
      ``prewarp_hz = f``, ``c = ω/\tan(ω T_s/2)``, ``ω = 2π f`` (exact response
      at ``f``).
    * ``"matched"`` -- poles and zeros mapped by ``z = e^{s T_s}``, all but one
      zero at infinity mapped to ``z = -1``, gain matched at DC (or of the
      lowest non-vanishing term when there are poles/zeros at ``s = 0``).
    * ``"backward_euler"`` -- ``s = (z - 1)/(T_s z)``; also accepts improper
      systems (a PD becomes a causal difference).
    * ``"forward_euler"`` -- ``s = (z - 1)/T_s`` (may turn stable poles unstable).

    Parameters
    ----------
    sys : control.TransferFunction or control.StateSpace
        Continuous SISO system (proper, except for ``backward_euler``).
    Ts : float
        Sampling period [s], > 0.
    method : str
        One of :data:`METHODS`.
    prewarp_hz : float, optional
        Tustin prewarping frequency [Hz], ``0 < f < 1/(2 T_s)``.

    Returns
    -------
    control.TransferFunction
        Discrete TF with ``dt = Ts``, ``den[0] = 1``.

    Raises
    ------
    ParameterError
        ``Ts <= 0``, unknown method, improper ``sys`` (except backward
        Euler), prewarp frequency outside ``(0, Nyquist)`` or given for a
        method other than tustin.

    References
    ----------
    G. F. Franklin, J. D. Powell, M. Workman, *Digital Control of Dynamic
    Systems*, ch. 6; Lee & Jung eq. (22)-(23).

    Examples
    --------
    >>> import control
    >>> Gd = discretize(control.tf([1], [0.2, 1]), 0.01, "zoh")
    >>> [round(float(c), 6) for c in Gd.num[0][0]], [round(float(c), 6) for c in Gd.den[0][0]]
    ([0.048771], [1.0, -0.951229])
    """
    Ts = check_ts(Ts)
    method = check_choice("method", method, METHODS)
    num, den = P.tf_coeffs(sys, "sys")
    if P.timebase(sys):
        raise ParameterError("sys", sys, "a continuous-time system")
    if prewarp_hz is not None and method != "tustin":
        raise ParameterError("prewarp_hz", prewarp_hz, "None unless method='tustin'")
    improper = len(num) > len(den)
    if improper and method != "backward_euler":
        raise ParameterError(
            "sys",
            f"improper system (relative degree {len(den) - len(num)})",
            f"a proper system for method {method!r} (use 'backward_euler' for a PD)",
        )
    if method in ("zoh", "foh"):
        nd, dd, _ = ss.cont2discrete((num, den), Ts, method=method)
        nd = np.atleast_1d(np.squeeze(nd))
    elif method == "tustin":
        if prewarp_hz is None:
            c = 2.0 / Ts
        else:
            f = check_positive("prewarp_hz", prewarp_hz, "Hz")
            if not f < 0.5 / Ts:
                raise ParameterError(
                    "prewarp_hz", f, f"a frequency below Nyquist {0.5 / Ts:.6g} Hz"
                )
            w = 2.0 * math.pi * f
            c = w / math.tan(w * Ts / 2.0)
        nd, dd = _substitute(num, den, np.array([c, -c]), np.array([1.0, 1.0]))
    elif method == "backward_euler":
        nd, dd = _substitute(num, den, np.array([1.0, -1.0]), np.array([Ts, 0.0]))
    elif method == "forward_euler":
        nd, dd = _substitute(num, den, np.array([1.0, -1.0]), np.array([0.0, Ts]))
    else:
        nd, dd = _matched(num, den, Ts)
    nd, dd = P.trim(nd), P.trim(dd)
    return P.make_tf(nd, dd, Ts)
