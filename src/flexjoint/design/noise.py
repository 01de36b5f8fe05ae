"""Sensor-noise amplification of a DOB: ``P_n^{-1} Q`` (noise to torque), ``Q`` (to output).

Peak and high-frequency gains, and with a sampling period the discrete RMS gains.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _poly as P
from ._common import check_ts

__all__ = ["NoiseGain", "noise_gain"]


@dataclass(frozen=True)
class NoiseGain:
    """Sensor-noise figures of a DOB (see :func:`noise_gain`).

    Attributes
    ----------
    torque_peak : float
        ``max_ω |P_n^{-1} Q|`` [N m/rad]: worst-case position-noise to torque gain.
    torque_hf : float
        ``|P_n^{-1} Q|`` at ``ω -> ∞`` (continuous) or at Nyquist (discrete).
    output_peak : float
        ``max_ω |Q|``: noise to output through ``T = Q``.
    torque_rms : float or None
        RMS torque per unit RMS white position noise sampled at ``Ts``
        (discrete H2 norm of ``P_n^{-1}Q(z)``); None without ``Ts``.
    output_rms : float or None
        Same for the output through ``Q(z)``.
    """

    torque_peak: float
    torque_hf: float
    output_peak: float
    torque_rms: float | None
    output_rms: float | None


def _h2_discrete(num: np.ndarray, den: np.ndarray, n: int = 20000) -> float:
    import scipy.signal as ss

    b = np.concatenate([np.zeros(len(den) - len(num)), num])
    impulse = np.zeros(n)
    impulse[0] = 1.0
    h = ss.lfilter(b, den, impulse)
    return float(math.sqrt(np.sum(h * h)))


def noise_gain(Pn: Any, Q: Any, Ts: float | None = None, method: str = "zoh") -> NoiseGain:
    r"""Sensor-noise amplification of a DOB.

    Position noise ``ε`` enters the torque through ``P_n^{-1} Q`` and the
    output through ``T = Q``:

    .. math::

        u_\varepsilon = -P_n^{-1}Q\,\varepsilon,\qquad y_\varepsilon = -Q\,\varepsilon

    A higher relative order of ``Q`` near its corner raises
    ``|P_n^{-1} Q|`` at high frequency: for Lee & Jung's robot at ``τ = 0.2``
    the torque gain of ``Q_31`` is 3 times that of ``Q_20`` (789.5 vs 263.2
    N m/rad, the leading coefficients of eq. 22-23), consistent with their
    finding that ``Q_20`` worked better on the noisy robot.

    Parameters
    ----------
    Pn, Q : control.TransferFunction
        Continuous nominal plant and Q-filter.
    Ts : float, optional
        Sampling period [s]; adds the discrete RMS figures.
    method : str
        Discretisation method used when ``Ts`` is given.

    Returns
    -------
    NoiseGain

    References
    ----------
    Lee & Jung, sec. II-D and III-C (Q20 vs Q31 and sensor noise).

    Examples
    --------
    >>> import control
    >>> from flexjoint.design.qfilter import binomial_q
    >>> Pn = control.tf([0.095], [1, 0, -5.57])
    >>> g20 = noise_gain(Pn, binomial_q(2, 0, 0.2)); g31 = noise_gain(Pn, binomial_q(3, 1, 0.2))
    >>> round(g20.torque_hf, 1), round(g31.torque_hf, 1)
    (263.2, 789.5)
    """
    from .discretization import discretize
    from .dob import dob_filters

    f = dob_filters(Pn, Q)
    pn_, pd_ = P.tf_coeffs(f.pn_inv_q)
    qn, qd = P.tf_coeffs(f.q)
    hf = abs(pn_[0] / pd_[0]) if len(pn_) == len(pd_) else 0.0
    tpeak, _ = P.peak_gain(pn_, pd_)
    tpeak = max(tpeak, hf)
    opeak, _ = P.peak_gain(qn, qd)
    trms = orms = None
    if Ts is not None:
        Ts = check_ts(Ts)
        pz = discretize(f.pn_inv_q, Ts, method)
        qz = discretize(f.q, Ts, method)
        a, b = P.tf_coeffs(pz)
        c, d = P.tf_coeffs(qz)
        hf = float(abs(P.evaluate(a, b, np.array([-1.0]))[0]))
        tpeak = max(P.peak_gain(a, b, Ts)[0], hf)
        opeak = P.peak_gain(c, d, Ts)[0]
        trms = _h2_discrete(a, b)
        orms = _h2_discrete(c, d)
    return NoiseGain(float(tpeak), float(hf), float(opeak), trms, orms)
