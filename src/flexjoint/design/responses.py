"""Frequency responses of DOB designs: ``G(jω)``, ``S = 1 - Q``, ``T = Q``, bandwidth.

Frequencies are angular [rad/s].  Discrete systems (``dt > 0``) are evaluated on
the unit circle ``z = e^{jω T_s}``.
"""

from __future__ import annotations

import math
from typing import Any

import control
import numpy as np

from flexjoint.errors import ParameterError

from . import _poly as P

__all__ = [
    "frequency_response",
    "sensitivity",
    "complementary_sensitivity",
    "rejection_bandwidth",
    "magnitude_db",
    "phase_deg",
]


def magnitude_db(g: Any) -> np.ndarray:
    """``20 log10 |g|`` [dB] of a response, ``|g|`` floored at 1e-12 (an exact zero is
    drawn at -240 dB, not at ``-inf``)."""
    return 20.0 * np.log10(np.maximum(np.abs(g), 1e-12))


def phase_deg(g: Any) -> np.ndarray:
    """The phase of a response along its frequencies, unwrapped [deg]."""
    return np.degrees(np.unwrap(np.angle(g)))


def frequency_response(sys: Any, omega: Any) -> np.ndarray:
    r"""Complex frequency response ``G(jω)`` (or ``G(e^{jω T_s})``) of a SISO system.

    A direct polynomial evaluation, much faster than building a
    :class:`control.FrequencyResponseData` (a 1000-point response costs a few
    tens of microseconds).

    Parameters
    ----------
    sys : control.TransferFunction or control.StateSpace
    omega : array_like
        Angular frequencies [rad/s].

    Returns
    -------
    numpy.ndarray
        Complex values, same shape as ``omega``.

    References
    ----------
    Definition ``G(jω)``; discrete ``G(e^{jω T_s})`` (Franklin, Powell &
    Workman, *Digital Control of Dynamic Systems*, ch. 4).

    Examples
    --------
    >>> import control
    >>> g = frequency_response(control.tf([1], [1, 1]), [0.0, 1.0])
    >>> [round(float(abs(x)), 6) for x in g]
    [1.0, 0.707107]
    """
    num, den = P.tf_coeffs(sys)
    return P.evaluate(num, den, P.freq_points(np.asarray(omega, dtype=float), P.timebase(sys)))


def sensitivity(Q: Any) -> control.TransferFunction:
    r"""Sensitivity ``S = 1 - Q`` of the DOB loop (disturbance -> output ratio).

    With a perfect nominal model the DOB loop passes a disturbance ``d`` to
    the output through ``P_n (1 - Q)``: ``|1 - Q(jω)| < 1`` is rejection.

    Parameters
    ----------
    Q : control.TransferFunction
        Continuous or discrete Q-filter.

    Returns
    -------
    control.TransferFunction

    References
    ----------
    Lee & Jung Fig. 7-8; Kim & Chung eq. (3).

    Examples
    --------
    >>> import control
    >>> S = sensitivity(control.tf([1], [0.2, 1]))
    >>> [float(c) for c in S.num[0][0]], [float(c) for c in S.den[0][0]]
    ([1.0, 0.0], [1.0, 5.0])
    """
    num, den = P.tf_coeffs(Q, "Q")
    return P.make_tf(P.polysub_clean(den, num), den, P.timebase(Q))


def complementary_sensitivity(Q: Any) -> control.TransferFunction:
    r"""Complementary sensitivity ``T = Q`` of the DOB loop (noise -> output).

    Sensor noise ``ε`` reaches the output through ``-Q``; ``T + S = 1``.

    Parameters
    ----------
    Q : control.TransferFunction

    Returns
    -------
    control.TransferFunction
        ``Q`` normalised (``den[0] = 1``).

    References
    ----------
    Lee & Jung Fig. 7 (noise ``ε``); Kim & Chung eq. (3).

    Examples
    --------
    >>> import control
    >>> T = complementary_sensitivity(control.tf([2], [2, 4]))
    >>> [float(c) for c in T.den[0][0]]
    [1.0, 2.0]
    """
    num, den = P.tf_coeffs(Q, "Q")
    return P.make_tf(num, den, P.timebase(Q))


def rejection_bandwidth(Q: Any, level_db: float | None = None) -> float:
    r"""Disturbance-rejection bandwidth of a Q-filter [rad/s].

    The lowest frequency at which ``|1 - Q(jω)|`` rises to ``level_db``
    (default the half-power level -3.01 dB, ``|S| = 1/\sqrt 2``): below it, disturbances are attenuated
    by more than ``|level_db|`` dB.  Smaller ``τ`` gives a larger bandwidth
    (Lee & Jung Fig. 8); for ``Q_10 = 1/(τ s + 1)``, ``ω_b = 1/τ``.

    Parameters
    ----------
    Q : control.TransferFunction
        Continuous or discrete filter with ``Q(0) = 1``.
    level_db : float, optional
        Level in dB, < 0 (default ``-20 log10(sqrt 2)``).

    Returns
    -------
    float
        ``ω_b`` [rad/s]; ``inf`` if ``|S|`` never reaches the level (up to
        ``1e6 x`` the largest pole magnitude, or Nyquist for discrete ``Q``).

    References
    ----------
    Lee & Jung, sec. II-D and Fig. 8.

    Examples
    --------
    >>> import control
    >>> round(rejection_bandwidth(control.tf([1], [0.2, 1])), 6)
    5.0
    """
    from scipy.optimize import brentq

    if level_db is None:
        target = 1.0 / math.sqrt(2.0)
    elif not float(level_db) < 0:
        raise ParameterError("level_db", level_db, "a negative level in dB")
    else:
        target = 10.0 ** (float(level_db) / 20.0)
    num, den = P.tf_coeffs(Q, "Q")
    dt = P.timebase(Q)
    snum = P.polysub_clean(den, num)
    roots = np.roots(den) if len(den) > 1 else np.array([1.0])
    if dt:
        top = math.pi / dt
        bottom = top * 1e-7
    else:
        scale = float(np.max(np.abs(roots))) if roots.size else 1.0
        top, bottom = scale * 1e6, scale * 1e-7
    w = np.logspace(math.log10(bottom), math.log10(top), 1500)
    mag = np.abs(P.evaluate(snum, den, P.freq_points(w, dt)))
    above = np.nonzero(mag >= target)[0]
    if above.size == 0:
        return math.inf
    i = int(above[0])
    if i == 0:
        return float(w[0])

    def f(x: float) -> float:
        return float(abs(P.evaluate(snum, den, P.freq_points(np.array([x]), dt))[0]) - target)

    return float(brentq(f, w[i - 1], w[i], xtol=1e-12 * w[i], rtol=1e-12))
