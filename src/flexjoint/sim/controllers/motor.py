"""Motor-side controllers of Kim & Chung (IROS 2014): PD with gravity compensation and
inertia reshaping, as block descriptions for :func:`flexjoint.simulate`.

The plain motor PD / impedance controller is :class:`flexjoint.sim.blocks.MotorPD`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from flexjoint.errors import ParameterError, check_positive
from flexjoint.sim.blocks import OBJECT, BlockSpec, Lowered, check_gain_signs, gains

__all__ = ["GravityCompPD", "InertiaReshaping", "inherit_rate", "check_gain_signs"]


def inherit_rate(spec: BlockSpec, inner: Any, inner_field: str = "inner") -> None:
    """Set a wrapper's ``rate_hz`` from its wrapped block (or check that they agree).

    A wrapper runs its wrapped block at its own tick, so both must have one rate: with
    ``rate_hz=None`` the wrapper takes the wrapped block's rate; a different explicit rate
    raises :class:`ParameterError`.
    """
    name = spec.name
    if not isinstance(inner, BlockSpec):
        raise ParameterError(
            f"{name}.{inner_field}", inner, "a flexjoint block description (e.g. MotorPD)"
        )
    if inner.rate_hz is None:  # a compiled controller whose library is not loaded
        raise ParameterError(
            f"{name}.{inner_field}.rate_hz",
            None,
            "the wrapped compiled controller's rate [Hz] written out (its library, which "
            "holds it, is loaded only to run it), or its allow_native=True",
        )
    inner_rate = float(inner.rate_hz)
    if spec.rate_hz is None:
        object.__setattr__(spec, "rate_hz", inner_rate)
    else:
        rate = check_positive(f"{name}.rate_hz", spec.rate_hz, "Hz")
        if abs(rate - inner_rate) > 1e-9 * max(rate, inner_rate):
            raise ParameterError(
                f"{name}.rate_hz",
                spec.rate_hz,
                f"None or the rate of the wrapped block ({inner_rate:g} Hz)",
            )
        object.__setattr__(spec, "rate_hz", rate)


@dataclass(frozen=True, kw_only=True)
class GravityCompPD(BlockSpec):
    r"""Motor PD with gravity compensation (Kim & Chung eq. 43).

    .. math::

        \tau_m = -K_C(\theta - \theta_d) - K_D\dot\theta + g(q_d),\qquad
        \theta_d = q_d + K^{-1} g(q_d)

    so that at rest ``tau_s = K (theta - q) = g(q_d)`` holds the link at ``q_d``.  The
    block also writes ``theta_d`` (and ``dtheta_d = dq_d``, ``tau_d = g(q_d)``) on the
    bus for blocks that run after it.

    Parameters
    ----------
    Kc : motor stiffness ``K_C`` [Nm/rad], >= 0, scalar or one per joint
    Kd : motor damping ``K_D`` [Nm s/rad], >= 0, scalar or one per joint
    rate_hz : block rate [Hz]
    model : flexjoint LinkModel used for ``g(q_d)``; default the robot's own links (a
        perfect model).  ``K`` is taken from the robot's drives.

    Logged signals: ``theta_d``, ``g_d`` (= g(q_d)), ``e_theta`` (= theta - theta_d).

    References
    ----------
    M. J. Kim and W. K. Chung, IROS 2014, eq. (43).
    """

    kind: ClassVar[str] = "gravity_comp_pd"
    Kc: Any = 50.0
    Kd: Any = 5.0
    rate_hz: float = 500.0
    model: Any = field(default=None, metadata=OBJECT)
    name: str = field(default="gravity_comp_pd", metadata=OBJECT)

    def __post_init__(self):
        self._check_rate()
        check_gain_signs(f"{self.name}.Kc", self.Kc, "Nm/rad")
        check_gain_signs(f"{self.name}.Kd", self.Kd, "Nm s/rad")
        if self.model is not None:
            from flexjoint.models.robots import LinkModel

            if not isinstance(self.model, LinkModel):
                raise ParameterError(
                    f"{self.name}.model",
                    self.model,
                    "None or a flexjoint LinkModel (e.g. PlanarArm2())",
                )

    def lower(self, robot) -> Lowered:
        """The parameters of the kernel ``fj_gravity_pd`` per joint of ``robot``; the link
        model whose gravity g(q_d) the block uses is ``opts["model"]``."""
        n = robot.n
        model = robot.links if self.model is None else self.model
        if model.n != n:
            raise ParameterError(
                f"{self.name}.model",
                f"{model.n} joints",
                f"a link model with {n} joints (the robot's)",
            )
        return Lowered(
            "fj_gravity_pd",
            {
                "Kc": tuple(map(float, gains(f"{self.name}.Kc", self.Kc, n, "Nm/rad"))),
                "Kd": tuple(map(float, gains(f"{self.name}.Kd", self.Kd, n, "Nm s/rad"))),
                "K": tuple(float(d.K) for d in robot.drives),
            },
            {"model": model},
        )

    def build(self, robot):
        from flexjoint import _core

        low = self.lower(robot)
        p = {k: np.array(v, dtype=float) for k, v in low.params.items()}
        return _core.GravityCompPD(p["Kc"], p["Kd"], p["K"], low.opts["model"].build())


@dataclass(frozen=True, kw_only=True)
class InertiaReshaping(BlockSpec):
    r"""Inertia reshaping around a motor-level controller (Kim & Chung eq. 42).

    .. math::

        \tau_m = r\,\tau_c + (1 - r)\,\tau_s,\qquad r = B / B_\theta

    With the motor model ``B theta'' + tau_s = tau_m + tau_f`` this gives
    ``B_theta theta'' + tau_s = tau_c + tau_f / r``: the wrapped controller sees a motor
    of inertia ``B_theta`` whose friction is divided by ``r`` (the paper uses ``r = 4``).

    Parameters
    ----------
    inner : the wrapped controller (produces ``tau_c``), e.g. ``MotorPD``
    B_theta : desired (reshaped) motor inertia [kg m^2], > 0, scalar or one per joint
    rate_hz : None (default: the inner block's rate) or that same rate [Hz]
    B : the motor inertia [kg m^2] used in ``r``; default the robot's ``drive.B``

    Logged signals: ``tau_c``, ``r``, then the inner block's, prefixed by its kind.

    References
    ----------
    Kim & Chung, IROS 2014, eq. (42) and sec. IV (r = 4).
    """

    kind: ClassVar[str] = "inertia_reshaping"
    nested_fields: ClassVar[tuple] = ("inner",)
    inner: BlockSpec | None = None
    B_theta: Any = None
    rate_hz: float = None  # type: ignore[assignment]  # None: the wrapped block's rate
    B: Any = None
    name: str = field(default="inertia_reshaping", metadata=OBJECT)

    def __post_init__(self):
        inherit_rate(self, self.inner)
        self._check_fields()
        if self.B_theta is None:
            raise ParameterError(f"{self.name}.B_theta", None, "a positive inertia [kg m^2]")
        check_gain_signs(f"{self.name}.B_theta", self.B_theta, "kg m^2", positive=True)
        if self.B is not None:
            check_gain_signs(f"{self.name}.B", self.B, "kg m^2", positive=True)

    def ratio(self, robot) -> np.ndarray:
        """``r = B / B_theta`` per joint."""
        n = robot.n
        Bt = gains(f"{self.name}.B_theta", self.B_theta, n, "kg m^2", allow_zero=False)
        B = (
            np.array([d.B for d in robot.drives], dtype=float)
            if self.B is None
            else gains(f"{self.name}.B", self.B, n, "kg m^2", allow_zero=False)
        )
        return B / Bt

    def lower(self, robot) -> Lowered:
        """The parameter of the kernel ``fj_inertia_reshaping`` per joint of ``robot``."""
        return Lowered("fj_inertia_reshaping", {"r": tuple(map(float, self.ratio(robot)))})

    def build(self, robot):
        from flexjoint import _core

        low = self.lower(robot)
        assert self.inner is not None  # inherit_rate (__post_init__) refused anything else
        return _core.InertiaReshaping(self.inner.build(robot), np.array(low.params["r"]))
