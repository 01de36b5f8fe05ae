"""Warning class and parameter checks shared by the design modules (private)."""

from __future__ import annotations

from typing import Any

from flexjoint.errors import ParameterError, check_positive

__all__ = ["DesignWarning", "check_tau", "check_ts", "check_order", "TAU_RANGE"]

#: the Q-filter time constants the design functions accept [s]: outside it the filter's
#: coefficients (``tau**m`` and ``1/tau**m`` up to the largest order) lose their meaning
#: (overflow to inf, or Q(s) = 1 to machine precision)
TAU_RANGE = (1e-6, 1e4)


class DesignWarning(UserWarning):
    """A design parameter is valid but outside a recommended bound.

    The message always quotes the bound's value, e.g. ``tau = 0.005 s is below
    the sampling bound 0.01 s (Lee & Jung eq. 19)``.
    """


def check_tau(tau: Any, name: str = "tau") -> float:
    """Return the Q-filter time constant as a float, or raise if not in :data:`TAU_RANGE` [s].

    References
    ----------
    Lee & Jung eq. (13) (``τ`` is the design factor).

    Examples
    --------
    >>> check_tau(0.2)
    0.2
    >>> try:
    ...     check_tau(1e300)
    ... except ValueError as e:
    ...     print(e)
    tau: got 1e+300, expected a time constant in [1e-06, 10000] [s]
    """
    x = check_positive(name, tau, "s")
    lo, hi = TAU_RANGE
    if not lo <= x <= hi:
        raise ParameterError(name, tau, f"a time constant in [{lo:g}, {hi:g}] [s]")
    return x


def check_ts(ts: Any, name: str = "Ts") -> float:
    """Return the sampling period as a float, or raise if not > 0 [s].

    References
    ----------
    Lee & Jung sec. II-D (``Ts = 0.01`` s).

    Examples
    --------
    >>> check_ts(0.01)
    0.01
    """
    return check_positive(name, ts, "s")


def check_order(value: Any, name: str, minimum: int = 0, maximum: int | None = None) -> int:
    """Return ``value`` as an int >= ``minimum`` (and <= ``maximum`` if given) or raise
    ParameterError.

    References
    ----------
    Lee & Jung eq. (13)-(14) (orders ``m``, ``n`` of ``Q_mn``).

    Examples
    --------
    >>> check_order(3.0, "m", 1)
    3
    """
    what = f"an integer >= {minimum}" if maximum is None else f"an integer in {minimum}..{maximum}"
    if isinstance(value, bool):
        raise ParameterError(name, value, what)
    try:
        as_float = float(value)
        k = int(as_float)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(name, value, what) from None
    if k != as_float or k < minimum or (maximum is not None and k > maximum):
        raise ParameterError(name, value, what)
    return k
