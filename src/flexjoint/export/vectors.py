"""The flat bus of the generated code's simulator adapter, and recordings of the bus a
native block sees in a closed-loop run together with the command it computes.

Bus layout (``BUS_FIELDS``), ``2 + 14 n`` doubles, as the native core publishes it
(``_core.bus_layout``, defined once in ``cpp/include/flexjoint/compiled_block.hpp``;
:func:`bus_layout`, :func:`bus_index`, :func:`bus_offset` read it from there)::

    bus[0]                     t [s]
    bus[1 + f n + i]           field f of joint i, f = 0..13 in the order of BUS_FIELDS
    bus[1 + 14 n]              has_setpoint: 1.0 when a block before this one writes the
                               motor set-point (theta_d, dtheta_d, ddtheta_d, tau_d, dtau_d)

``has_setpoint`` is what the native blocks learn from ``Block::connect`` (the channels
written by the blocks before them): with 1.0 they use the set-point fields (held between
the outer block's ticks), with 0.0 the link reference (``theta_d = q_d`` ...).

:func:`record` runs the native blocks with :func:`flexjoint.sim.simulate` and records,
tick by tick, the bus the chosen block sees and the command ``u`` it writes (before the
engine's feed-forward and saturation): a recording ``PythonController`` runs just before
the block and one just after it, at its rate.  The set-point derivatives ``dtheta_d``,
``ddtheta_d`` and ``dtau_d`` are not on the Python view of the bus; they are rebuilt from
the outer block's logged ``dtau_d``/``ddtau_d`` with the operations of
``Bus::write_motor_setpoint`` and checked against the recorded ``theta_d`` bit for bit.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexjoint.errors import ParameterError
from flexjoint.sim.blocks import PythonController, compiled_in, native_refusal, period_steps
from flexjoint.sim.experiment import Experiment

__all__ = [
    "BUS_FIELDS",
    "bus_layout",
    "bus_offset",
    "bus_size",
    "bus_index",
    "Recording",
    "record",
    "excitation",
]


def bus_layout(n: int) -> dict[str, int]:
    """The flat bus for ``n`` joints as the native core packs it (``_core.bus_layout``,
    the one definition of the layout, in ``compiled_block.hpp``): the index of ``t``, of
    joint 0 of each per-joint field (in bus order), of ``has_setpoint``, and ``size``."""
    return dict(_layout(int(n)))


@functools.lru_cache(maxsize=64)
def _layout(n: int) -> dict[str, int]:
    from flexjoint import _core

    return dict(_core.bus_layout(n))


def bus_offset(field: str) -> tuple[int, int]:
    """``(a, b)``: joint 0 of ``field`` (or ``t``, ``has_setpoint``) sits at ``a + b n``
    in the bus of ``n`` joints (the generated adapter indexes the bus with this)."""
    one, two = _layout(1)[field], _layout(2)[field]
    return one - (two - one), two - one


#: the 14 per-joint blocks of the flat bus, in order (read from the core)
BUS_FIELDS: tuple[str, ...] = tuple(
    k for k in bus_layout(1) if k not in ("t", "has_setpoint", "size")
)
_SETPOINT = ("theta_d", "dtheta_d", "ddtheta_d", "tau_d", "dtau_d")
_DIRECT = (
    "theta",
    "dtheta",
    "q",
    "dq",
    "tau_s",
    "dtau_s",
    "q_d",
    "dq_d",
    "ddq_d",
    "theta_d",
    "tau_d",
)


def bus_size(n: int) -> int:
    """Number of doubles of the flat bus for ``n`` joints: ``2 + 14 n``."""
    return _layout(int(n))["size"]


def bus_index(field: str, joint: int, n: int) -> int:
    """Index of ``field`` of ``joint`` in the flat bus (``"t"``, ``"has_setpoint"`` too)."""
    if field in ("t", "has_setpoint"):
        return _layout(n)[field]
    if field not in BUS_FIELDS:
        raise ParameterError("bus field", field, f"one of t, {', '.join(BUS_FIELDS)}, has_setpoint")
    return _layout(n)[field] + joint


@dataclass
class Recording:
    """Buses seen by a native block and its commands, one row per tick.

    ``bus``: (ticks, 2 + 14 n) in the layout above; ``u``: (ticks, n), the block's output;
    ``period``: its sampling period [s] as the engine configured it (``period_steps * h``);
    ``h``: the physics step of the run [s]."""

    bus: np.ndarray
    u: np.ndarray
    period: float
    h: float

    @property
    def ticks(self) -> int:
        return self.u.shape[0]


def excitation(robot, duration: float, q0=None) -> list:
    """A reference that moves every joint (for test vectors): around ``q0``, a 2 Hz sine
    of 0.05 rad (each joint at its own frequency and phase) plus a 0.01 rad step at half
    of ``duration``."""
    from flexjoint.models import Constant, Sine, Step

    n = robot.n
    base = np.zeros(n) if q0 is None else np.asarray(q0, float)
    f0 = 2.0
    out = []
    for j in range(n):
        s = Sine(0.05, f0 * (1.0 + 0.17 * j), phase=0.4 * j) + Step(
            0.01 * (-1) ** j, 0.5 * duration
        )
        out.append(s + Constant(float(base[j])) if base[j] else s)
    return out


def _rebuild_setpoint(
    res, writer: Any, w_index: int, robot, bus: np.ndarray, n: int, per: int, per_w: int
) -> None:
    """Fill dtheta_d, ddtheta_d, dtau_d of ``bus`` from the writer block's log."""
    K = np.array([d.K for d in robot.drives], float)
    kind = writer.kind
    ticks = bus.shape[0]
    steps = np.arange(ticks) * per
    s_w = (steps // per_w) * per_w  # the writer's last tick
    j_w = s_w // per  # ... as a row of this block's ticks
    col = lambda f: slice(bus_index(f, 0, n), bus_index(f, 0, n) + n)  # noqa: E731
    dq_d, ddq_d, q_d = bus[j_w, col("dq_d")], bus[j_w, col("ddq_d")], bus[j_w, col("q_d")]
    pre = f"{w_index}.{kind}."
    if kind == "cascade_outer" and not writer.setpoint:
        tau = res.signals[pre + "tau_d"][s_w]
        dtau = res.signals[pre + "dtau_d"][s_w]
        ddtau = res.signals[pre + "ddtau_d"][s_w]
        bus[:, col("dtau_d")] = dtau
        bus[:, col("dtheta_d")] = dq_d + dtau / K
        bus[:, col("ddtheta_d")] = ddq_d + ddtau / K
    elif kind == "cascade_outer":  # set-point mode: derivatives written as 0
        tau = res.signals[pre + "tau_d"][s_w]
        bus[:, col("dtau_d")] = 0.0
        bus[:, col("dtheta_d")] = 0.0
        bus[:, col("ddtheta_d")] = 0.0
    elif kind == "gravity_comp_pd":  # write_motor_setpoint(i, K, g, 0, 0)
        tau = res.signals[pre + "g_d"][s_w]
        bus[:, col("dtau_d")] = 0.0
        bus[:, col("dtheta_d")] = dq_d + 0.0 / K
        bus[:, col("ddtheta_d")] = ddq_d + 0.0 / K
    else:
        raise ParameterError(
            "controllers",
            f"set-point written by {kind}",
            "a cascade_outer or gravity_comp_pd as the outer block",
        )
    rebuilt = q_d + tau / K
    if not np.array_equal(rebuilt, bus[:, col("theta_d")]):
        raise RuntimeError(
            "recording: the outer block's log does not rebuild theta_d (bus contract changed?)"
        )


def record(
    blocks: Sequence,
    index: int,
    robot,
    *,
    ticks: int,
    experiment: Experiment | None = None,
    h: float | None = None,
) -> Recording:
    """Record ``ticks`` ticks of block ``blocks[index]`` in a closed-loop run of ``blocks``
    (descriptions, outer loop first) on ``robot``.

    ``experiment``: the run's set-up (:class:`~flexjoint.sim.experiment.Experiment`:
    signals, sensors and delay, initial state, seed, integrator; its duration and logging
    are the recorder's).  Default: from rest, ideal sensors, the reference
    :func:`excitation`; an experiment without a reference gets that excitation too.
    ``h``: physics step [s] (default: the experiment's, or without one the block period
    divided into steps of at most 1e-4 s).  Raises :class:`ParameterError` for blocks
    that cannot run, and if the run diverges."""
    from flexjoint.sim.simulate import run_experiment

    blocks = list(blocks)
    for b in blocks:  # refused as simulate() does, before its rate (unknown) is read
        for _, c in compiled_in(b):
            if not c.allow_native:
                raise native_refusal(c)
    target = blocks[index]
    n = robot.n
    if h is None and experiment is not None:
        h = experiment.h
    if h is None:
        fastest = max(float(b.rate_hz) for b in blocks)
        h = (1.0 / fastest) / max(1, math.ceil((1.0 / fastest) / 1e-4 - 1e-9))
    per = period_steps(target.rate_hz, h, target.name)
    period = per * h
    duration = ticks * period
    exp = experiment if experiment is not None else Experiment(duration=duration, h=h)
    if exp.reference is None:
        exp = exp.replace(reference=excitation(robot, duration, exp.q0))
    rows: list = []
    outs: list = []

    def after(bus):
        # blocks write only set-points and u: the measurements and the reference are what
        # the block saw, the set-point is the outer block's (when there is one)
        rows.append((bus.t, *(getattr(bus, f) for f in _DIRECT)))
        outs.append(bus.u)

    post = PythonController(fn=after, rate_hz=float(target.rate_hz), name="record")
    run = blocks[: index + 1] + [post] + blocks[index + 1 :]
    writers = [(i, b) for i, b in enumerate(blocks[:index]) if "theta_d" in b.build(robot).writes]
    steps = int(round(duration / h))
    exp = exp.replace(
        duration=duration,
        h=h,
        log_every=1 if writers else max(1, steps),
        raise_on_divergence=True,
    )
    res = run_experiment(robot, run, exp)
    # the run's last sample ticks the blocks once more (Simulator::run): keep `ticks`
    if len(outs) < ticks or len(rows) < ticks:
        raise RuntimeError(f"recording: {len(outs)} ticks recorded, expected {ticks}")
    rows, outs = rows[:ticks], outs[:ticks]
    bus = np.zeros((ticks, bus_size(n)))
    for k, row in enumerate(rows):
        bus[k, 0] = row[0]
        for f, v in zip(_DIRECT, row[1:]):
            i0 = bus_index(f, 0, n)
            bus[k, i0 : i0 + n] = np.asarray(v, float)
    if writers:
        w_index, writer = writers[-1]
        per_w = period_steps(writer.rate_hz, h, writer.name)
        if per_w % per:
            raise ParameterError(
                f"{target.name}.rate_hz",
                target.rate_hz,
                f"a multiple of the outer block's rate {writer.rate_hz:g} Hz",
            )
        _rebuild_setpoint(res, writer, w_index, robot, bus, n, per, per_w)
        bus[:, bus_index("has_setpoint", 0, n)] = 1.0
    else:  # what the block itself wrote (gravity compensation) is not an input
        for f in _SETPOINT:
            bus[:, bus_index(f, 0, n) : bus_index(f, 0, n) + n] = 0.0
    return Recording(bus=bus, u=np.asarray(outs, float).reshape(ticks, n), period=period, h=h)


def scenario_recording(
    sc, variant: str, *, ticks: int | None = None, excite: bool = False
) -> tuple:
    """``(blocks, robot, Recording)`` of the last block of a scenario variant (the one
    :func:`flexjoint.export.export_c` generates), at the scenario's physics step, from its
    initial state.

    ``excite=False``: the scenario's own signals and sensors, over its whole duration (or
    ``ticks`` ticks); ``excite=True``: ideal sensors and :func:`excitation` around ``q0``
    (the test vectors of ``flexjoint export c``; ``ticks`` required)."""
    from flexjoint.scenarios import build

    var = sc.model.variants[sc.variants.index(variant)]
    m = sc.model
    blocks = build.controllers(sc, var)
    robot = build.robot(sc)
    q0, theta0 = build.initial_state(sc)
    target = blocks[-1]
    period = period_steps(target.rate_hz, m.h, target.name) * m.h
    if excite:
        if ticks is None:
            raise ParameterError("ticks", None, "a number of ticks with excite=True")
        ideal = Experiment(
            h=m.h,
            integrator=m.integrator,
            reference=excitation(robot, ticks * period, q0),
            q0=q0,
            theta0=theta0,
        )
        return blocks, robot, record(blocks, len(blocks) - 1, robot, ticks=ticks, experiment=ideal)
    if ticks is None:
        ticks = int(round(m.duration / period))
    exp = build.experiment(sc, var)
    return blocks, robot, record(blocks, len(blocks) - 1, robot, ticks=ticks, experiment=exp)
