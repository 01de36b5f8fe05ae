"""A simulated rig: run an excitation on a flexjoint robot and log what a real rig logs.

:func:`run_rig` simulates the experiment with :func:`flexjoint.simulate` and the
robot's :class:`~flexjoint.models.Sensors` (encoder quantisation, noise, a delay of
``sensor_delay`` samples) and records, at every controller tick, the command ``u`` and
the measurements the controller saw at that tick (quantised, noisy, delayed): exactly
the columns a drive's data logger writes.  The true parameters are kept in
``data.meta["truth"]``, so estimators can be checked against them.

Examples
--------
>>> from flexjoint.models import Drive, Friction, FlexibleJointRobot, InertiaLinks
>>> from flexjoint.identify.signals import multisine
>>> robot = FlexibleJointRobot(InertiaLinks((1.0,)), Drive(B=2.3, K=2e4, D=18.9),
...                            Friction.viscous(0.01))
>>> exc = multisine(0.5, 20.0, 5.0, 2.0, 1, 1e-3)
>>> d = run_rig(robot, exc)
>>> len(d), sorted(d.columns())
(2000, ['q', 'r', 't', 'tau_s', 'theta', 'u'])
"""

from __future__ import annotations

import dataclasses
import math
import typing
from collections.abc import Sequence
from typing import Any

import numpy as np

from flexjoint.errors import ParameterError
from flexjoint.models.drive import Drive
from flexjoint.models.friction import Friction
from flexjoint.models.robots import FlexibleJointRobot
from flexjoint.models.sensors import Sensors
from flexjoint.sim.blocks import BlockSpec, OpenLoop, PythonController

from .data import MeasuredData
from .signals import Excitation

__all__ = ["run_rig", "truth_of", "encoder_sensors"]


def encoder_sensors(
    counts_per_rev: int = 2**17,
    tau_noise: float = 0.01,
    gear_ratio: float = 1.0,
    link_encoder: bool = True,
) -> Sensors:
    """The sensors of a typical rig: a motor encoder of ``counts_per_rev`` counts a motor
    revolution behind a gear of ``gear_ratio`` (a link-side quantum of
    ``2 pi / (counts N)``), a link encoder of ``counts_per_rev`` counts a link
    revolution, a JTS with ``tau_noise`` Nm of white noise, velocities as backward
    differences."""
    res = 2.0 * math.pi / counts_per_rev
    return Sensors(
        theta_resolution=res / gear_ratio,
        q_resolution=res if link_encoder else 0.0,
        tau_noise=tau_noise,
        exact_velocity=False,
    )


def truth_of(robot: FlexibleJointRobot) -> dict[str, Any]:
    """The true parameters of joint 0 under the toolkit's names."""
    d = typing.cast("Sequence[Drive]", robot.drives)[0]
    f = typing.cast("Sequence[Friction]", robot.friction)[0]
    out: dict[str, Any] = {"B": d.B, "K": d.K, "D": d.D}
    out.update({k: getattr(f, k) for k in ("f_c", "f_s", "v_s", "f_v", "f_l", "sigma0", "sigma1")})
    out["friction_kind"] = f.kind
    links = robot.links
    J = getattr(links, "J", None)
    if J is not None:
        out["J"] = float(np.atleast_1d(J)[0])
    for k in ("inertia", "mgl"):
        if hasattr(links, k):
            out[k] = float(getattr(links, k))
    return out


def run_rig(
    robot: FlexibleJointRobot,
    excitation: Excitation,
    controller: BlockSpec | None = None,
    sensors: Sensors | None = None,
    sensor_delay: int = 1,
    seed: int = 0,
    h: float = 1e-4,
    external_torque_link: Any = None,
    raise_on_divergence: bool = True,
) -> MeasuredData:
    """Run ``excitation`` on joint 0 of ``robot`` and return the rig's log.

    Parameters
    ----------
    robot : a one-joint FlexibleJointRobot
    excitation : a torque (``feedforward``) or position set-point (``reference``)
    controller : a block description ticking at the excitation's rate (e.g. a
        stabilising :class:`~flexjoint.sim.MotorPD`); default open loop.  A
        ``reference`` excitation needs a position controller.
    sensors : default :func:`encoder_sensors`
    sensor_delay : measurement delay [samples]
    seed : sensor-noise seed
    h : physics step [s]; the controller period must be a multiple
    external_torque_link : a load on the link (a flexjoint Signal)

    Returns
    -------
    MeasuredData with ``t, u, theta, q, tau_s`` and, for a torque excitation, ``r``;
    ``meta["truth"]`` holds :func:`truth_of` and the sensors.
    """
    from flexjoint.sim.simulate import simulate

    if not isinstance(robot, FlexibleJointRobot) or robot.n != 1:
        raise ParameterError("robot", robot, "a one-joint FlexibleJointRobot")
    if not isinstance(excitation, Excitation):
        raise ParameterError("excitation", excitation, "an identify Excitation")
    rate = 1.0 / excitation.Ts
    if excitation.channel == "reference" and controller is None:
        raise ParameterError(
            "controller", None, "a position controller (e.g. MotorPD) for a reference excitation"
        )
    ctrl = controller if controller is not None else OpenLoop(rate_hz=rate)
    if abs(ctrl.rate_hz - rate) > 1e-9 * rate:
        raise ParameterError(
            "controller.rate_hz", ctrl.rate_hz, f"the excitation's rate {rate:g} Hz"
        )
    sens = sensors if sensors is not None else encoder_sensors()
    rows: list[tuple[float, float, float]] = []

    def log(bus: Any) -> None:
        rows.append((float(bus.theta[0]), float(bus.q[0]), float(bus.tau_s[0])))

    steps = int(round(excitation.Ts / h))
    duration = (len(excitation) - 1) * excitation.Ts
    kw: dict[str, Any] = {}
    if excitation.channel == "feedforward":
        kw["feedforward"] = excitation.signal()
    else:
        kw["reference"] = excitation.signal()
        kw["q0"] = float(excitation.y[0])
    res = simulate(
        robot,
        [PythonController(fn=log, rate_hz=rate), ctrl],
        duration,
        h=h,
        sensors=sens,
        sensor_delay=sensor_delay,
        seed=seed,
        log_every=steps,
        external_torque_link=external_torque_link,
        raise_on_divergence=raise_on_divergence,
        **kw,
    )
    n = min(len(rows), len(res))
    m = np.asarray(rows[:n])
    truth = truth_of(robot)
    truth["sensors"] = dataclasses.asdict(sens)
    truth["sensor_delay"] = sensor_delay
    meta: dict[str, Any] = {
        "truth": truth,
        "excitation": excitation.kind,
        "segments": list(excitation.segments),
    }
    if res.diverged:
        meta["diverged"] = True
    return MeasuredData(
        t=res.t[:n].copy(),
        u=res.u[:n, 0].copy(),
        theta=m[:, 0].copy(),
        q=m[:, 1].copy(),
        tau_s=m[:, 2].copy(),
        r=excitation.y[:n].copy() if excitation.channel == "feedforward" else None,
        source=f"simulated rig ({excitation.kind})",
        units={},
        meta=meta,
    )
