"""``Experiment``: what one run does to a robot, as one value.

A run is a robot, its controllers, and everything else: how long, the physics step and
integrator, the signals applied (reference, external torques, feedforward), the sensors
and their delay, the initial state, the noise seed, what is logged and when the run
counts as diverged.  That "everything else" is an :class:`Experiment`.  Scenarios build
one per variant (:func:`flexjoint.scenarios.build.experiment`); :func:`flexjoint.sim.simulate`,
the recorder of the C export (:func:`flexjoint.export.vectors.record`) and the
identification rig accept it, so a run's set-up is spelled out once, by whoever owns it.

The checks that need no robot (a positive step, a known integrator, integer counts) are
made when the value is built; the ones that do (one signal or sensor per joint, a delay
shorter than the run) when it is run.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexjoint.errors import ParameterError, check_int, check_positive
from flexjoint.models.sensors import Sensors

__all__ = ["Experiment", "INTEGRATORS", "MAX_STEPS", "MAX_SEED"]

INTEGRATORS = ("rk4", "semi_implicit")
#: the largest ``log_every``, ``sensor_delay`` and block period (in physics steps)
MAX_STEPS = 2**31 - 1
#: seeds of the sensor-noise generator: 64-bit unsigned integers
MAX_SEED = 2**64 - 1


def _flag(name: str, value: Any) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ParameterError(name, value, "True or False")
    return bool(value)


@dataclass(frozen=True)
class Experiment:
    """The set-up of one simulation run, everything but the robot and its controllers.

    Parameters
    ----------
    duration : simulated time [s]
    h : physics step [s]
    integrator : "rk4" (exponential RK4) or "semi_implicit"
    reference : link reference q_d per joint (Signal, list, or {joint: Signal})
    external_torque_link, external_torque_motor : external torques [Nm] per joint
    feedforward : open-loop motor torque [Nm] added to the controllers' command
    sensors : one :class:`Sensors` for every joint, or one per joint (default ideal)
    sensor_delay : measurement delay [sensor samples]
    q0, theta0 : initial link / motor positions [rad] (theta0 defaults to q0)
    log_every : keep every log_every-th physics step in the result
    seed : seed of the sensor noise (an integer in [0, 2^64))
    state_bound : a state beyond this magnitude is a divergence
    raise_on_divergence : raise :class:`flexjoint.errors.SimulationDiverged` (True) or
        return the partial result with ``diverged = True``
    log_sampled_bus : also log the bus as the controllers saw it, one row per controller
        tick (``SimulationResult.bus``: the sampled measurements, the references, the
        command ``u`` and the feed-forward; docs/engine.md); counted in the log budget
    log_only : log only these series (``"q"``, ``"u"``, ...) and block signals (a full
        name ``"0.motor_dob.theta_n"`` or its last part ``"theta_n"``; each checked when
        the run is built); the result's other series have no rows (shape ``(0, n)``), its
        ``signals`` only the ones asked for, and ``()`` keeps the times alone.  None (the
        default) logs everything.  For runs whose results only known code reads (a
        sweep's metrics, :func:`flexjoint.scenarios.metrics.series_read`); the log budget
        still counts every series

    ``replace(**changes)`` gives a copy with some fields changed (checked again).
    """

    duration: float = 1.0
    h: float = 1e-4
    integrator: str = "rk4"
    reference: Any = None
    external_torque_link: Any = None
    external_torque_motor: Any = None
    feedforward: Any = None
    sensors: Any = None
    sensor_delay: int = 0
    q0: Any = None
    theta0: Any = None
    log_every: int = 1
    seed: int = 0
    state_bound: float = 1e6
    raise_on_divergence: bool = True
    log_sampled_bus: bool = False
    log_only: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        put = object.__setattr__
        put(self, "duration", check_positive("duration", self.duration, "s"))
        put(self, "h", check_positive("h", self.h, "s"))
        if not isinstance(self.integrator, str) or self.integrator not in INTEGRATORS:
            raise ParameterError("integrator", self.integrator, "one of " + ", ".join(INTEGRATORS))
        put(self, "log_every", check_int("log_every", self.log_every, 1, MAX_STEPS))
        put(
            self,
            "sensor_delay",
            check_int("sensor_delay", self.sensor_delay, 0, MAX_STEPS, unit="samples"),
        )
        put(self, "seed", check_int("seed", self.seed, 0, MAX_SEED, "an integer in [0, 2^64)"))
        put(self, "state_bound", check_positive("state_bound", self.state_bound))
        put(self, "raise_on_divergence", _flag("raise_on_divergence", self.raise_on_divergence))
        put(self, "log_sampled_bus", _flag("log_sampled_bus", self.log_sampled_bus))
        if self.log_only is not None:
            names = self.log_only
            if isinstance(names, (str, bytes)) or not hasattr(names, "__iter__"):
                raise ParameterError("log_only", names, "None or a list of series names")
            names = tuple(names)
            if not all(isinstance(x, str) and x for x in names):
                raise ParameterError("log_only", self.log_only, "None or a list of series names")
            put(self, "log_only", names)
        s = self.sensors
        if s is not None and not isinstance(s, Sensors):
            if isinstance(s, (str, bytes)) or not hasattr(s, "__iter__"):
                raise ParameterError("sensors", s, "a Sensors or one per joint")
            s = tuple(s)
            if not all(isinstance(x, Sensors) for x in s):
                raise ParameterError("sensors", self.sensors, "a Sensors or one per joint")
            put(self, "sensors", s)

    def replace(self, **changes: Any) -> Experiment:
        """A copy with ``changes`` (field names as keywords), checked again."""
        unknown = sorted(set(changes) - {f.name for f in dataclasses.fields(self)})
        if unknown:
            raise ParameterError(
                unknown[0], changes[unknown[0]], "a field of Experiment (see its docstring)"
            )
        return dataclasses.replace(self, **changes)

    def updated(self, **changes: Any) -> Experiment:
        """A copy with the fields given as keywords changed, a keyword of None keeping
        the field as it is (how ``simulate()`` and the identification rig apply their
        keywords to an experiment); ``self`` when nothing changes."""
        given = {k: v for k, v in changes.items() if v is not None}
        return self.replace(**given) if given else self

    def sensors_per_joint(self, n: int) -> list[Sensors]:
        """One :class:`Sensors` per joint of an ``n``-joint robot."""
        s = self.sensors
        if s is None:
            return [Sensors()] * n
        if isinstance(s, Sensors):
            return [s] * n
        if len(s) != n:
            raise ParameterError("sensors", f"{len(s)} Sensors", f"a Sensors or {n} of them")
        return list(s)
