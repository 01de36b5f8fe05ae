"""Q-filters for disturbance observers and the inner-controller view C(s).

Families
--------
* Binomial ``Q_mn`` (Umeno & Hori; Lee & Jung eq. 13-16).
* Butterworth-type ``Q`` of any order with corner ``1/tau``.
* Kim & Chung (IROS 2014, Remarks 1-3): Q derived from the form of the inner
  controller ``C(s)`` acting on the nominal-minus-measured motor position, for
  the nominal motor ``P_n(s) = 1/(B_n s^2 + D_n s)``.

The two views of a DOB are related by (Kim & Chung eq. 5 and footnote 4)::

    C = Q / (P_n (1 - Q)),        Q = P_n C / (1 + P_n C).

All functions return :class:`control.TransferFunction` objects normalised so
that the leading denominator coefficient is 1.  Time constants are in seconds,
inertias in kg m^2, damping in N m s/rad.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import control
import numpy as np

from flexjoint.errors import ParameterError, check_nonnegative, check_positive

from . import _poly as P
from ._common import check_order, check_tau
from .specs import (
    KIM_ORDERS,
    MAX_Q_ORDER,
    Q_FAMILIES,
    check_binomial_orders,
    check_kim_order,
    parse_q_spec,
)

__all__ = [
    "kim_tau_validity",
    "binomial_q",
    "butterworth_q",
    "kim_q",
    "kim_inner_controller",
    "kim_gains",
    "KimGains",
    "kim_nominal_plant",
    "lead_max_phase",
    "q_from_c",
    "c_from_q",
    "check_q",
    "q_from_spec",
    "q_family",
    "parse_q_spec",
    "KIM_ORDERS",
    "Q_FAMILIES",
]


# --------------------------------------------------------------------------- #
# binomial and Butterworth families
# --------------------------------------------------------------------------- #
def binomial_q(m: int, n: int, tau: float) -> control.TransferFunction:
    r"""Binomial Q-filter ``Q_mn`` (Lee & Jung eq. 13-14).

    .. math::

        Q_{mn}(s) = \frac{1 + \sum_{r=1}^{n} \binom{m}{r} (\tau s)^r}
                         {1 + \sum_{r=1}^{m} \binom{m}{r} (\tau s)^r}
                  = \frac{1 + \sum_{r=1}^{n} \binom{m}{r} (\tau s)^r}{(\tau s + 1)^m}

    The denominator is ``(tau s + 1)^m`` (all poles at ``-1/tau``), the
    relative degree is ``m - n`` and ``Q(0) = 1`` for every ``m > n >= 0``.
    ``Q_20`` is ``1/((tau s)^2 + 2 tau s + 1)``: Lee & Jung print the constant
    as 2 in eq. (15) and (20), a typo (their eq. 22 has the poles of
    ``(0.2 s + 1)^2``).

    Parameters
    ----------
    m : int
        Denominator order, ``m >= 1``.
    n : int
        Numerator order, ``0 <= n < m``.
    tau : float
        Time constant [s]; the filter corner is about ``1/tau`` rad/s.

    Returns
    -------
    control.TransferFunction
        ``Q_mn(s)``, continuous time.

    Raises
    ------
    ParameterError
        If ``m <= n``, ``n < 0`` or ``tau <= 0``.

    References
    ----------
    S. D. Lee and S. Jung, "Experimental studies on Q filter design of a DOB
    for a one-wheel robot", eq. (13)-(16).

    Examples
    --------
    >>> Q = binomial_q(3, 1, 0.2)
    >>> num, den = Q.num[0][0], Q.den[0][0]
    >>> [round(float(c), 6) for c in num], [round(float(c), 6) for c in den]
    ([75.0, 125.0], [1.0, 15.0, 75.0, 125.0])
    """
    m, n = check_binomial_orders(m, n)
    tau = check_tau(tau)
    num = np.array([math.comb(m, r) * tau**r for r in range(n, -1, -1)])
    den = np.array([math.comb(m, r) * tau**r for r in range(m, -1, -1)])
    return P.make_tf(num, den)


def _butterworth_poly(order: int) -> np.ndarray:
    k = np.arange(1, order + 1)
    poles = np.exp(1j * np.pi * (2 * k + order - 1) / (2 * order))
    return P.poly_of_roots(poles)


def butterworth_q(order: int, tau: float) -> control.TransferFunction:
    r"""Butterworth-type Q-filter of any order with corner frequency ``1/tau``.

    .. math::

        Q(s) = \frac{1}{B_N(\tau s)},\qquad
        B_N(p) = \prod_{k=1}^{N}\left(p - e^{j\pi(2k+N-1)/(2N)}\right)

    ``|Q(j/tau)| = 1/sqrt(2)`` for every order, ``Q(0) = 1``, relative degree
    ``N``.  Compared with ``Q_N0`` (binomial, same order) it is flatter in
    the pass band and rolls off more sharply, at the cost of overshoot.

    Parameters
    ----------
    order : int
        Filter order ``N >= 1`` (the relative degree).
    tau : float
        Time constant [s]; the -3 dB corner is at ``1/tau`` rad/s.

    Returns
    -------
    control.TransferFunction

    Raises
    ------
    ParameterError
        If ``order < 1`` or ``tau <= 0``.

    References
    ----------
    S. Butterworth, "On the theory of filter amplifiers", 1930; used as a
    Q-filter family e.g. by Lee & Jung (sec. II-D, citing Tomizuka's design
    guidelines) as an alternative to the binomial filters.

    Examples
    --------
    >>> Q = butterworth_q(2, 0.1)
    >>> [round(float(c), 4) for c in Q.den[0][0]]
    [1.0, 14.1421, 100.0]
    >>> round(float(abs(Q(10j))), 6)
    0.707107
    """
    order = check_order(order, "order", 1, MAX_Q_ORDER)
    tau = check_tau(tau)
    b = _butterworth_poly(order)  # in p = tau s, monic
    den = b * np.array([tau ** (order - i) for i in range(order + 1)])
    return P.make_tf([1.0], den)


# --------------------------------------------------------------------------- #
# Kim & Chung families
# --------------------------------------------------------------------------- #
def _check_kim(order: Any, tau: Any, Bn: Any, Dn: Any):
    order = check_kim_order(order)
    tau = check_tau(tau)
    Bn = check_positive("Bn", Bn, "kg m^2")
    Dn = check_nonnegative("Dn", Dn, "N m s/rad")
    return order, tau, Bn, Dn


def kim_nominal_plant(Bn: float, Dn: float) -> control.TransferFunction:
    r"""Nominal motor-side model of Kim & Chung, ``P_n(s) = 1/(B_n s^2 + D_n s)``.

    Parameters
    ----------
    Bn : float
        Nominal motor inertia (link side of the gearbox) [kg m^2], > 0.
    Dn : float
        Nominal viscous damping [N m s/rad], >= 0 (a negative value would be an
        unstable nominal plant, which Remarks 1-3 do not cover).

    Returns
    -------
    control.TransferFunction
        Motor angle [rad] per torque [N m].

    References
    ----------
    M. J. Kim and W. K. Chung, IROS 2014, sec. II (before Remark 1).

    Examples
    --------
    >>> Pn = kim_nominal_plant(2.3, 0.01)
    >>> [float(c) for c in Pn.den[0][0]]
    [1.0, 0.004347826086956522, 0.0]
    """
    Bn = check_positive("Bn", Bn, "kg m^2")
    Dn = check_nonnegative("Dn", Dn, "N m s/rad")
    return P.make_tf([1.0], [Bn, Dn, 0.0])


def lead_max_phase(alpha: float) -> float:
    r"""Maximum phase lead of ``(T s + 1)/(alpha T s + 1)`` in degrees.

    .. math::

        \sin\varphi_{max} = \frac{1-\alpha}{1+\alpha},\qquad
        \omega_{max} = \frac{1}{T\sqrt{\alpha}}

    (Kim & Chung Remark 1 writes the inverse, ``alpha = (1 - sin φ)/(1 + sin φ)``.)

    Parameters
    ----------
    alpha : float
        Lead ratio, ``0 < alpha < 1``.

    Returns
    -------
    float
        ``φ_max`` [deg].

    References
    ----------
    Kim & Chung, IROS 2014, Remark 1 (``alpha = 1/9`` gives 53.13 deg at
    ``ω = 1/tau`` when ``T = 3 tau``).

    Examples
    --------
    >>> round(lead_max_phase(1 / 9), 2)
    53.13
    """
    alpha = check_positive("alpha", alpha)
    if not alpha < 1.0:
        raise ParameterError("alpha", alpha, "a lead ratio 0 < alpha < 1")
    return math.degrees(math.asin((1.0 - alpha) / (1.0 + alpha)))


@dataclass(frozen=True)
class KimGains:
    """Parameters of Kim & Chung's inner controller ``C(s)`` for one design.

    Attributes
    ----------
    order : str
        One of ``"1"``, ``"2-1"``, ``"3-1"``, ``"3-2"``.
    k : float
        Overall gain ``k = K + 1/gamma^2`` of the PD/PID forms (Remarks 2-3)
        [N m s/rad]; for ``"3-1"`` it is ``K_L`` [N m/rad].
    KP : float
        ``K_P`` of ``C = k (s + K_P [+ K_I/s])`` [1/s]; ``nan`` for ``"3-1"``.
    KI : float
        ``K_I`` [1/s^2] (``"3-2"`` only, else 0).
    KL, T, TI, alpha : float
        Lead/PI parameters of Remark 1 (``nan`` for the other orders).
    phi_max_deg, omega_max : float
        Lead maximum phase [deg] and its frequency [rad/s] (Remark 1).
    """

    order: str
    k: float
    KP: float
    KI: float
    KL: float
    T: float
    TI: float
    alpha: float
    phi_max_deg: float
    omega_max: float


def kim_gains(order: str, tau: float, Bn: float, Dn: float) -> KimGains:
    r"""Gains of Kim & Chung's inner controller ``C(s)`` for time constant ``tau``.

    With ``P_n = 1/(B_n s^2 + D_n s)``:

    * ``"3-1"`` (Remark 1): ``K_L = B_n/(3 tau^2)``, ``T = 3 tau``,
      ``T_I = B_n/D_n``, ``alpha = 1/9`` (``φ_max = 53.13 deg`` at
      ``ω = 1/tau``).
    * ``"1"`` (Remark 2): ``k = g B_n`` with ``g = 1/tau``, ``K_P = D_n/B_n``.
    * ``"2-1"`` (Remark 2, PD): ``k = 2 B_n/tau - D_n``,
      ``K_P = B_n/(tau^2 k)`` (our choice: it places both poles of Q at
      ``-1/tau``; the paper leaves ``k`` and ``K_P`` free).
    * ``"3-2"`` (Remark 3, PID): ``k = 3 B_n/tau - D_n``,
      ``K_P = 3 B_n/(tau^2 k)``, ``K_I = B_n/(tau^3 k)`` (all three poles at
      ``-1/tau``; our choice, as above).

    For ``"2-1"`` and ``"3-2"`` the choice reduces to the binomial ``Q_21`` and
    ``Q_32`` when ``D_n = 0``.  ``k = K + 1/gamma^2`` splits into the
    H∞ parameters of Remarks 2-3 for any ``gamma`` with ``K >= 0``.

    Parameters
    ----------
    order : {"1", "2-1", "3-1", "3-2"}
    tau : float
        Time constant [s].
    Bn : float
        Nominal inertia [kg m^2].
    Dn : float
        Nominal damping [N m s/rad].

    Returns
    -------
    KimGains

    Raises
    ------
    ParameterError
        Bad order, ``tau <= 0``, ``Bn <= 0``, ``Dn < 0``, or (for ``"2-1"``,
        ``"3-2"``) ``tau`` so large that ``k <= 0``.

    References
    ----------
    Kim & Chung, IROS 2014, Remarks 1-3, eq. (9)-(15).

    Examples
    --------
    >>> g = kim_gains("3-1", 0.01, 2.3, 0.01)
    >>> round(g.KL, 3), round(g.T, 3), round(g.TI, 9), round(g.phi_max_deg, 2), round(g.omega_max, 6)
    (7666.667, 0.03, 230.0, 53.13, 100.0)
    """
    order, tau, Bn, Dn = _check_kim(order, tau, Bn, Dn)
    nan = math.nan
    if order == "3-1":
        alpha = 1.0 / 9.0
        T = 3.0 * tau
        KL = Bn / (3.0 * tau**2)
        TI = Bn / Dn if Dn > 0 else math.inf
        return KimGains(
            order,
            KL,
            nan,
            0.0,
            KL,
            T,
            TI,
            alpha,
            lead_max_phase(alpha),
            1.0 / (T * math.sqrt(alpha)),
        )
    if order == "1":
        return KimGains(order, Bn / tau, Dn / Bn, 0.0, nan, nan, nan, nan, nan, nan)
    if order == "2-1":
        k = 2.0 * Bn / tau - Dn
        if not k > 0:
            raise ParameterError(
                "tau", tau, f"tau < 2 Bn/Dn = {2 * Bn / Dn:.6g} s for a 2-1 order Q"
            )
        return KimGains(order, k, Bn / (tau**2 * k), 0.0, nan, nan, nan, nan, nan, nan)
    k = 3.0 * Bn / tau - Dn
    if not k > 0:
        raise ParameterError("tau", tau, f"tau < 3 Bn/Dn = {3 * Bn / Dn:.6g} s for a 3-2 order Q")
    return KimGains(
        order, k, 3.0 * Bn / (tau**2 * k), Bn / (tau**3 * k), nan, nan, nan, nan, nan, nan
    )


def kim_tau_validity(order: str, Bn: float, Dn: float) -> float:
    """The largest ``tau`` [s] for which Kim & Chung's filter of ``order`` exists with a
    viscous nominal ``Dn``: ``2 Bn/Dn`` for 2-1, ``3 Bn/Dn`` for 3-2 (their loop gain
    ``k`` must stay positive), unbounded otherwise (or with ``Dn = 0``)."""
    if Dn <= 0 or order in ("1", "3-1"):
        return math.inf
    return (2.0 if order == "2-1" else 3.0) * Bn / Dn


def kim_inner_controller(order: str, tau: float, Bn: float, Dn: float) -> control.TransferFunction:
    r"""Kim & Chung's inner controller ``C(s)`` (Fig. 2b) for a Q-filter order.

    .. math::

        \text{3-1: } C = K_L\frac{Ts+1}{\alpha Ts+1}\left(1+\frac{1}{T_I s}\right),\quad
        \text{1, 2-1: } C = k(s+K_P),\quad
        \text{3-2: } C = k\left(s+K_P+\frac{K_I}{s}\right)

    with the gains of :func:`kim_gains`.  ``C`` acts on ``θ_n - θ`` [rad] and
    returns the compensation torque ``τ_a`` [N m].  The PD forms (``"1"``,
    ``"2-1"``) are improper (a pure derivative); discretise them with
    :func:`flexjoint.design.dob.discretize_inner_controller` (backward
    Euler), which handles that.  For ``"3-1"`` with ``D_n = 0`` the PI factor
    is absent (``T_I = inf``).

    Parameters
    ----------
    order : {"1", "2-1", "3-1", "3-2"}
    tau : float
        Time constant of the resulting Q [s].
    Bn, Dn : float
        Nominal inertia [kg m^2] and damping [N m s/rad].

    Returns
    -------
    control.TransferFunction
        ``C(s)`` [N m/rad].

    References
    ----------
    Kim & Chung, IROS 2014, eq. (5), (9), (11), (14).

    Examples
    --------
    >>> C = kim_inner_controller("1", 0.1, 2.3, 0.01)
    >>> [round(float(c), 6) for c in C.num[0][0]], [float(c) for c in C.den[0][0]]
    ([23.0, 0.1], [1.0])
    """
    g = kim_gains(order, tau, Bn, Dn)
    if g.order == "3-1":
        num = g.KL * P.conv([g.T, 1.0], [Bn, Dn])
        den = P.conv([g.alpha * g.T, 1.0], [Bn, 0.0])
        num, den = P.cancel(num, den)
    elif g.order in ("1", "2-1"):
        num, den = g.k * np.array([1.0, g.KP]), np.array([1.0])
    else:
        num, den = g.k * np.array([1.0, g.KP, g.KI]), np.array([1.0, 0.0])
    return P.make_tf(num, den)


def kim_q(order: str, tau: float, Bn: float, Dn: float) -> control.TransferFunction:
    r"""Q-filter of Kim & Chung (Remarks 1-3) for ``P_n = 1/(B_n s^2 + D_n s)``.

    Closed forms of ``Q = P_n C/(1 + P_n C)`` with the gains of
    :func:`kim_gains`:

    .. math::

        Q_1 = \frac{1}{\tau s + 1},\quad
        Q_{2\text{-}1} = \frac{(2\tau - D_n\tau^2/B_n)s + 1}{(\tau s+1)^2},\quad
        Q_{3\text{-}1} = \frac{3\tau s + 1}{(\tau s+1)^3},\quad
        Q_{3\text{-}2} = \frac{(3\tau^2 - D_n\tau^3/B_n)s^2 + 3\tau s + 1}{(\tau s+1)^3}

    ``Q_1`` is Remark 2's ``g/(s + g)`` with ``g = 1/tau``; ``Q_{3-1}`` is
    exactly the binomial ``Q_31`` (Remark 1, independent of ``D_n``).  The
    paper prints the cubic term of eq. (10) as ``(τs)^2``: a typo.

    Parameters
    ----------
    order : {"1", "2-1", "3-1", "3-2"}
    tau : float
        Time constant [s].
    Bn, Dn : float
        Nominal inertia [kg m^2] and damping [N m s/rad].

    Returns
    -------
    control.TransferFunction

    References
    ----------
    Kim & Chung, IROS 2014, eq. (10), (12) and Remarks 1-3.

    Examples
    --------
    >>> Q = kim_q("3-1", 0.2, 2.3, 0.01)
    >>> [round(float(c), 6) for c in Q.num[0][0]]
    [75.0, 125.0]
    >>> bool(abs(Q(0) - 1) < 1e-12)
    True
    """
    g = kim_gains(order, tau, Bn, Dn)
    den = np.array([tau**3, 3 * tau**2, 3 * tau, 1.0])
    if g.order == "1":
        num, den = np.array([1.0]), np.array([tau, 1.0])
    elif g.order == "2-1":
        num, den = np.array([g.k * tau**2 / Bn, 1.0]), np.array([tau**2, 2 * tau, 1.0])
    elif g.order == "3-1":
        num = np.array([3 * tau, 1.0])
    else:
        num = np.array([g.k * tau**3 / Bn, 3 * tau, 1.0])
    return P.make_tf(num, den)


# --------------------------------------------------------------------------- #
# C <-> Q
# --------------------------------------------------------------------------- #
def q_from_c(C: Any, Pn: Any) -> control.TransferFunction:
    r"""Q-filter equivalent to an inner controller: ``Q = P_n C/(1 + P_n C)``.

    Common factors are cancelled, so e.g. the PI zero of Remark 1 cancels the
    nominal plant pole ``-D_n/B_n``.

    Parameters
    ----------
    C : control.TransferFunction
        Inner controller (may be improper, e.g. a PD).
    Pn : control.TransferFunction
        Nominal plant.

    Returns
    -------
    control.TransferFunction

    References
    ----------
    Kim & Chung, IROS 2014, footnote 4.

    Examples
    --------
    >>> Pn = kim_nominal_plant(2.3, 0.01)
    >>> Q = q_from_c(kim_inner_controller("3-1", 0.2, 2.3, 0.01), Pn)
    >>> [round(float(c), 6) for c in Q.den[0][0]]
    [1.0, 15.0, 75.0, 125.0]
    """
    nc, dc = P.tf_coeffs(C, "C")
    npn, dpn = P.tf_coeffs(Pn, "Pn")
    num = P.polymul(npn, nc)
    den = P.polyadd(P.polymul(dpn, dc), num)
    if not np.any(den):
        raise ParameterError("C", C, "a controller with 1 + Pn C not identically zero")
    num, den = P.cancel(num, den)
    return P.make_tf(num, den)


def c_from_q(Q: Any, Pn: Any) -> control.TransferFunction:
    r"""Inner controller equivalent to a Q-filter: ``C = Q/(P_n (1 - Q))``.

    With ``Q(0) = 1`` the factor ``1 - Q`` vanishes at ``s = 0``, so ``C``
    has integral action unless ``P_n`` has poles at the origin to cancel it.

    Parameters
    ----------
    Q : control.TransferFunction
        Q-filter (``Q != 1``).
    Pn : control.TransferFunction
        Nominal plant (not identically zero).

    Returns
    -------
    control.TransferFunction
        ``C(s)``, possibly improper.

    References
    ----------
    Kim & Chung, IROS 2014, eq. (5).

    Examples
    --------
    >>> Pn = kim_nominal_plant(2.3, 0.0)
    >>> C = c_from_q(binomial_q(1, 0, 0.1), Pn)      # Q = 1/(0.1 s + 1)
    >>> [round(float(c), 6) for c in C.num[0][0]], [float(c) for c in C.den[0][0]]
    ([23.0, 0.0], [1.0])
    """
    nq, dq = P.tf_coeffs(Q, "Q")
    npn, dpn = P.tf_coeffs(Pn, "Pn")
    if not np.any(npn):
        raise ParameterError("Pn", Pn, "a non-zero nominal plant")
    one_minus = P.polysub_clean(dq, nq)
    if not np.any(one_minus):
        raise ParameterError(
            "Q", Q, "a filter different from 1 (C = Q/(Pn(1-Q)) would be infinite)"
        )
    num = P.polymul(nq, dpn)
    den = P.polymul(npn, one_minus)
    num, den = P.cancel(num, den)
    return P.make_tf(num, den)


# --------------------------------------------------------------------------- #
# checks and parsing
# --------------------------------------------------------------------------- #
def check_q(Q: Any, name: str = "Q", tol: float = 1e-9) -> control.TransferFunction:
    r"""Check that ``Q`` is a usable Q-filter and return it.

    Conditions: continuous-time SISO, ``|Q(0) - 1| <= tol`` (so that the DOB
    rejects constant disturbances completely), proper, and stable (all poles
    with negative real part).

    Parameters
    ----------
    Q : control.TransferFunction
    name : str
        Name used in the error message.
    tol : float
        Tolerance on ``Q(0) = 1``.

    Returns
    -------
    control.TransferFunction
        ``Q`` unchanged.

    Raises
    ------
    ParameterError
        If a condition fails (the message quotes ``Q(0)``).

    References
    ----------
    Lee & Jung eq. (13)-(16) (``Q(0) = 1``); Kim & Chung sec. II.

    Examples
    --------
    >>> _ = check_q(binomial_q(2, 0, 0.2))
    >>> import control
    >>> printed = control.tf([1], [0.04, 0.4, 2])   # Lee & Jung eq. (20) as printed
    >>> try:
    ...     check_q(printed)
    ... except ValueError as e:
    ...     print(str(e)[:40])
    Q(0): got 0.5, expected 1 (a Q-filter mu
    """
    num, den = P.tf_coeffs(Q, name)
    if P.timebase(Q):
        raise ParameterError(name, Q, "a continuous-time Q(s)")
    if len(num) > len(den):
        raise ParameterError(name, Q, "a proper Q(s) (numerator degree <= denominator degree)")
    q0 = P.dc_value(num, den)
    if not (math.isfinite(q0) and abs(q0 - 1.0) <= tol):
        raise ParameterError(
            f"{name}(0)",
            round(q0, 12) if math.isfinite(q0) else q0,
            "1 (a Q-filter must pass DC: Q(0) = 1)",
        )
    poles = np.roots(den)
    if poles.size and np.max(poles.real) >= 0:
        raise ParameterError(name, Q, "a stable Q(s) (all poles in the open left half-plane)")
    return Q


def q_from_spec(
    spec: str, tau: float, Bn: float | None = None, Dn: float | None = None
) -> control.TransferFunction:
    """Build a Q-filter from a short text specification.

    Accepted forms: ``"binomial:M,N"`` (``Q_MN``), ``"butterworth:N"``,
    ``"kim:ORDER"`` with ``ORDER`` in ``1, 2-1, 3-1, 3-2`` (needs ``Bn`` and
    ``Dn``), and the shorthand ``"QMN"`` (e.g. ``"Q31"``); the text is parsed
    and checked by :func:`parse_q_spec`.

    Parameters
    ----------
    spec : str
    tau : float
        Time constant [s].
    Bn, Dn : float, optional
        Nominal inertia [kg m^2] and damping [N m s/rad] for the Kim family.

    Returns
    -------
    control.TransferFunction

    Raises
    ------
    ParameterError
        Unknown family or malformed arguments (from :func:`parse_q_spec`),
        missing ``Bn``/``Dn`` for the Kim family.

    References
    ----------
    Lee & Jung eq. (13)-(16); Kim & Chung Remarks 1-3.

    Examples
    --------
    >>> [float(c) for c in q_from_spec("Q20", 1.0).den[0][0]]
    [1.0, 2.0, 1.0]
    """
    family, params = parse_q_spec(spec)
    if family == "binomial":
        m, n = params
        return binomial_q(m, n, tau)
    if family == "butterworth":
        (order,) = params
        return butterworth_q(order, tau)
    if Bn is None or Dn is None:
        raise ParameterError(
            "Bn/Dn", (Bn, Dn), "the nominal inertia and damping for a Kim & Chung Q"
        )
    (kim_order,) = params
    return kim_q(kim_order, tau, Bn, Dn)


def q_family(
    family: str | Callable[[float], Any],
    name: str,
    Bn: float | None = None,
    Dn: float | None = None,
) -> Callable[[float], Any]:
    """A Q-filter family as a function ``tau -> Q``.

    Parameters
    ----------
    family : a spec for :func:`q_from_spec` (``"Q31"``, ``"kim:2-1"``) or a callable
        ``tau -> Q`` (returned as it is)
    name : the parameter's name in the error message
    Bn, Dn : nominal inertia and damping for a Kim & Chung spec

    Raises
    ------
    ParameterError
        ``family`` is neither a string nor a callable.

    Examples
    --------
    >>> make = q_family("Q20", "family")
    >>> [float(c) for c in make(1.0).den[0][0]]
    [1.0, 2.0, 1.0]
    """
    if isinstance(family, str):
        spec = family

        def from_spec(tau: float) -> Any:
            return q_from_spec(spec, tau, Bn, Dn)

        return from_spec
    if callable(family):
        return family
    raise ParameterError(name, family, "a Q spec string or a callable tau -> Q")
