"""Le-Tien & Albu-Schaeffer (DLR) cascaded control of elastic joint robots.

Blocks (run by the native engine; outer loop first)::

    CascadeOuter   (1 kHz)  tau_d = M(q) ddq_r + C(q,dq) dq_r + g(q) + K_q s         (eq. 14)
                            theta_d = q_d + K^-1 tau_d                              (eq. 15)
                            s = de_q + Lambda e_q, dq_r = dq_d + Lambda e_q, e_q = q_d - q
    CascadeInner   (3 kHz)  u = J ddtheta_d + tau_d + K_P e + K_D de + K_I int e
                                + K_T e_tau + K_S de_tau - tau_f_hat                 (eq. 10)
    MotorPID                u = tau_d + K_P e + K_I int e + K_D de - tau_f_hat      (controller 1)
    StateFeedback           u = tau_d + K_P e - K_D dtheta + K_T e_tau - K_S dtau_s - tau_f_hat
                                                                                   (controller 2)

``e = theta_d - theta``, ``e_tau = tau_d - tau_s``.  Friction compensation is a field of
the motor-level blocks: :class:`LuGreCompensation` (model based, the controller's own
parameters and bristle state) or :class:`FrictionObserver` (motor-side observer with a
nominal inertia).  ``tau_f_hat`` estimates the plant's friction torque (which opposes
``dtheta``), so ``-tau_f_hat`` is added to the command.  :class:`LetienController` is
the paper's comparison controllers 1..5 as one description whose blocks get designed
gains (:func:`letien_controller` is its shorthand).
See docs/controllers-letien.md for the reconstruction of the equations.
"""

from __future__ import annotations

import math
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar, Literal

import numpy as np

from flexjoint.errors import ParameterError, check_nonnegative, check_positive
from flexjoint.models.friction import Friction
from flexjoint.sim.blocks import (
    OBJECT,
    BlockSpec,
    ControllerSpec,
    Lowered,
    check_gain_signs,
    gains,
)

__all__ = [
    "LuGreCompensation",
    "FrictionObserver",
    "CascadeOuter",
    "CascadeInner",
    "MotorPID",
    "StateFeedback",
    "LetienController",
    "letien_controller",
    "pid_gains",
    "DERIVATIVES",
    "LUGRE_LEVELS",
]


# ---- friction compensation ----------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class LuGreCompensation:
    """Model-based LuGre friction compensation (Le-Tien eq. 4-5).

    The controller integrates its own bristle state from the measured ``dtheta`` and
    ``tau_s``: ``dz/dt = v - sigma0 |v| z / g(v, tau_s)``, ``tau_f_hat = -(sigma0 z +
    sigma1 dz/dt + f_v v)``.

    Parameters
    ----------
    friction : a Friction (all joints), n of them, or None for the robot's own model
        (exact compensation); use e.g. ``Friction.letien(1)`` with a scaled ``f_c`` for
        a coarse model.
    """

    friction: Any = None

    def __post_init__(self):
        f = self.friction
        if f is None:
            return
        items = (
            (f,) if isinstance(f, Friction) else tuple(f) if isinstance(f, (list, tuple)) else None
        )
        if not items or not all(isinstance(x, Friction) for x in items):
            raise ParameterError("lugre_compensation.friction", f, "a Friction or a list of them")
        object.__setattr__(self, "friction", items)

    def models(self, robot) -> tuple:
        """The friction model compensated at each joint of ``robot``."""
        n = robot.n
        f = tuple(robot.friction if self.friction is None else self.friction)
        if len(f) == 1 and n > 1:
            f = f * n
        if len(f) != n:
            raise ParameterError("lugre_compensation.friction", f"{len(f)} models", f"1 or {n}")
        return f

    def lower(self, robot) -> Lowered:
        """The compensation's numbers per joint of ``robot`` (the friction models'
        parameters; ``opts["kinds"]`` their kinds)."""
        f = self.models(robot)
        keys = ("f_v", "f_c", "f_s", "v_s", "f_l", "sigma0", "sigma1", "v_eps")
        return Lowered(
            "lugre",
            {k: tuple(float(getattr(x, k)) for x in f) for k in keys},
            {"kinds": tuple(x.kind for x in f)},
        )

    def build(self, robot):
        from flexjoint import _core

        return _core.LuGreCompensator([x.to_core() for x in self.models(robot)])


@dataclass(frozen=True, kw_only=True)
class FrictionObserver:
    """Motor-side friction observer (Le-Tien et al. 2010 [18]; the idea of Kim & Chung's
    motor-side DOB) with the nominal motor ``B_n theta'' + tau_s = u + tau_f``::

        r = L (B_n dtheta - I),  dI/dt = u - tau_s + r   =>   dr/dt = L (tau_f - r)

    Parameters
    ----------
    Bn : nominal motor inertia [kg m^2], scalar or per joint; None = the robot's ``B``
    bandwidth_hz : observer bandwidth ``L / (2 pi)`` [Hz]
    """

    Bn: Any = None
    bandwidth_hz: float = 20.0

    def __post_init__(self):
        object.__setattr__(
            self,
            "bandwidth_hz",
            check_positive("friction_observer.bandwidth_hz", self.bandwidth_hz, "Hz"),
        )

    def lower(self, robot, rate_hz: float) -> Lowered:
        """The observer's numbers per joint of ``robot`` at the block rate ``rate_hz``:
        ``Bn`` and ``L = 2 pi bandwidth_hz`` [rad/s]."""
        n = robot.n
        Bn = (
            np.array([d.B for d in robot.drives])
            if self.Bn is None
            else gains("friction_observer.Bn", self.Bn, n, "kg m^2", allow_zero=False)
        )
        L = 2 * math.pi * self.bandwidth_hz
        if L / rate_hz > 1.0:
            raise ParameterError(
                "friction_observer.bandwidth_hz",
                self.bandwidth_hz,
                f"a bandwidth below rate/(2 pi) = {rate_hz / (2 * math.pi):.4g} Hz",
            )
        return Lowered(
            "friction_observer",
            {"Bn": tuple(float(b) for b in Bn), "L": (float(L),) * n},
            {"bandwidth_hz": float(self.bandwidth_hz)},
        )

    def build(self, robot, rate_hz: float):
        from flexjoint import _core

        low = self.lower(robot, rate_hz)
        return _core.FrictionObserver(np.array(low.params["Bn"]), np.array(low.params["L"]))


def _build_friction(spec, robot, rate_hz, owner):
    if spec is None:
        return None
    if isinstance(spec, LuGreCompensation):
        return spec.build(robot)
    if isinstance(spec, FrictionObserver):
        return spec.build(robot, rate_hz)
    raise ParameterError(
        f"{owner}.friction", spec, "None, LuGreCompensation(...) or FrictionObserver(...)"
    )


def _check_friction_field(spec, owner):
    if spec is not None and not isinstance(spec, (LuGreCompensation, FrictionObserver)):
        raise ParameterError(
            f"{owner}.friction", spec, "None, LuGreCompensation(...) or FrictionObserver(...)"
        )


def _hold_ticks(rate_hz, outer_rate_hz, owner):
    if outer_rate_hz is None:
        return 1
    outer = check_positive(f"{owner}.outer_rate_hz", outer_rate_hz, "Hz")
    ratio = rate_hz / outer
    k = int(round(ratio))
    if k < 1 or abs(ratio - k) > 1e-9 * ratio:
        raise ParameterError(
            f"{owner}.rate_hz", rate_hz, f"an integer multiple of the outer rate {outer:g} Hz"
        )
    return k


def _robot_B_K(robot):
    return (np.array([d.B for d in robot.drives]), np.array([d.K for d in robot.drives]))


# ---- outer loop -------------------------------------------------------------------------

#: how the outer loop obtains the set-point derivatives (CascadeOuter.derivatives)
Derivatives = Literal["model", "difference"]
DERIVATIVES: tuple[str, ...] = typing.get_args(Derivatives)


@dataclass(frozen=True, kw_only=True)
class CascadeOuter(BlockSpec):
    """Outer computed-torque loop (Le-Tien eq. 14-15); writes ``tau_d``, ``theta_d`` and
    their derivatives on the bus.

    Parameters
    ----------
    Kq : link damping gain ``K_q`` [Nm s/rad] (> 0, scalar or per joint)
    Lambda : ``Lambda`` [1/s] of ``s = de_q + Lambda e_q`` (> 0); the link-side stiffness
        is ``K_q Lambda`` [Nm/rad]
    rate_hz : block rate [Hz] (DLR: 1 kHz)
    model : rigid-body model used by the controller (a ``flexjoint.models`` LinkModel);
        None = the robot's own links (exact model)
    derivatives : how ``dtau_d``, ``ddtau_d`` are obtained.  ``"model"`` (default): the
        exact time derivatives of (14) along the measured motion, with the link
        acceleration ``ddq = M^-1 (tau_s - C dq - g)`` and its rate from the model and the
        joint-torque sensor (central differences of the law over a predicted state, no
        sampled signal is differentiated); ``"difference"``: filtered backward differences
        of ``tau_d`` at the outer rate (lags; on the Panda near q2 = 0 the cascade then
        saturates, see docs/controllers-letien.md)
    diff_cutoff_hz : with ``derivatives="difference"``: low-pass cutoff [Hz] of the
        differentiator; 0 = plain backward differences
    link_from_torque : estimate ``q = theta - K^-1 tau_s`` (paper) instead of using the
        link encoder
    setpoint : set-point mode for controller 2: ``tau_d = g(q_d)``, zero derivatives
    """

    kind: ClassVar[str] = "cascade_outer"
    Kq: Any = 5.0
    Lambda: Any = 5.0
    rate_hz: float = 1000.0
    model: Any = field(default=None, metadata=OBJECT)
    diff_cutoff_hz: float = 200.0
    link_from_torque: bool = True
    setpoint: bool = False
    derivatives: Derivatives = "model"
    name: str = field(default="cascade_outer", metadata=OBJECT)

    def __post_init__(self):
        self._check_rate()
        check_gain_signs(f"{self.name}.Kq", self.Kq, "Nm s/rad", positive=True)
        check_gain_signs(f"{self.name}.Lambda", self.Lambda, "1/s", positive=True)
        object.__setattr__(
            self,
            "diff_cutoff_hz",
            check_nonnegative("cascade_outer.diff_cutoff_hz", self.diff_cutoff_hz, "Hz"),
        )
        if self.diff_cutoff_hz >= self.rate_hz / 2:
            raise ParameterError(
                "cascade_outer.diff_cutoff_hz",
                self.diff_cutoff_hz,
                f"a cutoff below the Nyquist frequency {self.rate_hz / 2:g} Hz",
            )
        from flexjoint.models.robots import LinkModel

        if self.model is not None and not isinstance(self.model, LinkModel):
            raise ParameterError("cascade_outer.model", self.model, "None or a flexjoint LinkModel")

    def build(self, robot):
        from flexjoint import _core

        n = robot.n
        model = robot.links if self.model is None else self.model
        if model.n != n:
            raise ParameterError("cascade_outer.model", f"{model.n} joints", f"{n} joints")
        _, K = _robot_B_K(robot)
        return _core.CascadeOuter(
            model.build(),
            K,
            gains("cascade_outer.Kq", self.Kq, n, "Nm s/rad", allow_zero=False),
            gains("cascade_outer.Lambda", self.Lambda, n, "1/s", allow_zero=False),
            float(self.diff_cutoff_hz),
            self.link_from_torque,
            self.setpoint,
            self.derivatives,
        )


# ---- motor-level blocks -------------------------------------------------------------------


class _MotorLevelBlock(BlockSpec):
    """What the motor-level blocks (:class:`CascadeInner`, :class:`MotorPID`) share: the
    sign checks of their gains (``_GAIN_UNITS``: field and unit), the held set-point of
    an outer block, a friction compensation, and :meth:`build`: the native block
    ``_core.<_NATIVE>`` takes the lowered gains and options as keywords (``_NATIVE_OPTS``
    renames the options the core spells otherwise), then the compensation."""

    _NATIVE: ClassVar[str]
    _GAIN_UNITS: ClassVar[tuple[tuple[str, str], ...]]
    #: the native constructor's keyword of each option of :meth:`lower` not spelled alike
    _NATIVE_OPTS: ClassVar[dict[str, str]] = {"hold": "hold_ticks", "ff": "torque_feedforward"}
    friction: Any
    outer_rate_hz: float | None

    def __post_init__(self):
        self._check_rate()
        _check_friction_field(self.friction, self.name)
        _hold_ticks(self.rate_hz, self.outer_rate_hz, self.name)
        for key, unit in self._GAIN_UNITS:
            check_gain_signs(f"{self.name}.{key}", getattr(self, key), unit)

    def lower(self, robot) -> Lowered:  # pragma: no cover - abstract
        raise NotImplementedError

    def build(self, robot):
        from flexjoint import _core

        low = self.lower(robot)
        native = getattr(_core, self._NATIVE)
        return native(
            **{k: np.array(v, dtype=float) for k, v in low.params.items()},
            **{self._NATIVE_OPTS.get(k, k): v for k, v in low.opts.items()},
            friction=_build_friction(self.friction, robot, self.rate_hz, self.name),
        )


@dataclass(frozen=True, kw_only=True)
class CascadeInner(_MotorLevelBlock):
    """Inner state feedback with position integrators (Le-Tien eq. 10)::

        u = J ddtheta_d + tau_d + K_P e + K_D de + K_I int(e) + K_T e_tau + K_S de_tau - tau_f_hat

    Parameters
    ----------
    KP [Nm/rad], KI [Nm/(rad s)], KD [Nm s/rad], KT [-], KS [s] : gains, scalar or per
        joint, positive (KI may be 0 with ``integrators=False``); design them with
        :func:`flexjoint.design.cascade_gains.design_cascade`
    rate_hz : block rate [Hz] (DLR: 3 kHz)
    integrators : include the ``K_I`` term (False: the cascade of [13], controller 3)
    friction : None, :class:`LuGreCompensation` or :class:`FrictionObserver`
    outer_rate_hz : rate of the outer block; enables the first-order extrapolation of its
        held set-point between outer ticks (``rate_hz`` must be an integer multiple)
    J : motor inertia of the feed-forward ``J ddtheta_d`` [kg m^2]; None = robot's ``B``
    """

    kind: ClassVar[str] = "cascade_inner"
    KP: Any = 1000.0
    KI: Any = 0.0
    KD: Any = 10.0
    KT: Any = 1.0
    KS: Any = 0.001
    rate_hz: float = 3000.0
    integrators: bool = True
    friction: Any = field(default=None, metadata=OBJECT)
    outer_rate_hz: float | None = None
    extrapolate: bool = True
    J: Any = None
    name: str = field(default="cascade_inner", metadata=OBJECT)
    _tracking = True
    _NATIVE = "CascadeInner"
    _GAIN_UNITS = (
        ("KP", "Nm/rad"),
        ("KI", "Nm/(rad s)"),
        ("KD", "Nm s/rad"),
        ("KT", "-"),
        ("KS", "s"),
    )

    def __post_init__(self):
        super().__post_init__()
        if self.J is not None:
            check_gain_signs(f"{self.name}.J", self.J, "kg m^2", positive=True)

    def lower(self, robot) -> Lowered:
        """The parameters of the kernel ``fj_cascade_inner`` per joint of ``robot`` (the
        period is the engine's); ``opts``: tracking, integrators, hold (inner ticks per
        outer tick), extrapolate."""
        n, nm = robot.n, self.name
        B, _ = _robot_B_K(robot)
        J = B if self.J is None else gains(f"{nm}.J", self.J, n, "kg m^2", allow_zero=False)
        KP = gains(f"{nm}.KP", self.KP, n, "Nm/rad", allow_zero=False)
        KD = gains(f"{nm}.KD", self.KD, n, "Nm s/rad", allow_zero=False)
        KT = gains(f"{nm}.KT", self.KT, n, "-")
        KS = gains(f"{nm}.KS", self.KS, n, "s")
        use_int = bool(self.integrators)
        KI = (
            gains(f"{nm}.KI", self.KI, n, "Nm/(rad s)", allow_zero=not use_int)
            if use_int
            else np.zeros(n)
        )
        params = {"J": J, "KP": KP, "KI": KI, "KD": KD, "KT": KT, "KS": KS}
        return Lowered(
            "fj_cascade_inner",
            {k: tuple(float(x) for x in v) for k, v in params.items()},
            {
                "tracking": bool(self._tracking),
                "integrators": use_int,
                "hold": _hold_ticks(self.rate_hz, self.outer_rate_hz, nm),
                "extrapolate": bool(self.extrapolate),
            },
        )


@dataclass(frozen=True, kw_only=True)
class StateFeedback(CascadeInner):
    """Set-point state feedback on motor position, joint torque and their derivatives
    (Albu-Schaeffer & Hirzinger [5]; Le-Tien controller 2)::

        u = tau_d + K_P e - K_D dtheta + K_T e_tau - K_S dtau_s - tau_f_hat

    with ``theta_d``, ``tau_d`` from a set-point outer block (``CascadeOuter(setpoint=True)``:
    ``tau_d = g(q_d)``) or ``theta_d = q_d``, ``tau_d = 0`` without one.  No integrators.
    """

    kind: ClassVar[str] = "state_feedback"
    integrators: bool = False
    name: str = field(default="state_feedback", metadata=OBJECT)
    _tracking = False

    def __post_init__(self):
        super().__post_init__()
        if self.integrators:
            raise ParameterError("state_feedback.integrators", True, "False (set-point controller)")


@dataclass(frozen=True, kw_only=True)
class MotorPID(_MotorLevelBlock):
    """PID on the motor position (Le-Tien controller 1)::

        u = tau_ff + K_P e + K_I int(e) + K_D de - tau_f_hat,  e = theta_d - theta

    ``theta_d`` from an outer block (then ``tau_ff = tau_d`` if ``torque_feedforward``),
    else ``theta_d = q_d``.  ``KP`` [Nm/rad], ``KI`` [Nm/(rad s)], ``KD`` [Nm s/rad].
    """

    kind: ClassVar[str] = "motor_pid"
    KP: Any = 1000.0
    KI: Any = 0.0
    KD: Any = 10.0
    rate_hz: float = 3000.0
    friction: Any = field(default=None, metadata=OBJECT)
    torque_feedforward: bool = True
    outer_rate_hz: float | None = None
    name: str = field(default="motor_pid", metadata=OBJECT)
    _NATIVE = "MotorPID"
    _GAIN_UNITS = (("KP", "Nm/rad"), ("KI", "Nm/(rad s)"), ("KD", "Nm s/rad"))

    def lower(self, robot) -> Lowered:
        """The parameters of the kernel ``fj_motor_pid`` per joint of ``robot`` (the
        period is the engine's); ``opts``: ff (torque feed-forward), hold."""
        n = robot.n
        params = {
            "KP": gains("motor_pid.KP", self.KP, n, "Nm/rad", allow_zero=False),
            "KI": gains("motor_pid.KI", self.KI, n, "Nm/(rad s)"),
            "KD": gains("motor_pid.KD", self.KD, n, "Nm s/rad"),
        }
        return Lowered(
            "fj_motor_pid",
            {k: tuple(float(x) for x in v) for k, v in params.items()},
            {
                "ff": bool(self.torque_feedforward),
                "hold": _hold_ticks(self.rate_hz, self.outer_rate_hz, self.name),
            },
        )


# ---- the paper's comparison controllers -----------------------------------------------------


def pid_gains(J, M, K, w: float | None = None, xi: float = 0.7, p: float | None = None):
    """Motor PID gains by pole placement on the rigid approximation ``(J + M) s^2``:
    ``(s + p)(s^2 + 2 xi w s + w^2)``; default ``w = 0.35 sqrt(K (1/J + 1/M))``,
    ``p = w / 10``.  Returns ``(KP, KI, KD)``."""
    J, M, K = (np.asarray(x, float) for x in (J, M, K))
    wn = 0.35 * np.sqrt(K * (1 / J + 1 / M)) if w is None else np.asarray(w, float)
    pr = wn / 10.0 if p is None else np.asarray(p, float)
    I = J + M
    return I * (wn**2 + 2 * xi * wn * pr), I * wn**2 * pr, I * (2 * xi * wn + pr)


def letien_controller(number: int, robot, **kw: Any) -> list:
    """Block list of Le-Tien & Albu-Schaeffer's comparison controller ``number`` (1..5)
    for ``robot``, outer block first: ``LetienController(number=number, **kw)
    .blocks(robot)``.  A shorthand with no parameters or checks of its own: the keywords
    and their rules are those of :class:`LetienController`, the one description of these
    controllers (errors are named ``letien.<field>``).

    Returns
    -------
    list of BlockSpec, outer block first
    """
    return LetienController(number=number, **kw).blocks(robot)


#: the friction levels a coarse LuGre model of LetienController may scale
LUGRE_LEVELS = ("f_c", "f_s", "f_v", "f_l", "sigma1")
_POLE_KEYS = ("p", "w1", "xi1", "w2", "xi2")


@dataclass(frozen=True, kw_only=True)
class LetienController(ControllerSpec):
    """Le-Tien & Albu-Schaeffer's comparison controller ``number`` (1..5) as one
    description; :meth:`blocks` designs its blocks for the robot it runs on.

    1. PID on the motor position + LuGre compensation (reference from the outer loop)
    2. set-point state feedback (motor position, joint torque, derivatives) + LuGre
    3. cascade without integrators + LuGre
    4. cascade with integrators (the paper's controller) + LuGre
    5. cascade with integrators + friction observer

    Scenario tables use the same keys (``kind = "letien"``); :func:`letien_controller`
    is a shorthand for ``LetienController(number=..., ...).blocks(robot)``.

    Parameters
    ----------
    number : 1..5
    inner_rate_hz, outer_rate_hz : rates [Hz]; the inner rate is an integer multiple of
        the outer rate
    friction_compensation : False drops the compensation (the paper's step experiment)
    lugre_scale, lugre_scale_params : a coarse LuGre model: the robot's friction with the
        levels ``lugre_scale_params`` (default every level: f_c, f_s, f_v, f_l, sigma1,
        as :meth:`Friction.scaled`) scaled by ``lugre_scale``
    friction_model : the Friction (or n of them) of the LuGre compensation instead
        (a Python object: not in scenario tables); None with no ``lugre_scale`` = the
        robot's own (exact)
    observer_bandwidth_hz : friction-observer bandwidth [Hz] (controller 5)
    Kq, Lambda, poles : outer-loop gains and inner-loop design poles
        (:func:`flexjoint.design.cascade_gains.design_cascade`); ``Kq = "auto"`` takes
        per joint ``Kq_margin`` times the smallest ``K_q`` passing the Lyapunov conditions
        (recommended on multi-DOF arms, e.g. the Panda of
        :func:`flexjoint.models.presets.panda_fjr`); ``poles`` is a table
        ``{p, w1, xi1, w2, xi2}`` of the closed-loop poles
        ``(s + p)(s^2 + 2 xi1 w1 s + w1^2)(s^2 + 2 xi2 w2 s + w2^2)`` for every joint, or
        a list of one per joint; None = the default pattern of each joint
    derivatives, diff_cutoff_hz : how the outer loop obtains ``dtau_d``, ``ddtau_d``
        (:class:`CascadeOuter`; default ``"model"``, the cutoff applies to ``"difference"``)
    checked : raise if the designed gains violate the Lyapunov conditions
    model : rigid-body model of the outer loop (a Python object; None = exact)

    >>> LetienController(number=4).kind
    'letien'
    """

    kind: ClassVar[str] = "letien"
    number: int | None = None
    inner_rate_hz: float = 3000.0
    outer_rate_hz: float = 1000.0
    friction_compensation: bool = True
    lugre_scale: float | None = None
    lugre_scale_params: tuple | None = None
    observer_bandwidth_hz: float = 20.0
    Kq: Any = 5.0
    Kq_margin: float = 1.5
    Lambda: Any = 5.0
    diff_cutoff_hz: float = 200.0
    derivatives: Derivatives = "model"
    poles: Any = None
    checked: bool = True
    friction_model: Any = field(default=None, metadata=OBJECT)
    model: Any = field(default=None, metadata=OBJECT)
    name: str = field(default="letien", metadata=OBJECT)

    def __post_init__(self):
        nm = self.name
        self._check_fields()
        n = self.number
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= 5:
            raise ParameterError(f"{nm}.number", n, "a controller number 1..5 (Le-Tien Sec. V)")
        outer = check_positive(f"{nm}.outer_rate_hz", self.outer_rate_hz, "Hz")
        inner = check_positive(f"{nm}.inner_rate_hz", self.inner_rate_hz, "Hz")
        if inner < outer:
            raise ParameterError(
                f"{nm}.inner_rate_hz",
                self.inner_rate_hz,
                f"an inner-loop rate >= the outer-loop rate {outer:g} Hz",
            )
        ratio = inner / outer
        if abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise ParameterError(
                f"{nm}.outer_rate_hz",
                self.outer_rate_hz,
                f"a rate dividing the inner-loop rate {inner:g} Hz",
            )
        check_positive(f"{nm}.observer_bandwidth_hz", self.observer_bandwidth_hz, "Hz")
        check_positive(f"{nm}.Kq_margin", self.Kq_margin, "-")
        check_nonnegative(f"{nm}.diff_cutoff_hz", self.diff_cutoff_hz, "Hz")
        if not (isinstance(self.Kq, str) and self.Kq == "auto"):
            if isinstance(self.Kq, str):
                raise ParameterError(
                    f"{nm}.Kq", self.Kq, '"auto", or a number or one per joint [Nm s/rad]'
                )
            check_gain_signs(f"{nm}.Kq", self.Kq, "Nm s/rad")
        check_gain_signs(f"{nm}.Lambda", self.Lambda, "1/s")
        if self.lugre_scale is not None:
            check_nonnegative(f"{nm}.lugre_scale", self.lugre_scale, "-")
            if self.friction_model is not None:
                raise ParameterError(
                    f"{nm}.lugre_scale", self.lugre_scale, "None when friction_model is given"
                )
        p = self.lugre_scale_params
        if p is not None:
            if (
                not isinstance(p, (list, tuple))
                or not p
                or len(set(p)) != len(p)
                or not all(isinstance(x, str) and x in LUGRE_LEVELS for x in p)
            ):
                raise ParameterError(
                    f"{nm}.lugre_scale_params",
                    p,
                    f"a list of distinct friction parameters from {list(LUGRE_LEVELS)}",
                )
            if self.lugre_scale is None:
                raise ParameterError(
                    f"{nm}.lugre_scale_params",
                    p,
                    "'lugre_scale' as well (the factor applied to these parameters)",
                )
        if self.poles is not None:
            each = isinstance(self.poles, (list, tuple))
            rows = list(self.poles) if each else [self.poles]
            what = f"a table with the keys {', '.join(_POLE_KEYS)}, or a list of one per joint"
            if not rows:
                raise ParameterError(f"{nm}.poles", self.poles, what)
            for i, row in enumerate(rows):
                at = f"{nm}.poles.{i}" if each else f"{nm}.poles"
                if not isinstance(row, Mapping) or set(row) != set(_POLE_KEYS):
                    raise ParameterError(at, row, what)
                for k in _POLE_KEYS:
                    check_positive(f"{at}.{k}", row[k], "rad/s" if k[0] != "x" else "-")

    def friction_for(self, robot):
        """The friction model of the LuGre compensation for ``robot``: ``friction_model``,
        or the robot's scaled by ``lugre_scale`` (None: the robot's own, exact)."""
        if self.friction_model is not None:
            return self.friction_model
        if self.lugre_scale is None or self.lugre_scale == 1.0:
            return None
        params = self.lugre_scale_params
        if params is None:
            return tuple(f.scaled(self.lugre_scale) for f in robot.friction)
        return tuple(
            replace(f, **{k: getattr(f, k) * self.lugre_scale for k in params})
            for f in robot.friction
        )

    def blocks(self, robot) -> list:
        """The blocks for ``robot``, outer block first, with the gains designed for it
        (:func:`flexjoint.design.cascade_gains.design_cascade`)."""
        try:
            return self._design_blocks(robot)
        except ParameterError as e:
            if e.name.startswith(self.name + "."):
                raise
            raise ParameterError(f"{self.name}.{e.name}", e.value, e.expected) from None

    def _design_blocks(self, robot) -> list:
        from flexjoint.design.cascade_gains import design_cascade

        def floats(row):
            return {k: float(v) for k, v in row.items()}

        p = self.poles
        poles = (
            None
            if p is None
            else [floats(r) for r in p]
            if isinstance(p, (list, tuple))
            else floats(p)
        )
        design = design_cascade(
            robot,
            Kq=self.Kq if isinstance(self.Kq, str) else np.asarray(self.Kq, float),
            Lambda=np.asarray(self.Lambda, float),
            poles=poles,
            checked=self.checked,
            Kq_margin=float(self.Kq_margin),
        )
        outer_rate, inner_rate = float(self.outer_rate_hz), float(self.inner_rate_hz)
        compensate = self.friction_compensation
        lugre = LuGreCompensation(friction=self.friction_for(robot)) if compensate else None
        outer = CascadeOuter(
            Kq=design.Kq,
            Lambda=design.Lambda,
            rate_hz=outer_rate,
            model=self.model,
            diff_cutoff_hz=float(self.diff_cutoff_hz),
            derivatives=self.derivatives,
        )
        common: dict[str, Any] = dict(rate_hz=inner_rate, outer_rate_hz=outer_rate)
        number = self.number
        if number == 1:
            B, K = _robot_B_K(robot)
            KP, KI, KD = pid_gains(B, design.M, K)
            return [outer, MotorPID(KP=KP, KI=KI, KD=KD, friction=lugre, **common)]
        if number == 2:
            sf = StateFeedback(
                KP=design.KP, KD=design.KD, KT=design.KT, KS=design.KS, friction=lugre, **common
            )
            return [replace(outer, setpoint=True), sf]
        g: dict[str, Any] = dict(
            KP=design.KP, KI=design.KI, KD=design.KD, KT=design.KT, KS=design.KS
        )
        if number == 3:
            return [outer, CascadeInner(**g, integrators=False, friction=lugre, **common)]
        if number == 4:
            return [outer, CascadeInner(**g, integrators=True, friction=lugre, **common)]
        bandwidth = float(self.observer_bandwidth_hz)
        obs = FrictionObserver(bandwidth_hz=bandwidth) if compensate else None
        return [outer, CascadeInner(**g, integrators=True, friction=obs, **common)]
