"""Lee & Jung's admissible time-constant range ``T_s < τ < 1/f_n`` (eq. 17-19).

:func:`plant_natural_frequency` gives ``ω_n`` of a nominal plant (physical, or the
value Lee & Jung used), :func:`tau_bounds` the range, :func:`check_tau_bounds` the
warning quoting the violated bound.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

from flexjoint.errors import check_choice, check_nonnegative

from . import _poly as P
from ._common import DesignWarning, check_tau, check_ts

__all__ = ["TauBounds", "tau_bounds", "plant_natural_frequency", "check_tau_bounds"]


@dataclass(frozen=True)
class TauBounds:
    """Admissible time-constant range ``lower < τ < upper`` [s].

    Attributes
    ----------
    lower : float
        Sampling bound ``T_s`` [s].
    upper : float
        Natural-frequency bound [s] (``inf`` if ``ω_n = 0``).
    omega_n : float
        Frequency used [rad/s].
    f_n : float
        ``ω_n / 2π`` [Hz].
    rule : str
        ``"period"`` (``upper = 1/f_n``, Lee & Jung) or ``"bandwidth"``
        (``upper = 1/ω_n``).
    """

    lower: float
    upper: float
    omega_n: float
    f_n: float
    rule: str

    def contains(self, tau: float) -> bool:
        """True if ``lower < tau < upper``."""
        return self.lower < tau < self.upper

    def as_dict(self) -> dict:
        """Plain-dict form (JSON friendly; ``upper = None`` for infinity)."""
        return {
            "lower": self.lower,
            "upper": None if math.isinf(self.upper) else self.upper,
            "omega_n": self.omega_n,
            "f_n": self.f_n,
            "rule": self.rule,
        }


def tau_bounds(Ts: float, omega_n: float, rule: str = "period") -> TauBounds:
    r"""Lee & Jung's time-constant bounds from sampling and plant frequency.

    .. math::

        T_s < \tau < \frac{1}{f_n} = \frac{2\pi}{\omega_n}\quad(\text{rule "period"}),
        \qquad T_s < \tau < \frac{1}{\omega_n}\quad(\text{rule "bandwidth"})

    Lee & Jung (eq. 17-19) take ``T_s = 0.01`` s and, for
    ``P_n = 0.095/(s^2 - 5.57)``, use the number 5.57 as the natural frequency
    in rad/s (eq. 17 prints ``ω_n^2 = 5.57 (rad/s)``), giving
    ``f_n = 5.57/2π = 0.88`` Hz (eq. 18) and ``0.01 < τ < 1.13`` s (eq. 19).
    :func:`plant_natural_frequency` with ``convention="lee_jung"`` returns
    that frequency from the plant; the physical ``ω_n = sqrt(5.57) = 2.36``
    rad/s gives ``τ < 2.66`` s (period) or ``τ < 0.42`` s (bandwidth).

    Parameters
    ----------
    Ts : float
        Sampling period [s], > 0.
    omega_n : float
        Plant natural frequency [rad/s], >= 0 (0: no upper bound).
    rule : {"period", "bandwidth"}

    Returns
    -------
    TauBounds

    References
    ----------
    Lee & Jung, eq. (17)-(19).

    Examples
    --------
    >>> import control
    >>> w = plant_natural_frequency(control.tf([0.095], [1, 0, -5.57]), convention="lee_jung")
    >>> b = tau_bounds(0.01, w)
    >>> round(b.lower, 2), round(b.upper, 2), round(b.f_n, 2)
    (0.01, 1.13, 0.89)
    """
    Ts = check_ts(Ts)
    omega_n = check_nonnegative("omega_n", omega_n, "rad/s")
    rule = check_choice("rule", rule, ("period", "bandwidth"))
    f_n = omega_n / (2.0 * math.pi)
    if omega_n == 0.0:
        upper = math.inf
    else:
        upper = 1.0 / f_n if rule == "period" else 1.0 / omega_n
    if not upper > Ts:
        warnings.warn(
            f"empty tau range: upper bound {upper:.6g} s <= sampling bound Ts = {Ts:.6g} s",
            DesignWarning,
            stacklevel=2,
        )
    return TauBounds(Ts, upper, omega_n, f_n, rule)


def plant_natural_frequency(Pn: Any, convention: str = "physical") -> float:
    r"""Natural frequency of a nominal plant [rad/s].

    ``"physical"``: ``ω_n = |a_0/a_N|^{1/N}`` for ``D(s) = a_N s^N + ... + a_0``
    (the geometric mean of the pole magnitudes; ``sqrt(|a_0/a_2|)`` for a
    second-order plant; 0 if ``a_0 = 0``, e.g. a plant with an integrator).

    ``"lee_jung"``: the value Lee & Jung use in eq. (17)-(18), the number
    ``ω_n^2`` read as a frequency in rad/s, i.e. the square of the physical
    value (5.57 rad/s for ``0.095/(s^2 - 5.57)``).  It reproduces their
    ``f_n = 0.88`` Hz and ``τ < 1.13`` s; it is dimensionally inconsistent and
    kept only for reproduction.

    Parameters
    ----------
    Pn : control.TransferFunction
        Continuous nominal plant.
    convention : {"physical", "lee_jung"}

    Returns
    -------
    float
        [rad/s]

    References
    ----------
    Lee & Jung, eq. (12), (17)-(18).

    Examples
    --------
    >>> import control
    >>> Pn = control.tf([0.095], [1, 0, -5.57])
    >>> round(plant_natural_frequency(Pn), 4), round(plant_natural_frequency(Pn, "lee_jung"), 9)
    (2.3601, 5.57)
    """
    convention = check_choice("convention", convention, ("physical", "lee_jung"))
    _, den = P.tf_coeffs(Pn, "Pn")
    N = len(den) - 1
    if N == 0 or den[-1] == 0.0:
        return 0.0
    w = abs(den[-1] / den[0]) ** (1.0 / N)
    return float(w * w) if convention == "lee_jung" else float(w)


def check_tau_bounds(tau: float, bounds: TauBounds) -> bool:
    """Warn (:class:`DesignWarning`) if ``tau`` is outside ``bounds``; return True if inside.

    Parameters
    ----------
    tau : float
        Time constant [s], > 0.
    bounds : TauBounds

    Returns
    -------
    bool

    References
    ----------
    Lee & Jung eq. (19).

    Examples
    --------
    >>> import warnings
    >>> b = tau_bounds(0.01, 5.57)
    >>> with warnings.catch_warnings(record=True) as w:
    ...     warnings.simplefilter("always")
    ...     check_tau_bounds(0.005, b), str(w[0].message)[:46]
    (False, 'tau = 0.005 s is below the sampling bound 0.01')
    """
    tau = check_tau(tau)
    if tau <= bounds.lower:
        warnings.warn(
            f"tau = {tau:.6g} s is below the sampling bound {bounds.lower:.6g} s "
            "(Lee & Jung eq. 19)",
            DesignWarning,
            stacklevel=2,
        )
        return False
    if tau >= bounds.upper:
        warnings.warn(
            f"tau = {tau:.6g} s is above the natural-frequency bound {bounds.upper:.6g} s "
            f"(rule {bounds.rule!r}, Lee & Jung eq. 19)",
            DesignWarning,
            stacklevel=2,
        )
        return False
    return True
