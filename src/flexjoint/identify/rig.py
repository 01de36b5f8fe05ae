"""A simulated rig: run an excitation on a flexjoint robot and log what a real rig logs.

:func:`run_rig` simulates the excitation with :func:`flexjoint.sim.simulate.simulate`
and the rig's :class:`~flexjoint.models.Sensors` (encoder quantisation, noise, a delay of
``sensor_delay`` samples) and records, at every controller tick, the command ``u`` and
the measurements the controller saw at that tick (quantised, noisy, delayed), from the
engine's sampled-bus log (``Experiment.log_sampled_bus``): exactly the columns a drive's
data logger writes.  The set-up (sensors, delay, seed, physics step, load, divergence
rule) is an :class:`~flexjoint.sim.experiment.Experiment` or a few keywords.  The true parameters are kept in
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
from flexjoint.sim.blocks import BlockSpec, OpenLoop
from flexjoint.sim.experiment import Experiment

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
    *,
    experiment: Experiment | None = None,
    **changes: Any,
) -> MeasuredData:
    """Run ``excitation`` on joint 0 of ``robot`` and return the rig's log.

    Parameters
    ----------
    robot : a one-joint FlexibleJointRobot
    excitation : a torque (``feedforward``) or position set-point (``reference``)
    controller : a block description ticking at the excitation's rate (e.g. a
        stabilising :class:`~flexjoint.sim.MotorPD`); default open loop.  A
        ``reference`` excitation needs a position controller.
    experiment : the rig's set-up as an :class:`~flexjoint.sim.experiment.Experiment`
        (sensors, sensor delay, seed, physics step h, integrator, loads, divergence
        rule; its ideal sensors when it has none).  Its duration and logging are the
        excitation's, and the excitation drives its channel (``feedforward``, or
        ``reference`` from ``q0`` = the first set-point).  Default: the rig's
        :func:`encoder_sensors`, a delay of 1 sample, seed 0, h = 1e-4 s.
    **changes : fields of the set-up to change (``sensors=``, ``seed=``, ``h=``,
        ``external_torque_link=``, ``integrator=``, ...; None keeps a field), checked as
        :meth:`Experiment.replace <flexjoint.sim.experiment.Experiment.replace>` checks
        them.  The fields the rig sets from the excitation are refused: ``duration``,
        ``log_every``, ``log_sampled_bus``, and ``feedforward``, or ``reference`` and ``q0``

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
    if experiment is None:
        experiment = Experiment(sensors=encoder_sensors(), sensor_delay=1)
    elif not isinstance(experiment, Experiment):
        raise ParameterError("experiment", experiment, "a flexjoint Experiment")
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
    run: dict[str, Any] = {"duration": (len(excitation) - 1) * excitation.Ts}
    if excitation.channel == "feedforward":
        run["feedforward"] = excitation.signal()
    else:
        run["reference"] = excitation.signal()
        run["q0"] = float(excitation.y[0])
    owned = [k for k in (*run, "log_every", "log_sampled_bus") if changes.get(k) is not None]
    if owned:
        raise ParameterError(
            owned[0], changes[owned[0]], "not given: the rig sets it from the excitation"
        )
    ex = experiment.updated(**changes)
    sens = ex.sensors_per_joint(1)[0]
    run["log_every"] = int(round(excitation.Ts / ex.h))
    run["log_sampled_bus"] = True
    res = simulate(robot, [ctrl], ex.replace(**run))
    # one bus row per tick, one log sample per tick: the same ticks (fewer when diverged)
    bus = res.bus
    n = min(len(bus["t"]), len(res))
    truth = truth_of(robot)
    truth["sensors"] = dataclasses.asdict(sens)
    truth["sensor_delay"] = ex.sensor_delay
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
        theta=bus["theta"][:n, 0].copy(),
        q=bus["q"][:n, 0].copy(),
        tau_s=bus["tau_s"][:n, 0].copy(),
        r=excitation.y[:n].copy() if excitation.channel == "feedforward" else None,
        source=f"simulated rig ({excitation.kind})",
        units={},
        meta=meta,
    )
