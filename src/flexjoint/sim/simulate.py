"""``simulate``: build the native plant and blocks, run, return a result object."""

from __future__ import annotations

import math
import os
import typing
from collections.abc import Mapping, Sequence

import numpy as np

from flexjoint.errors import (
    ParameterError,
    SimulationDiverged,
    check_vector,
)
from flexjoint.models.drive import Drive
from flexjoint.models.friction import Friction
from flexjoint.models.robots import FlexibleJointRobot
from flexjoint.models.sensors import Sensors
from flexjoint.models.signals import Signal, as_signal
from flexjoint.sim.blocks import (
    BlockSpec,
    ControllerSpec,
    compiled_in,
    native_refusal,
    period_steps,
    with_native,
)
from flexjoint.sim.experiment import Experiment
from flexjoint.sim.result import SERIES, SimulationResult, known_series

#: the most physics steps of one run (the core's 64-bit step counter; its own check).
#: What the run's log may take in memory is the core's rule too: the log budget
#: (``FLEXJOINT_MAX_LOG_BYTES``, default 2 GiB), checked before anything is allocated
MAX_RUN_STEPS = 2**62


def check_run_size(duration: float, h: float, log_every: int, n: int) -> int:
    """The number of physics steps of a run of ``duration`` [s] at step ``h`` [s], or
    :class:`ParameterError` when the run is more than the engine can count
    (:data:`MAX_RUN_STEPS`).  ``simulate()`` and scenario files (at load time) apply
    this rule; the memory of the log is the core's budget, checked when the run is
    built (before anything is allocated)."""
    steps = duration / h
    if not steps <= MAX_RUN_STEPS:
        raise ParameterError(
            "h",
            h,
            f"a physics step giving at most {MAX_RUN_STEPS} steps over the duration "
            f"{duration:g} s (this one gives {steps:.3g}) [s]",
        )
    del log_every, n  # (the log's size is the core's rule: the log budget)
    return int(round(steps))


def expand_controllers(controllers, robot) -> list[BlockSpec]:
    """The block descriptions of ``controllers`` (one description or a sequence, outer
    loop first), factories such as ``LetienController`` expanded for ``robot``."""
    if isinstance(controllers, ControllerSpec):
        controllers = [controllers]
    if isinstance(controllers, (str, bytes)) or not hasattr(controllers, "__iter__"):
        raise ParameterError(
            "controllers", controllers, "a flexjoint controller (e.g. MotorPD) or a list of them"
        )
    out: list[BlockSpec] = []
    for i, c in enumerate(controllers):
        if not isinstance(c, ControllerSpec):
            raise ParameterError(f"controllers[{i}]", c, "a flexjoint block (e.g. MotorPD)")
        for b in c.blocks(robot):
            if not isinstance(b, BlockSpec):  # a factory returned something else
                raise ParameterError(f"controllers[{i}]", b, "a flexjoint block")
            out.append(b)
    return out


def _native(spec: BlockSpec, i: int, allow: bool) -> BlockSpec:
    """``spec`` with its compiled controllers opted in (``allow``), or the refusal of the
    first one that is not."""
    for path, c in compiled_in(spec):
        if not c.allow_native and not allow:
            raise native_refusal(c, f"controllers[{i}]{path} ({c.name})")
    return with_native(spec) if allow else spec


def _per_joint_signals(name: str, value, n: int) -> list[Signal]:
    if value is None:
        return [Signal() for _ in range(n)]
    if isinstance(value, (Signal, int, float)) and n == 1:
        return [as_signal(value, name)]
    if isinstance(value, Mapping):
        out = [Signal() for _ in range(n)]
        for j, s in value.items():
            if not isinstance(j, (int, np.integer)) or isinstance(j, bool) or not 0 <= j < n:
                raise ParameterError(f"{name} joint", j, f"a joint index 0..{n - 1}")
            out[int(j)] = as_signal(s, f"{name}[{j}]")
        return out
    if isinstance(value, (list, tuple)):
        if len(value) != n:
            raise ParameterError(name, f"{len(value)} signals", f"{n} (one per joint)")
        return [as_signal(s, f"{name}[{j}]") for j, s in enumerate(value)]
    raise ParameterError(name, value, f"a Signal (1 joint), a list of {n}, or {{joint: Signal}}")


_MAX_LOG_BYTES_ENV = "FLEXJOINT_MAX_LOG_BYTES"


def _max_log_bytes() -> int:
    """The memory budget of a run's log [bytes]: $FLEXJOINT_MAX_LOG_BYTES, else 2 GiB."""
    from flexjoint import _core

    text = os.environ.get(_MAX_LOG_BYTES_ENV, "").strip()
    if not text:
        return int(_core.DEFAULT_MAX_LOG_BYTES)
    try:
        value = int(text)
    except ValueError:
        value = 0
    if not 0 < value < 2**64:
        raise ParameterError(_MAX_LOG_BYTES_ENV, text, "a positive integer number of bytes")
    return value


def simulate(
    robot: FlexibleJointRobot,
    controllers: Sequence[ControllerSpec] | ControllerSpec = (),
    duration: float | Experiment = 1.0,
    *,
    h: float | None = None,
    integrator: str | None = None,
    reference=None,
    external_torque_link=None,
    external_torque_motor=None,
    feedforward=None,
    sensors: Sensors | Sequence[Sensors] | None = None,
    sensor_delay: int | None = None,
    q0=None,
    theta0=None,
    log_every: int | None = None,
    seed: int | None = None,
    state_bound: float | None = None,
    raise_on_divergence: bool | None = None,
    log_sampled_bus: bool | None = None,
    allow_native: bool = False,
) -> SimulationResult:
    """Simulate a flexible-joint robot under multi-rate digital control.

    The plant (Spong's model with motor-side friction, see :mod:`flexjoint.models`) is
    integrated at the physics step ``h`` [s]; each controller block ticks at its own
    ``rate_hz`` (an integer multiple of ``h``) in the order given, with zero-order hold of
    the motor command.  Sensors are sampled at the fastest block rate.

    Parameters
    ----------
    robot : FlexibleJointRobot
    controllers : block descriptions, outer loops first (e.g. a cascade's outer loop,
        then its inner loop)
    duration : simulated time [s], or an :class:`~flexjoint.sim.experiment.Experiment`
        holding the whole set-up (the keywords below then change single fields of it;
        a keyword left at None keeps the experiment's value)
    h : physics step [s] (default 1e-4)
    integrator : default "rk4"; "rk4" (exponential RK4, ETDRK4: exact bristle decay, fourth order) or "semi_implicit"
        (symplectic Euler with exponential bristle update; one forward dynamics a step)
    reference : link reference q_d per joint (Signal, list, or {joint: Signal})
    external_torque_link, external_torque_motor : external torques [Nm] per joint
    feedforward : open-loop motor torque [Nm] added to the controllers' command (sampled at
        their ticks; without controllers, at every physics step)
    sensors : one Sensors for all joints or one per joint (default ideal)
    sensor_delay : measurement delay [sensor samples] (default 0)
    q0, theta0 : initial link and motor angles [rad] (default 0; theta0 defaults to q0)
    log_every : keep one sample every ``log_every`` physics steps (default 1); a run whose log would
        pass the memory budget ($FLEXJOINT_MAX_LOG_BYTES, default 2 GiB) is refused
        with a ParameterError before anything is allocated
    seed : seed of the sensor-noise generator (same seed, bit-identical results; default 0)
    state_bound : |state| above this is divergence (default 1e6)
    raise_on_divergence : (default True) raise :class:`SimulationDiverged` (with ``.result`` holding the
        samples computed so far); otherwise return the partial result with ``diverged``
    allow_native : load and run the shared object of every
        :class:`~flexjoint.sim.CompiledController` among ``controllers`` (native code run
        in this process); without it a compiled controller not opted in itself
        (``CompiledController(..., allow_native=True)``) is refused before anything runs

    Returns
    -------
    SimulationResult

    Examples
    --------
    >>> from flexjoint.models import FlexibleJointRobot, InertiaLinks, Drive, Step
    >>> from flexjoint.sim.blocks import MotorPD
    >>> robot = FlexibleJointRobot(InertiaLinks((1.0,)), Drive(B=2.3, K=2e4, D=17.0))
    >>> r = simulate(robot, MotorPD(Kc=50.0, Kd=5.0, rate_hz=500.0), 10.0, reference=Step(0.1))
    >>> round(float(r.theta[-1, 0]), 3)
    0.1
    """
    if not isinstance(robot, FlexibleJointRobot):
        raise ParameterError("robot", robot, "a FlexibleJointRobot")
    base = duration if isinstance(duration, Experiment) else Experiment(duration=duration)
    experiment = base.updated(
        h=h,
        integrator=integrator,
        reference=reference,
        external_torque_link=external_torque_link,
        external_torque_motor=external_torque_motor,
        feedforward=feedforward,
        sensors=sensors,
        sensor_delay=sensor_delay,
        q0=q0,
        theta0=theta0,
        log_every=log_every,
        seed=seed,
        state_bound=state_bound,
        raise_on_divergence=raise_on_divergence,
        log_sampled_bus=log_sampled_bus,
    )
    from flexjoint import _core

    run = build_run(robot, controllers, experiment, allow_native=allow_native)
    sim, duration = run.sim, run.duration
    try:
        d = sim.run(duration)
    except _core.LogBudgetError as e:  # refused by the core before anything was allocated
        raise ParameterError(
            "duration",
            duration,
            f"a run whose log fits the memory budget of {sim.max_log_bytes} bytes: with "
            f"h = {run.meta['h']:g} s and log_every = {run.log_every} it needs "
            f"{sim.log_bytes(duration):.4g} bytes (shorten the run, raise log_every or set "
            f"{_MAX_LOG_BYTES_ENV})",
        ) from e
    return finish_run(d, run, raise_on_divergence=experiment.raise_on_divergence)


class BuiltRun(typing.NamedTuple):
    """A checked run, built and ready: the native simulator and what its result needs."""

    sim: typing.Any  # flexjoint._core.Simulator
    meta: dict
    duration: float
    log_every: int
    state_bound: float


def build_run(
    robot: FlexibleJointRobot,
    controllers: Sequence[ControllerSpec] | ControllerSpec,
    experiment: Experiment,
    *,
    allow_native: bool = False,
) -> BuiltRun:
    """Check what of ``experiment`` depends on the robot and its controllers (one signal
    and sensor per joint, the delay within the run, the block rates) and build the
    native simulator of the run.  :func:`simulate` runs it alone,
    :func:`flexjoint.sim.batch.simulate_batch` in a batch."""
    from flexjoint import _core

    if not isinstance(robot, FlexibleJointRobot):
        raise ParameterError("robot", robot, "a FlexibleJointRobot")
    if not isinstance(experiment, Experiment):
        raise ParameterError("experiment", experiment, "a flexjoint Experiment")
    if not isinstance(allow_native, (bool, np.bool_)):
        raise ParameterError("allow_native", allow_native, "true or false")
    ex = experiment
    n = robot.n
    h, duration, log_every = ex.h, ex.duration, ex.log_every
    blocks = [
        _native(c, i, bool(allow_native))
        for i, c in enumerate(expand_controllers(controllers, robot))
    ]
    steps = check_run_size(duration, h, log_every, n)
    sens = ex.sensors_per_joint(n)

    periods = [
        period_steps(c.rate_hz, h, f"controllers[{i}] ({c.name})") for i, c in enumerate(blocks)
    ]
    sensor_samples = steps // min(periods, default=1)
    if ex.sensor_delay > sensor_samples:
        raise ParameterError(
            "sensor_delay",
            ex.sensor_delay,
            f"a delay of at most the run's {sensor_samples} sensor samples [samples]",
        )

    link = robot.links.build()
    # one drive and one friction model per joint after FlexibleJointRobot's checks
    drives = typing.cast("Sequence[Drive]", robot.drives)
    friction = typing.cast("Sequence[Friction]", robot.friction)
    sim = _core.Simulator(
        link,
        [d.to_core() for d in drives],
        [f.to_core() for f in friction],
        [s.to_core() for s in sens],
        h,
        getattr(_core.Integrator, ex.integrator),
        int(log_every),
        float(ex.state_bound),
        int(ex.seed),
        int(ex.sensor_delay),
        _max_log_bytes(),
        bool(ex.log_sampled_bus),
    )
    rates, signals = [], []
    for i, (c, k) in enumerate(zip(blocks, periods)):
        block = c.build(robot)
        sim.add_block(block, k)
        rates.append(c.rate_hz)
        signals += [f"{i}.{block.kind}.{s}" for s in block.log_names()]
    if ex.log_only is not None:
        _check_log_only(ex.log_only, signals)
        sim.set_log_only(list(ex.log_only) or ["t"])  # ("t": the times alone)
    for j, s in enumerate(_per_joint_signals("reference", ex.reference, n)):
        if s.terms:
            sim.set_reference(j, s.to_core())
    for j, s in enumerate(_per_joint_signals("external_torque_link", ex.external_torque_link, n)):
        if s.terms:
            sim.set_external_torque(j, False, s.to_core())
    for j, s in enumerate(_per_joint_signals("external_torque_motor", ex.external_torque_motor, n)):
        if s.terms:
            sim.set_external_torque(j, True, s.to_core())
    for j, s in enumerate(_per_joint_signals("feedforward", ex.feedforward, n)):
        if s.terms:
            sim.set_feedforward(j, s.to_core())

    x0 = np.zeros(5 * n)
    if ex.q0 is not None:
        x0[:n] = check_vector("q0", ex.q0, n, "rad")
    if ex.theta0 is not None:
        x0[2 * n : 3 * n] = check_vector("theta0", ex.theta0, n, "rad")
    else:
        x0[2 * n : 3 * n] = x0[:n]
    sim.set_initial_state(x0)
    meta = {
        "h": h,
        "integrator": ex.integrator,
        "duration": duration,
        "seed": int(ex.seed),
        "rates_hz": rates,
        "blocks": [c.name for c in blocks],
        "n": n,
    }
    return BuiltRun(sim, meta, duration, int(log_every), ex.state_bound)


def _check_log_only(names: Sequence[str], signals: Sequence[str]) -> None:
    """Every name of ``Experiment.log_only`` is a series or one of the run's block
    ``signals`` (its full name or last part)."""
    for name in names:
        if name == "t" or known_series(name, signals):
            continue
        raise ParameterError(
            "log_only",
            name,
            f"a series ({', '.join(SERIES)}) or a block signal of this run ("
            + (", ".join(signals) or "none logged")
            + ")",
        )


def finish_run(d: dict, run: BuiltRun, *, raise_on_divergence: bool) -> SimulationResult:
    """The result of ``run`` from the core's log ``d``; raises
    :class:`SimulationDiverged` for a diverged run when asked."""
    result = SimulationResult.from_core(d, run.meta)
    if result.diverged and raise_on_divergence:
        t_div = float(result.t_diverged if result.t_diverged is not None else math.nan)
        state = result.diverged_state or "?"
        raise SimulationDiverged(
            f"simulation diverged at t = {t_div:.6g} s: {state} "
            f"(bound {run.state_bound:g}); {len(result)} samples kept in .result",
            t_div,
            state,
            result,
        )
    return result
