"""The DOB design: filters ``Q`` and ``P_n^{-1} Q`` and their discretisation.

The classic DOB (Lee & Jung Fig. 7) estimates the disturbance as::

    d_hat = Q P_n^{-1} y - Q u

so the controller runs two filters, ``Q`` (on the applied torque ``u``) and
``P_n^{-1} Q`` (on the measured position ``y``).  Both must be proper and
stable, which needs ``rel.deg(Q) >= rel.deg(P_n)`` and a minimum-phase
``P_n``.  The C++ core runs any discrete filter as the state-space recursion
``x[k+1] = A x[k] + B u[k]``, ``y[k] = C x[k] + D u[k]``;
:func:`flexjoint.design.realization.to_discrete_ss` produces that hand-off, and
:func:`flexjoint.design.discretization.discretize` discretises each filter.

Kim & Chung's equivalent form runs an inner controller ``C(s)`` instead;
:func:`discretize_motor_dob` gives the ``(c_1, C_0(z))`` pair their motor-DOB block
runs.  The block specs of :mod:`flexjoint.sim.controllers.dob` and the
``flexjoint design`` command call these same functions.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import control
import numpy as np

from flexjoint.errors import ParameterError, check_choice, check_positive

from . import _poly as P
from ._common import DesignWarning, check_ts
from .discretization import discretize
from .qfilter import check_q
from .specs import C_METHODS, DOB_METHODS

__all__ = [
    "DOBFilters",
    "DiscreteDOB",
    "dob_filters",
    "discretize_dob",
    "discretize_inner_controller",
    "split_derivative",
    "discretize_motor_dob",
    "C_METHODS",
    "DOB_METHODS",
]


@dataclass(frozen=True)
class DOBFilters:
    """Continuous DOB filters built by :func:`dob_filters`.

    Attributes
    ----------
    pn : control.TransferFunction
        Nominal plant ``P_n(s)``.
    q : control.TransferFunction
        Q-filter ``Q(s)`` (``Q(0) = 1``).
    pn_inv_q : control.TransferFunction
        ``P_n(s)^{-1} Q(s)``, proper, common factors cancelled.
    rel_degree_pn, rel_degree_q : int
        Relative degrees of ``P_n`` and ``Q``.
    """

    pn: control.TransferFunction
    q: control.TransferFunction
    pn_inv_q: control.TransferFunction
    rel_degree_pn: int
    rel_degree_q: int

    @property
    def sensitivity(self) -> control.TransferFunction:
        """``S = 1 - Q``, disturbance to output ratio of the ideal DOB loop."""
        num, den = P.tf_coeffs(self.q)
        return P.make_tf(P.polysub_clean(den, num), den)

    def _repr_html_(self) -> str:
        """Notebook summary: the filters, relative degrees, the rejection bandwidth."""
        from .reprs import dob_filters_html

        return dob_filters_html(self)


@dataclass(frozen=True)
class DiscreteDOB:
    """Discrete DOB filters built by :func:`discretize_dob`.

    Attributes
    ----------
    q : control.TransferFunction
        ``Q(z)`` (sampling period ``Ts``).
    pn_inv_q : control.TransferFunction
        ``P_n^{-1} Q (z)``.
    Ts : float
        Sampling period [s].
    method : str
        Discretisation method used.
    pn : control.TransferFunction or None
        ZOH-exact ``P_n(z)`` when ``method == "exact"``, else None.
    """

    q: control.TransferFunction
    pn_inv_q: control.TransferFunction
    Ts: float
    method: str
    pn: control.TransferFunction | None = None

    def _repr_html_(self) -> str:
        """Notebook summary: period, method, the filters and their largest pole radius."""
        from .reprs import discrete_dob_html

        return discrete_dob_html(self)


def _zlist(z: np.ndarray) -> list:
    return [
        complex(round(x.real, 6), round(x.imag, 6))
        if abs(x.imag) > 1e-12
        else round(float(x.real), 6)
        for x in np.atleast_1d(z)
    ]


def dob_filters(Pn: Any, Q: Any, allow_improper: bool = False) -> DOBFilters:
    r"""Build and check the continuous DOB filters ``Q`` and ``P_n^{-1} Q``.

    .. math::

        \hat d = Q(s)\,P_n(s)^{-1}\,y - Q(s)\,u

    Checks: ``Q(0) = 1``, ``Q`` stable and proper; ``P_n^{-1} Q`` proper
    (``rel.deg(Q) >= rel.deg(P_n)``); ``P_n`` minimum phase (its zeros become
    poles of ``P_n^{-1} Q``).  An unstable ``P_n`` is allowed (its poles become
    zeros of ``P_n^{-1} Q``), as for Lee & Jung's inverted stick.

    Parameters
    ----------
    Pn : control.TransferFunction
        Nominal plant, e.g. ``0.095/(s^2 - 5.57)`` [rad/(N m)].
    Q : control.TransferFunction
        Q-filter.
    allow_improper : bool
        Accept an improper ``P_n^{-1} Q`` (e.g. Kim & Chung's 1st and 3-2
        order filters on ``1/(B_n s^2 + D_n s)``, which realise a velocity
        feedback); it can then only be discretised by backward Euler.

    Returns
    -------
    DOBFilters

    Raises
    ------
    ParameterError
        If ``P_n^{-1} Q`` is improper, ``Q(0) != 1``, ``Q`` is unstable or
        ``P_n`` is non-minimum-phase or strictly zero.

    References
    ----------
    Lee & Jung, Fig. 7 and eq. (12)-(16); Kim & Chung, Fig. 2a.

    Examples
    --------
    >>> import control
    >>> from flexjoint.design.qfilter import binomial_q
    >>> f = dob_filters(control.tf([0.095], [1, 0, -5.57]), binomial_q(2, 0, 0.2))
    >>> [round(float(c), 3) for c in f.pn_inv_q.num[0][0]]
    [263.158, 0.0, -1465.789]
    """
    npn, dpn = P.tf_coeffs(Pn, "Pn")
    nq, dq = P.tf_coeffs(Q, "Q")
    if P.timebase(Pn):
        raise ParameterError("Pn", Pn, "a continuous-time nominal plant P_n(s)")
    if not np.any(npn):
        raise ParameterError("Pn", Pn, "a non-zero nominal plant")
    check_q(Q)
    r_pn = P.rel_degree(npn, dpn)
    r_q = P.rel_degree(nq, dq)
    if r_pn < 0:
        raise ParameterError("Pn", Pn, "a proper nominal plant")
    if r_q < r_pn and not allow_improper:
        raise ParameterError(
            "Q",
            f"relative degree {r_q}",
            f"relative degree >= {r_pn} (that of Pn), else Pn^-1 Q is improper",
        )
    zeros = np.roots(npn) if len(npn) > 1 else np.array([])
    if zeros.size and np.max(zeros.real) >= -1e-12 * max(1.0, np.max(np.abs(zeros))):
        bad = zeros[zeros.real >= -1e-12 * max(1.0, np.max(np.abs(zeros)))]
        raise ParameterError(
            "Pn zeros",
            _zlist(bad),
            "a minimum-phase nominal plant (zeros of Pn are poles of Pn^-1 Q)",
        )
    num, den = P.cancel(P.polymul(dpn, nq), P.polymul(npn, dq))
    return DOBFilters(P.make_tf(npn, dpn), P.make_tf(nq, dq), P.make_tf(num, den), r_pn, r_q)


# --------------------------------------------------------------------------- #
# discretisation of the DOB filters and of Kim & Chung's inner controller
# --------------------------------------------------------------------------- #
def discretize_dob(
    Pn: Any,
    Q: Any,
    Ts: float,
    method: str = "zoh",
    prewarp_hz: float | None = None,
    tau: float | None = None,
    allow_improper: bool = False,
) -> DiscreteDOB:
    r"""Discrete DOB filters ``Q(z)`` and ``P_n^{-1}Q(z)`` for the controller.

    For the methods of :func:`discretize` both filters are discretised
    separately from their continuous forms (:func:`dob_filters`).  With
    ``method="exact"`` the nominal model itself is discretised exactly
    (ZOH equivalent ``P_n(z)``, exact at the sampling instants for the
    held torque) and the position filter is ``Q(z)/P_n(z)`` with ``Q(z)`` the
    ZOH equivalent of ``Q``:

    .. math::

        P_n(z) = (1 - z^{-1})\,\mathcal{Z}\{P_n(s)/s\},\qquad
        (P_n^{-1}Q)(z) = Q_{zoh}(z) / P_n(z)

    ``P_n(z)`` has sampling zeros (at ``z = -1`` for a symmetric double
    integrator such as ``1/(s^2 - a^2)``); they become poles of the filter, so
    "exact" raises if one lies outside the unit circle and warns if one lies
    on it (an undamped Nyquist-frequency mode).

    Parameters
    ----------
    Pn, Q : control.TransferFunction
        Continuous nominal plant and Q-filter.
    Ts : float
        Sampling period [s].
    method : str
        One of :data:`DOB_METHODS` (:data:`METHODS` and ``"exact"``).
    prewarp_hz : float, optional
        Tustin prewarping frequency [Hz].
    tau : float, optional
        Q time constant [s]; if given, a :class:`DesignWarning` is issued when
        ``tau < Ts`` (Lee & Jung's sampling bound, eq. 19).
    allow_improper : bool
        Accept an improper ``P_n^{-1} Q`` (see :func:`dob_filters`); it is
        then discretised by backward Euler whatever ``method`` is (the
        attribute ``method`` records ``"<method>+backward_euler"``).

    Returns
    -------
    DiscreteDOB

    Raises
    ------
    ParameterError
        From :func:`dob_filters` or :func:`discretize`, or a sampling zero
        of ``P_n(z)`` outside the unit circle for ``method="exact"``.

    References
    ----------
    Lee & Jung eq. (19), (22)-(23).

    Examples
    --------
    >>> import control
    >>> from flexjoint.design.qfilter import binomial_q
    >>> from flexjoint.design.realization import coeffs_dict
    >>> d = discretize_dob(control.tf([0.095], [1, 0, -5.57]), binomial_q(2, 0, 0.2), 0.01)
    >>> c = coeffs_dict(d.pn_inv_q)
    >>> [float(f"{x:.4g}") for x in c["num"]], [float(f"{x:.4g}") for x in c["den"]]
    ([263.2, -526.1, 262.8], [1.0, -1.902, 0.9048])
    """
    Ts = check_ts(Ts)
    filters = dob_filters(Pn, Q, allow_improper=allow_improper)
    improper = filters.rel_degree_q < filters.rel_degree_pn
    if tau is not None and float(tau) < Ts:
        warnings.warn(
            f"tau = {float(tau):.6g} s is below the sampling bound Ts = {Ts:.6g} s "
            "(Lee & Jung eq. 19)",
            DesignWarning,
            stacklevel=2,
        )
    if method == "exact" and not improper:
        pnd = discretize(filters.pn, Ts, "zoh")
        qd = discretize(filters.q, Ts, "zoh")
        npd, dpd = P.tf_coeffs(pnd)
        nqd, dqd = P.tf_coeffs(qd)
        zeros = np.roots(npd) if len(npd) > 1 else np.array([])
        if zeros.size:
            rmax = float(np.max(np.abs(zeros)))
            if rmax > 1.0 + 1e-9:
                raise ParameterError(
                    "Pn(z) zeros",
                    _zlist(zeros),
                    "sampling zeros inside the unit circle for method='exact' (its inverse is "
                    "unstable); use zoh/tustin/matched on Pn^-1 Q instead",
                )
            if rmax > 1.0 - 1e-3:
                warnings.warn(
                    f"method='exact': Pn(z) has a sampling zero on the unit circle "
                    f"(|z| = {rmax:.9f}); Pn^-1 Q(z) then has an undamped pole there",
                    DesignWarning,
                    stacklevel=2,
                )
        num, den = P.cancel(P.polymul(nqd, dpd), P.polymul(dqd, npd))
        if len(num) > len(den):
            raise ParameterError("Q", "relative degree", "rel.deg(Q(z)) >= rel.deg(Pn(z))")
        return DiscreteDOB(qd, P.make_tf(num, den, Ts), Ts, "exact", pnd)
    check_choice("method", method, DOB_METHODS)
    if improper:
        qm = "zoh" if method == "exact" else method
        qd = discretize(filters.q, Ts, qm, prewarp_hz)
        pd = discretize(filters.pn_inv_q, Ts, "backward_euler")
        return DiscreteDOB(qd, pd, Ts, f"{qm}+backward_euler", None)
    qd = discretize(filters.q, Ts, method, prewarp_hz)
    pd = discretize(filters.pn_inv_q, Ts, method, prewarp_hz)
    return DiscreteDOB(qd, pd, Ts, method, None)


def discretize_inner_controller(
    C: Any,
    Ts: float,
    method: str = "backward_euler",
    derivative_tau: float | None = None,
    prewarp_hz: float | None = None,
) -> control.TransferFunction:
    r"""Discretise Kim & Chung's inner controller ``C(s)`` for the inner loop.

    ``C`` acts on ``e = θ_n - θ`` and gives ``τ_a``.  The PD forms
    ``k (s + K_P)`` are improper: by default they are discretised by backward
    Euler, ``s -> (z - 1)/(T_s z)``, i.e. ``τ_a[k] = k((e[k] - e[k-1])/T_s + K_P
    e[k])``.  With ``derivative_tau = τ_f`` an improper ``C`` is first made
    proper by ``1/(τ_f s + 1)^{r}`` (``r`` = excess of numerator degree), which
    allows any other method.

    Parameters
    ----------
    C : control.TransferFunction
        Continuous controller.
    Ts : float
        Sampling period [s] (Kim & Chung: 0.002 s, 500 Hz).
    method : str
        One of :data:`METHODS`.
    derivative_tau : float, optional
        Derivative filter time constant [s].
    prewarp_hz : float, optional
        Tustin prewarping frequency [Hz].

    Returns
    -------
    control.TransferFunction
        ``C(z)`` [N m/rad].

    References
    ----------
    Kim & Chung, IROS 2014, eq. (11), (14) and sec. IV (500 Hz).

    Examples
    --------
    >>> import control
    >>> Cz = discretize_inner_controller(control.tf([23.0, 0.1], [1]), 0.002)
    >>> [round(float(c), 4) for c in Cz.num[0][0]], [float(c) for c in Cz.den[0][0]]
    ([11500.1, -11500.0], [1.0, 0.0])
    """
    num, den = P.tf_coeffs(C, "C")
    excess = len(num) - len(den)
    if excess > 0 and derivative_tau is not None:
        tf_ = check_positive("derivative_tau", derivative_tau, "s")
        filt = np.array([1.0])
        for _ in range(excess):
            filt = P.conv(filt, [tf_, 1.0])
        den = P.conv(den, filt)
        C = P.make_tf(num, den)
    return discretize(C, Ts, method, prewarp_hz)


def split_derivative(C: Any, name: str = "C") -> tuple[float, control.TransferFunction]:
    r"""Split a controller with at most one excess zero into ``C(s) = c_1 s + C_0(s)``.

    ``C_0`` is proper; ``c_1 = 0`` when ``C`` is proper.  Kim & Chung's PD and PID
    inner controllers (Remarks 2-3) have ``c_1 = k``: the motor-DOB block applies
    ``c_1`` to the velocity error ``dθ_n - dθ`` (both known exactly at the tick) and
    discretises only ``C_0`` (:func:`discretize_motor_dob`).

    Parameters
    ----------
    C : control.TransferFunction
        Continuous controller, numerator degree at most denominator degree + 1.
    name : str
        Name used in the error messages.

    Returns
    -------
    c1 : float
        Derivative gain [N m s/rad].
    C0 : control.TransferFunction
        Proper remainder, continuous.

    Raises
    ------
    ParameterError
        A discrete ``C``, or more than one excess zero.

    References
    ----------
    Kim & Chung, IROS 2014, eq. (11), (14) (``a = k(ė + K_P e [+ K_I ∫e])``).

    Examples
    --------
    >>> import control
    >>> c1, C0 = split_derivative(control.tf([23.0, 0.1], [1.0]))
    >>> c1, [float(x) for x in C0.num[0][0]]
    (23.0, [0.1])
    """
    num, den, dt = P.tf_parts(C, name)
    if dt:
        raise ParameterError(name, P.tf_repr(C), "a continuous-time C(s)")
    excess = len(num) - len(den)
    if excess > 1:
        raise ParameterError(
            name,
            f"improper C(s) (numerator degree exceeds the denominator's by {excess})",
            "a proper C(s) or one with a single derivative (PD/PID)",
        )
    if excess == 1:
        c1 = num[0] / den[0]
        rem = num - c1 * np.concatenate([den, [0.0]])
        num0 = P.trim(rem[1:])
        return float(c1), control.tf(num0, den)
    return 0.0, control.tf(num, den)


def discretize_motor_dob(
    C: Any, Ts: float, method: str = "tustin", prewarp_hz: float | None = None, name: str = "C"
) -> tuple[float, control.TransferFunction]:
    r"""Kim & Chung's inner controller as the motor-DOB block runs it: ``(c_1, C_0(z))``.

    ``C(s) = c_1 s + C_0(s)`` (:func:`split_derivative`); the block computes

    .. math::

        \tau_a[k] = c_1\,(\dot\theta_n[k] - \dot\theta[k]) + C_0(z)\,(\theta_n - \theta)[k]

    with ``C_0(z)`` the discretisation of ``C_0(s)`` by ``method``.  A static
    ``C_0`` (the PD orders ``"1"``, ``"2-1"``) stays the same gain for every method.
    :class:`flexjoint.sim.controllers.MotorDOB` and ``flexjoint design dob|qfilter``
    both call this function, so the coefficients printed are the ones simulated.

    Parameters
    ----------
    C : control.TransferFunction
        Continuous inner controller (at most one excess zero), e.g. from
        :func:`flexjoint.design.qfilter.kim_inner_controller`.
    Ts : float
        Sampling period [s].
    method : str
        One of :data:`C_METHODS`.
    prewarp_hz : float, optional
        Tustin prewarping frequency [Hz].
    name : str
        Name of ``C`` in the error messages (errors of the discretisation are
        reported as ``<name>.<parameter>``).

    Returns
    -------
    c1 : float
        Gain on the velocity error [N m s/rad].
    C0z : control.TransferFunction
        ``C_0(z)`` [N m/rad], ``dt = Ts``.

    Raises
    ------
    ParameterError
        From :func:`split_derivative` or :func:`discretize`.

    References
    ----------
    Kim & Chung, IROS 2014, Fig. 3, eq. (11), (14), sec. IV (500 Hz).

    Examples
    --------
    >>> from flexjoint.design.qfilter import kim_inner_controller
    >>> from flexjoint.design.realization import coeffs_dict
    >>> c1, C0z = discretize_motor_dob(kim_inner_controller("3-2", 0.01, 2.3, 0.01), 0.002)
    >>> round(c1, 6), coeffs_dict(C0z)["den"]
    (689.99, [1.0, -1.0])
    """
    Ts = check_ts(Ts)
    method = check_choice("method", method, C_METHODS)
    c1, C0 = split_derivative(C, name)
    num, den, _ = P.tf_parts(C0, name)
    if len(den) == 1 and len(num) == 1:  # a static gain
        return c1, control.tf([num[0] / den[0]], [1.0], Ts)
    try:
        return c1, discretize(C0, Ts, method, prewarp_hz)
    except ParameterError as e:
        raise ParameterError(f"{name}.{e.name}", P.tf_repr(e.value), e.expected) from None
