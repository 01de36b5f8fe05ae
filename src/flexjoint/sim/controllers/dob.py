"""Disturbance observers as blocks: Kim & Chung's motor-side DOB (IROS 2014, Fig. 3)
wrapping any motor-level controller, and the classic DOB of Lee & Jung wrapping any
outer controller of a rigid plant.

Filters are designed and discretised here with :mod:`flexjoint.design` (python-control)
and executed by the native core as discrete state-space recursions
(``_core.DiscreteSS``): the same numbers drive analysis and simulation.
"""

from __future__ import annotations

import functools
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

import numpy as np

from flexjoint.design.specs import C_METHODS, DOB_METHODS, KIM_ORDERS, CMethod, DobMethod, KimOrder
from flexjoint.errors import ParameterError, check_nonnegative
from flexjoint.sim.blocks import OBJECT, BlockSpec, gains
from flexjoint.sim.controllers.motor import check_gain_signs, inherit_rate

__all__ = [
    "SS",
    "MotorDOBLowered",
    "ClassicDOBLowered",
    "MotorDOB",
    "ClassicDOB",
    "ORDERS",
    "FEEDBACK",
    "REALIZATIONS",
    "C_METHODS",
    "DOB_METHODS",
    "split_derivative",
    "sections",
    "delta_cascade",
]

#: Q-filter orders of Kim & Chung (Remarks 1-3); "1st" is accepted for "1".  The orders and
#: the discretisation methods (C_METHODS: the proper part of C(s); DOB_METHODS: the classic
#: DOB's filters) belong to flexjoint.design.specs and are re-exported here.
ORDERS = KIM_ORDERS
Feedback = Literal["estimated", "measured"]
FEEDBACK: tuple[str, ...] = typing.get_args(Feedback)
#: what the classic DOB measures as y
Output = Literal["q", "theta"]
#: how the classic DOB runs its filters: "ss" the balanced state space (fj_classic_dob.h),
#: "sos" cascades of second-order sections (fj_classic_dob_sos.h)
Realization = Literal["ss", "sos"]
REALIZATIONS: tuple[str, ...] = typing.get_args(Realization)


# ----------------------------------------------------------------------------- helpers
def _coeffs(sys: Any, name: str) -> tuple[np.ndarray, np.ndarray, Any]:
    """``(num, den, dt)``, ``dt`` True if unspecified: :func:`flexjoint.design._poly.tf_parts`."""
    from flexjoint.design._poly import tf_parts

    return tf_parts(sys, name)


def _tfstr(sys: Any) -> Any:
    """A one-line description of a python-control system for error messages."""
    from flexjoint.design._poly import tf_repr

    return tf_repr(sys)


def _reraise(prefix: str, err: ParameterError) -> ParameterError:
    return ParameterError(f"{prefix}.{err.name}", _tfstr(err.value), err.expected)


def split_derivative(C: Any, name: str = "C"):
    r"""``C(s) = c_1 s + C_0(s)``: :func:`flexjoint.design.dob.split_derivative`.

    Returns
    -------
    c1 : float
    C0 : control.TransferFunction (continuous)
    """
    from flexjoint.design.dob import split_derivative as split

    return split(C, name)


def _ss_filter(sysd: Any, name: str, allow_integrators: bool):
    """Discrete TF -> (A, B, C, D) -> _core.DiscreteSS, after a pole check."""
    from flexjoint import _core
    from flexjoint.design.realization import to_discrete_ss

    num, den, dt = _coeffs(sysd, name)
    if len(num) > len(den):
        raise ParameterError(name, _tfstr(sysd), "a proper (causal) discrete filter")
    poles = np.roots(den) if len(den) > 1 else np.zeros(0)
    for p in poles:
        r = abs(p)
        at_one = allow_integrators and abs(p - 1.0) < 1e-6
        if not (r < 1.0 - 1e-12 or at_one):
            what = (
                "poles inside the unit circle (integrators z = 1 allowed)"
                if allow_integrators
                else "poles strictly inside the unit circle"
            )
            raise ParameterError(
                name, f"unstable discrete filter (pole {complex(p):.6g}, |z| = {r:.6g})", what
            )
    if len(den) == 1:
        return _core.DiscreteSS(np.zeros((0, 0)), np.zeros(0), np.zeros(0), float(num[0] / den[0]))
    try:
        A, B, Cm, D = to_discrete_ss(sysd)
    except ParameterError as e:
        raise _reraise(name, e) from None
    return _core.DiscreteSS(
        np.asarray(A, float),
        np.asarray(B, float).ravel(),
        np.asarray(Cm, float).ravel(),
        float(np.asarray(D).ravel()[0]),
    )


@dataclass(frozen=True)
class SS:
    """A discrete SISO filter as the core runs it (the kernel ``cpp/kernels/fj_dss.h``):
    ``y = C x + D u``, ``x+ = A x + B u``; ``A`` is m x m (m = 0: a static gain)."""

    A: tuple
    B: tuple
    C: tuple
    D: float

    @property
    def order(self) -> int:
        return len(self.B)

    @classmethod
    def of(cls, sysd: Any, name: str, allow_integrators: bool = False) -> SS:
        """The realisation of the discrete transfer function ``sysd`` (after the pole
        check of the blocks: proper, stable, integrators z = 1 if ``allow_integrators``)."""
        f = _ss_filter(sysd, name, allow_integrators)
        if f.order == 0:
            return cls((), (), (), float(f.dc_gain()))
        from flexjoint.design.realization import to_discrete_ss

        A, B, Cm, D = to_discrete_ss(sysd)
        return cls(
            tuple(tuple(float(v) for v in row) for row in np.asarray(A, float)),
            tuple(float(v) for v in np.asarray(B, float).ravel()),
            tuple(float(v) for v in np.asarray(Cm, float).ravel()),
            float(np.asarray(D).ravel()[0]),
        )

    def core(self):
        """The native filter (``_core.DiscreteSS``) of these numbers."""
        from flexjoint import _core

        m = self.order
        return _core.DiscreteSS(
            np.asarray(self.A, float).reshape(m, m),
            np.asarray(self.B, float),
            np.asarray(self.C, float),
            float(self.D),
        )


@dataclass(frozen=True)
class MotorDOBLowered:
    """What a :class:`MotorDOB` is for the core and the generated C (the parameters of the
    kernel ``cpp/kernels/fj_motor_dob.h``, per joint): the nominal motor ``Bn``, ``Dn``,
    ``C(s) = c1 s + C0(z)``, the passivity threshold ``eps``, the feedback; ``C0_z``: the
    discrete ``C0`` as text (for comments).  The exact-ZOH coefficients of the nominal
    motor depend on the period the engine configures; the kernel computes them
    (``fj_motor_dob_configure``, ``_core.motor_dob_kernel``)."""

    Bn: tuple
    Dn: tuple
    c1: tuple
    eps: tuple
    C0: tuple  # SS per joint
    estimated: bool
    C0_z: tuple


@dataclass(frozen=True)
class ClassicDOBLowered:
    """What a :class:`ClassicDOB` is for the core and the generated C, per joint: the
    filters ``(P_n^-1 Q)(z)`` and ``Q(z)`` and whether ``y`` is the link angle.  With
    ``realization="ss"`` the filters are :class:`SS` (the kernel
    ``cpp/kernels/fj_classic_dob.h``); with ``"sos"`` they are second-order sections in
    the delta operator, a tuple of rows ``(b0, b1, b2, a1, a2)`` per joint
    (:func:`sections`, the kernel ``cpp/kernels/fj_classic_dob_sos.h``)."""

    pnq: tuple  # per joint: SS ("ss") or rows of sections ("sos")
    q: tuple  # per joint: SS ("ss") or rows of sections ("sos")
    link: bool
    realization: str = "ss"


def _content_key(value: Any, name: str) -> Any:
    """A hashable key of a DOB design input by its content: a transfer function by its
    coefficients and sample period, a ``{num, den}`` table by its numbers, else itself."""
    if value is None or isinstance(value, (str, int, float)):
        return value
    if isinstance(value, Mapping):
        return tuple(
            (str(k), tuple(float(x) for x in np.ravel(np.asarray(v, float))))
            for k, v in sorted(value.items())
        )
    num, den, dt = _coeffs(value, name)
    return (tuple(map(float, num)), tuple(map(float, den)), dt)


class _DesignKey:
    """The inputs of a DOB's filter design as a hashable content key (``key``, built with
    :func:`_content_key`); carries the spec the design reads and the design's arguments."""

    def __init__(self, spec: Any, key: tuple, *args: float):
        self.spec, self.key, self.args = spec, key, args

    def __hash__(self) -> int:
        return hash(self.key)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _DesignKey) and self.key == other.key


@functools.lru_cache(maxsize=256)
def _motor_dob_design(key: _DesignKey) -> tuple:
    """``(c1, C0(z), SS of C0)`` of one joint (cached by the design's inputs)."""
    c1, C0z = key.spec._design_joint(*key.args)
    return c1, C0z, SS.of(C0z, f"{key.spec.name}.C(z)", allow_integrators=True)


# ----------------------------------------------------------------------------- MotorDOB
@dataclass(frozen=True, kw_only=True)
class MotorDOB(BlockSpec):
    r"""Kim & Chung's motor-side DOB around any motor-level controller (Fig. 3).

    The block integrates the nominal motor model, driven by the wrapped controller's output
    ``tau_c`` and the **measured** joint torque ``tau_s``,

    .. math::

        B_n\ddot\theta_n + D_n\dot\theta_n + \tau_s = \tau_c + \tau_k,

    and sends ``tau_m = tau_c + tau_k + tau_a`` to the motor, with the inner controller
    ``tau_a = C(z) (theta_n - theta)``.  With ``feedback="estimated"`` (the paper's
    scheme) the wrapped controller sees ``(theta_n, dtheta_n)`` instead of the measured
    ``(theta, dtheta)``; with ``feedback="measured"`` it sees the measured signals (the
    variant the paper shows to lose asymptotic stability).

    ``C(s)`` is Kim & Chung's inner controller for ``order`` and ``tau``
    (:func:`flexjoint.design.qfilter.kim_inner_controller`), or ``c`` given directly, or
    derived from a designed ``q`` by ``C = Q / (P_n (1 - Q))``.  It is split into
    ``C = c_1 s + C_0(s)``: the derivative part uses the velocity error
    ``dtheta_n - dtheta``, ``C_0`` is discretised with ``method`` at the block rate.
    The nominal model is advanced between ticks by its exact zero-order-hold
    discretisation (the block's inputs are held over the tick, like the real torque).

    Parameters
    ----------
    inner : the wrapped motor-level controller (e.g. ``MotorPD``, ``GravityCompPD``)
    Bn : nominal motor inertia [kg m^2], > 0, scalar or one per joint
    Dn : nominal motor damping [Nm s/rad], >= 0, scalar or one per joint
    order : ``"1"`` (or ``"1st"``), ``"2-1"``, ``"3-1"``, ``"3-2"`` (Remarks 1-3)
    tau : Q-filter time constant [s]
    feedback : ``"estimated"`` or ``"measured"``
    rate_hz : None (the inner block's rate) or that same rate [Hz]
    c : a continuous ``control.TransferFunction`` ``C(s)`` [Nm/rad] overriding
        ``order``/``tau`` (at most one excess zero)
    q : a designed continuous Q-filter, converted to ``C``; exclusive with ``c``
    method : discretisation of ``C_0`` (``"tustin"``, ``"zoh"``, ``"matched"``, ...)
    passivity_epsilon : ``eps`` of the passivity term ``tau_k`` (eqs. 6-8) [rad/s];
        0 disables it (``tau_k = 0``, the paper's practical choice)

    Logged signals: ``theta_n``, ``dtheta_n``, ``e_n`` (= theta_n - theta), ``tau_a``,
    ``tau_c``, ``tau_k``, then the inner block's, prefixed by its kind.

    References
    ----------
    M. J. Kim and W. K. Chung, IROS 2014, Fig. 3, eqs. (5)-(17), Remarks 1-3.

    Examples
    --------
    >>> from flexjoint.sim.blocks import MotorPD
    >>> dob = MotorDOB(inner=MotorPD(Kc=50.0, Kd=5.0, rate_hz=500.0), Bn=2.3, Dn=0.01, order="3-2")
    >>> dob.rate_hz
    500.0
    """

    kind: ClassVar[str] = "motor_dob"
    nested_fields: ClassVar[tuple] = ("inner",)
    inner: BlockSpec | None = None
    Bn: Any = None
    Dn: Any = 0.0
    order: KimOrder = "3-2"
    tau: float = 0.01
    feedback: Feedback = "estimated"
    rate_hz: float = None  # type: ignore[assignment]  # None: the wrapped block's rate
    c: Any = field(default=None, metadata=OBJECT)
    q: Any = field(default=None, metadata=OBJECT)
    method: CMethod = "tustin"
    passivity_epsilon: float = 0.0
    name: str = field(default="motor_dob", metadata=OBJECT)

    def __post_init__(self):
        nm = self.name
        inherit_rate(self, self.inner)
        if self.order in ("1st", 1):
            object.__setattr__(self, "order", "1")
        self._check_fields()
        if self.Bn is None:
            raise ParameterError(f"{nm}.Bn", None, "a positive nominal inertia [kg m^2]")
        check_gain_signs(f"{nm}.Bn", self.Bn, "kg m^2", positive=True)
        check_gain_signs(f"{nm}.Dn", self.Dn, "Nm s/rad")
        check_nonnegative(f"{nm}.passivity_epsilon", self.passivity_epsilon, "rad/s")
        if self.c is not None and self.q is not None:
            raise ParameterError(
                f"{nm}.q", _tfstr(self.q), "None when c is given (give one of c, q)"
            )
        if self.c is None and self.q is None:
            object.__setattr__(
                self, "tau", check_tau_above_period(f"{nm}.tau", self.tau, 1.0 / self.rate_hz)
            )
        Bn = np.atleast_1d(np.asarray(self.Bn, float))
        Dn = np.atleast_1d(np.asarray(self.Dn, float))
        m = max(Bn.size, Dn.size)
        if Bn.size not in (1, m) or Dn.size not in (1, m):
            raise ParameterError(f"{nm}.Dn", self.Dn, f"a scalar or {m} values (as Bn)")
        self._designs()  # refuse a bad design now (cached: lower() reuses it)

    def _designs(self) -> tuple:
        """``(c1, C0(z), SS)`` per designed joint (one per value of Bn/Dn), from the
        design cache (:func:`_motor_dob_design`, keyed by the design's inputs)."""
        Bn = np.atleast_1d(np.asarray(self.Bn, float))
        Dn = np.atleast_1d(np.asarray(self.Dn, float))
        m = max(Bn.size, Dn.size)
        Bn, Dn = np.broadcast_to(Bn, (m,)), np.broadcast_to(Dn, (m,))
        nm = self.name
        key = (
            nm,
            self.order,
            self.tau,
            self.method,
            float(self.rate_hz),
            _content_key(self.c, f"{nm}.c"),
            _content_key(self.q, f"{nm}.q"),
        )
        return tuple(
            _motor_dob_design(_DesignKey(self, (*key, b, d), b, d))
            for b, d in zip(map(float, Bn), map(float, Dn))
        )

    # one joint: (c1, C0(z) filter arguments)
    def _design_joint(self, Bn: float, Dn: float):
        from flexjoint.design.dob import discretize_motor_dob
        from flexjoint.design.qfilter import (
            c_from_q,
            kim_inner_controller,
            kim_nominal_plant,
            q_from_c,
        )

        nm = self.name
        Ts = 1.0 / self.rate_hz
        Pn = kim_nominal_plant(Bn, Dn)
        try:
            if self.c is not None:
                C = self.c
                _, _, dt = _coeffs(C, f"{nm}.c")
                if dt:
                    raise ParameterError(f"{nm}.c", _tfstr(C), "a continuous-time C(s)")
            elif self.q is not None:
                nq, dq, dt = _coeffs(self.q, f"{nm}.q")
                if dt:
                    raise ParameterError(f"{nm}.q", _tfstr(self.q), "a continuous-time Q(s)")
                if len(nq) > len(dq):
                    raise ParameterError(f"{nm}.q", _tfstr(self.q), "a proper Q(s)")
                C = c_from_q(self.q, Pn)
            else:
                C = kim_inner_controller(self.order, self.tau, Bn, Dn)
        except ParameterError as e:
            if e.name.startswith(nm + "."):
                raise
            raise _reraise(nm, e) from None
        src = "c" if self.c is not None else ("q" if self.q is not None else "order")
        c1, C0z = discretize_motor_dob(C, Ts, self.method, name=f"{nm}.{src}")
        # the equivalent Q = Pn C / (1 + Pn C) must be stable
        Qe = q_from_c(C, Pn)
        _, dQ, _ = _coeffs(Qe, f"{nm}.{src}")
        poles = np.roots(dQ) if len(dQ) > 1 else np.zeros(0)
        if np.any(poles.real >= -1e-12):
            raise ParameterError(
                f"{nm}.{src}",
                f"Q = Pn C/(1 + Pn C) with poles {np.round(poles, 6).tolist()}",
                "a C(s) whose equivalent Q-filter is stable",
            )
        return float(c1), C0z

    def inner_controllers(self):
        """Per designed joint: ``(c1, C0(z))`` with ``tau_a = C0(z) e_n + c1 de_n``."""
        return tuple((c1, cz) for c1, cz, _ in self._designs())

    def lower(self, robot) -> MotorDOBLowered:
        """The kernel's numbers of this block on ``robot`` (per joint), which both
        :meth:`build` and the C generator use."""
        from flexjoint.design._poly import tf_repr

        n = robot.n
        nm = self.name
        Bn = gains(f"{nm}.Bn", self.Bn, n, "kg m^2", allow_zero=False)
        Dn = gains(f"{nm}.Dn", self.Dn, n, "Nm s/rad")
        design = self._designs()
        design = design if len(design) == n else design * n
        if len(design) != n:
            raise ParameterError(f"{nm}.Bn", self.Bn, f"a scalar or {n} values (one per joint)")
        return MotorDOBLowered(
            Bn=tuple(float(b) for b in Bn),
            Dn=tuple(float(d) for d in Dn),
            c1=tuple(float(c) for c, _, _ in design),
            eps=(float(self.passivity_epsilon),) * n,
            C0=tuple(ss for _, _, ss in design),
            estimated=self.feedback == "estimated",
            C0_z=tuple(str(tf_repr(cz)) for _, cz, _ in design),
        )

    def build(self, robot):
        from flexjoint import _core

        low = self.lower(robot)
        assert self.inner is not None  # inherit_rate (__post_init__) refused anything else
        return _core.MotorDOB(
            self.inner.build(robot),
            np.array(low.Bn),
            np.array(low.Dn),
            [ss.core() for ss in low.C0],
            np.array(low.c1),
            low.estimated,
            np.array(low.eps),
        )


# ---------------------------------------------------------------------------- ClassicDOB
@functools.lru_cache(maxsize=256)
def _classic_dob_design(key: _DesignKey) -> tuple:
    """A ClassicDOB's filters (cached by the design's inputs)."""
    return key.spec._design_filters()


@functools.lru_cache(maxsize=256)
def _classic_dob_sections(key: _DesignKey) -> tuple:
    """A ClassicDOB's filters as second-order sections (cached by the design's inputs)."""
    nm = key.spec.name
    pq, qz = key.spec._design()[:2]
    return sections(pq, f"{nm}.pn_inv_q_z"), sections(qz, f"{nm}.q_z")


def sections(sysd: Any, name: str) -> tuple:
    """The second-order sections of the discrete filter ``sysd`` as the kernel
    ``cpp/kernels/fj_sos.h`` runs them: rows ``(b0, b1, b2, a1, a2)`` of
    ``(b0 + b1 d^-1 + b2 d^-2) / (1 + a1 d^-1 + a2 d^-2)`` in the delta operator
    ``d = z - 1``.  The sections are :func:`flexjoint.design.realization.to_sos`'s (scipy's
    pairing; the delay of a strictly proper filter kept), each rewritten in ``d``
    (``z = d + 1``), and the cascade is checked against the impulse response of ``sysd``
    (to 1e-6 of its peak)."""
    import scipy.signal as sig

    from flexjoint.design.realization import to_sos

    num, den, _ = _coeffs(sysd, name)
    num, den = np.asarray(num, float) / den[0], np.asarray(den, float) / den[0]
    rows = tuple(
        (b0, 2.0 * b0 + b1, b0 + b1 + b2, 2.0 + a1, 1.0 + a1 + a2)
        for b0, b1, b2, _, a1, a2 in (map(float, r) for r in np.atleast_2d(to_sos(sysd)))
    )
    impulse = np.zeros(256)
    impulse[0] = 1.0
    want = sig.lfilter(np.concatenate([np.zeros(len(den) - len(num)), num]), den, impulse)
    got = delta_cascade(rows, impulse)
    # a wrong pairing or a lost delay is an O(1) error; the realisations of a filter with
    # coinciding poles (binomial Q62) differ by ~1e-8 of the peak in double: rounding only
    if np.max(np.abs(got - want)) > 1e-6 * max(1e-300, float(np.max(np.abs(want)))):
        raise ParameterError(name, _tfstr(sysd), "a filter its second-order sections reproduce")
    return rows


def delta_cascade(rows: Any, x: Any) -> np.ndarray:
    """The output of the cascade of delta-form sections ``rows`` (see :func:`sections`)
    for the input sequence ``x`` from rest, in the kernel's order of operations."""
    s = np.zeros((len(rows), 2))
    out = np.empty(len(x))
    for k, u in enumerate(np.asarray(x, float)):
        v = float(u)
        for i, (b0, b1, b2, a1, a2) in enumerate(rows):
            y = b0 * v + s[i, 0]
            s[i, 0] = s[i, 0] + (b1 * v - a1 * y + s[i, 1])
            s[i, 1] = s[i, 1] + (b2 * v - a2 * y)
            v = y
        out[k] = v
    return out


@dataclass(frozen=True, kw_only=True)
class ClassicDOB(BlockSpec):
    r"""Classic DOB on a rigid plant (Lee & Jung, Fig. 7) around any outer controller.

    At tick ``k``, with ``v[k]`` the outer controller's torque and ``y[k]`` the measured
    position,

    .. math::

        \hat d[k] = (P_n^{-1}Q)(z)\,y[k] - Q(z)\,u[k],\qquad u[k] = v[k] - \hat d[k].

    The loop through the direct feedthrough ``D_q`` of ``Q(z)`` is solved exactly,
    ``u[k] = (v[k] - (P_n^{-1}Q)(z) y[k] + C_q x_q[k]) / (1 - D_q)``: no extra delay.
    With the default ZOH discretisation ``Q(z)`` is strictly proper (``D_q = 0``), so
    ``Q(z) u`` uses ``u[k-1], u[k-2], ...`` only.

    Parameters
    ----------
    outer : the outer controller (e.g. ``MotorPD`` as a position PD)
    Pn : continuous nominal plant ``P_n(s)`` (torque to ``y``), e.g. ``0.095/(s^2 - 5.57)``
    Q : continuous Q-filter, ``Q(0) = 1``, ``rel.deg(Q) >= rel.deg(P_n)``: a
        ``control.TransferFunction``, a ``{num, den}`` table or a Q-filter name
        (``"Q31"``, with ``tau``)
    rate_hz : None (the outer block's rate) or that same rate [Hz]
    method : discretisation (``"zoh"``, ``"tustin"``, ``"matched"``, ``"exact"``, ...),
        see :func:`flexjoint.design.dob.discretize_dob`
    pn_inv_q_z, q_z : discrete filters (``dt`` = the block period) given directly instead
        of ``Pn`` and ``Q``
    output : ``"q"`` (link encoder, default) or ``"theta"`` (motor encoder) as ``y``
    realization : how the filters run: ``"ss"`` (default) the balanced state space, or
        ``"sos"`` cascades of second-order sections (the same transfer functions; in
        single precision a high-order filter with coinciding poles, a binomial ``Q62``,
        stays accurate only in this form, see docs/export.md)

    The rigid plant is simulated as a flexible-joint robot with a very stiff, damped
    drive and a small motor inertia (e.g. ``Drive(B=0.01, K=1e6, D=...)``), and ``y``
    is the link angle.  Logged: ``d_hat``, ``v``, ``y``, then the outer block's signals.

    References
    ----------
    S. Lee and S. Jung, one-wheel robot DOB, eqs. (13)-(23), Fig. 7.
    """

    kind: ClassVar[str] = "classic_dob"
    nested_fields: ClassVar[tuple] = ("outer",)
    outer: BlockSpec | None = None
    Pn: Any = None
    Q: Any = None
    tau: float | None = None
    rate_hz: float = None  # type: ignore[assignment]  # None: the wrapped block's rate
    method: DobMethod = "zoh"
    pn_inv_q_z: Any = field(default=None, metadata=OBJECT)
    q_z: Any = field(default=None, metadata=OBJECT)
    output: Output = "q"
    realization: Realization = "ss"
    name: str = field(default="classic_dob", metadata=OBJECT)

    def __post_init__(self):
        inherit_rate(self, self.outer, "outer")
        self._check_fields()
        self._design()  # refuse a bad design now (cached: lower() reuses it)
        if self.realization == "sos":
            self._sections()

    def _design(self) -> tuple:
        """``(P_n^{-1}Q (z), Q(z), continuous Q, SS of P_n^{-1}Q, SS of Q)`` from the
        design cache (:func:`_classic_dob_design`, keyed by the design's inputs)."""
        return _classic_dob_design(_DesignKey(self, self._key()))

    def _sections(self) -> tuple:
        """``(sections of P_n^{-1}Q (z), sections of Q(z))`` from the design cache
        (:func:`_classic_dob_sections`, keyed by the design's inputs)."""
        return _classic_dob_sections(_DesignKey(self, self._key()))

    def _key(self) -> tuple:
        """The design's inputs as a content key."""
        nm = self.name
        return (
            nm,
            self.method,
            float(self.rate_hz),
            self.tau,
            _content_key(self.Pn, f"{nm}.Pn"),
            _content_key(self.Q, f"{nm}.Q"),
            _content_key(self.pn_inv_q_z, f"{nm}.pn_inv_q_z"),
            _content_key(self.q_z, f"{nm}.q_z"),
        )

    def _design_filters(self) -> tuple:
        """The design itself (run once per distinct input, by the cache)."""
        nm = self.name
        Ts = 1.0 / self.rate_hz
        Pn, Q = self._continuous(Ts)
        direct = self.pn_inv_q_z is not None or self.q_z is not None
        if direct:
            if self.Pn is not None or self.Q is not None:
                raise ParameterError(f"{nm}.Pn", self.Pn, "None when pn_inv_q_z and q_z are given")
            if self.tau is not None:
                raise ParameterError(
                    f"{nm}.tau", self.tau, "None when pn_inv_q_z and q_z are given"
                )
            if self.pn_inv_q_z is None or self.q_z is None:
                missing = "pn_inv_q_z" if self.pn_inv_q_z is None else "q_z"
                raise ParameterError(f"{nm}.{missing}", None, "a discrete TF (give both)")
            for fname in ("pn_inv_q_z", "q_z"):
                _, _, dt = _coeffs(getattr(self, fname), f"{nm}.{fname}")
                if dt is True:
                    raise ParameterError(
                        f"{nm}.{fname}",
                        "dt = True (sample period unspecified)",
                        f"a discrete filter whose sample period is given "
                        f"and equals the block period {Ts:g} s",
                    )
                if not dt or abs(dt - Ts) > 1e-9 * Ts:
                    raise ParameterError(
                        f"{nm}.{fname}",
                        f"dt = {dt}",
                        f"a discrete filter with dt = the block period {Ts:g} s",
                    )
            pq, qz = self.pn_inv_q_z, self.q_z
        else:
            for fname, sys in (("Pn", Pn), ("Q", Q)):
                if sys is None:
                    raise ParameterError(
                        f"{nm}.{fname}", None, "a continuous control.TransferFunction"
                    )
                _, _, dt = _coeffs(sys, f"{nm}.{fname}")
                if dt:
                    raise ParameterError(f"{nm}.{fname}", _tfstr(sys), "a continuous-time system")
            from flexjoint.design.dob import discretize_dob

            try:
                d = discretize_dob(Pn, Q, Ts, self.method)
            except ParameterError as e:
                raise _reraise(nm, e) from None
            pq, qz = d.pn_inv_q, d.q
        # check both (proper, stable, well-posed loop)
        _ss_filter(pq, f"{nm}.pn_inv_q_z", allow_integrators=False)
        _ss_filter(qz, f"{nm}.q_z", allow_integrators=False)
        Dq = _feedthrough(qz)
        if abs(1.0 - Dq) < 1e-9:
            raise ParameterError(f"{nm}.q_z", _tfstr(qz), "a Q(z) with direct feedthrough D != 1")
        return pq, qz, Q, SS.of(pq, f"{nm}.pn_inv_q_z"), SS.of(qz, f"{nm}.q_z")

    def _continuous(self, Ts: float):
        """``(Pn, Q)`` as continuous systems: each from a ``{num, den}`` table, ``Q``
        also from a Q-filter name (``"Q31"``, ``"binomial:3,1"`` ...) and ``tau``."""
        nm = self.name
        Pn, Q = self.Pn, self.Q
        if isinstance(Pn, Mapping):
            Pn = _tf_from_table(f"{nm}.Pn", Pn)
        if isinstance(Q, Mapping):
            Q = _tf_from_table(f"{nm}.Q", Q)
        if isinstance(Q, str):
            from flexjoint.design import q_from_spec

            tau = check_tau_above_period(f"{nm}.tau", self.tau, Ts)
            try:
                Q = q_from_spec(Q, tau)
            except ParameterError as e:
                raise ParameterError(f"{nm}.Q", self.Q, e.expected) from None
        elif self.tau is not None:
            raise ParameterError(
                f"{nm}.tau", self.tau, 'None unless Q is a Q-filter name such as "Q31"'
            )
        return Pn, Q

    def _table_value(self, key: str, value: Any) -> Any:
        """``Pn`` and ``Q`` given as continuous transfer functions become their
        ``{num, den}`` tables (coefficients, highest power first)."""
        if key in ("Pn", "Q") and not isinstance(value, (str, Mapping)):
            num, den, dt = _coeffs(value, f"{self.name}.{key}")
            if dt:
                raise ParameterError(f"{self.name}.{key}", _tfstr(value), "a continuous system")
            return {"num": [float(x) for x in num], "den": [float(x) for x in den]}
        return super()._table_value(key, value)

    @property
    def q_filter(self):
        """The continuous Q-filter (None when the discrete filters were given)."""
        return self._design()[2]

    @property
    def filters(self):
        """``(P_n^{-1}Q (z), Q(z))`` as run by the block."""
        return self._design()[:2]

    def lower(self, robot) -> ClassicDOBLowered:
        """The kernel's numbers of this block on ``robot`` (the same filters for every
        joint), which both :meth:`build` and the C generator use."""
        n = robot.n
        link = self.output == "q"
        if self.realization == "sos":
            s1, s2 = self._sections()
            return ClassicDOBLowered(pnq=(s1,) * n, q=(s2,) * n, link=link, realization="sos")
        f1, f2 = self._design()[3:]
        return ClassicDOBLowered(pnq=(f1,) * n, q=(f2,) * n, link=link)

    def build(self, robot):
        from flexjoint import _core

        low = self.lower(robot)
        assert self.outer is not None  # inherit_rate (__post_init__) refused anything else
        if low.realization == "sos":
            return _core.ClassicDOB.sections(
                self.outer.build(robot),
                [[c for row in f for c in row] for f in low.pnq],
                [[c for row in f for c in row] for f in low.q],
                low.link,
            )
        return _core.ClassicDOB(
            self.outer.build(robot),
            [f.core() for f in low.pnq],
            [f.core() for f in low.q],
            low.link,
        )


def check_tau_above_period(name: str, tau: Any, Ts: float) -> float:
    """A Q-filter time constant [s] above the sampling period ``Ts`` (Lee & Jung's lower
    bound: a faster Q-filter cannot be realised at that rate)."""
    from flexjoint.errors import check_positive

    if tau is None:
        raise ParameterError(name, None, "a Q-filter time constant [s]")
    tau = check_positive(name, tau, "s")
    if tau <= Ts:
        raise ParameterError(
            name,
            tau,
            f"a time constant above the sampling period {Ts:g} s (Lee & Jung's lower bound)",
        )
    return tau


def _tf_from_table(name: str, table: Mapping):
    """``{num = [...], den = [...]}`` (coefficients, highest power first) -> tf."""
    import control

    keys = set(table)
    if keys != {"num", "den"}:
        raise ParameterError(
            name,
            dict(table),
            "a table {num = [...], den = [...]} of coefficients, highest power first",
        )
    out = []
    for k in ("num", "den"):
        v = table[k]
        if (
            not isinstance(v, (list, tuple))
            or not v
            or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in v)
            or not np.all(np.isfinite(np.asarray(v, float)))
        ):
            raise ParameterError(f"{name}.{k}", v, "a non-empty list of finite coefficients")
        out.append([float(x) for x in v])
    if not any(out[1]):
        raise ParameterError(f"{name}.den", table["den"], "a non-zero denominator")
    return control.tf(out[0], out[1])


def _feedthrough(sysd) -> float:
    num, den, _ = _coeffs(sysd, "Q(z)")
    return float(num[0] / den[0]) if len(num) == len(den) else 0.0
