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

:func:`record` runs the native blocks with :func:`flexjoint.sim.simulate`, the engine's
sampled-bus log on (``Experiment.log_sampled_bus``, docs/engine.md), and keeps, tick by
tick, the bus the last block saw (the measurements as sampled, noise and delay included,
the references, the set-point of an outer block) and the command ``u`` it wrote (before
the engine's feed-forward and saturation): no Python runs in the loop.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from flexjoint.errors import ParameterError
from flexjoint.sim.blocks import compiled_in, native_refusal, period_steps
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
    (descriptions, outer loop first) on ``robot``: the buses it saw and its commands,
    from the engine's sampled-bus log.  ``index`` is the last block's (the one whose
    command the engine holds, and the one :func:`flexjoint.export.export_c` generates).

    ``experiment``: the run's set-up (:class:`~flexjoint.sim.experiment.Experiment`:
    signals, sensors and delay, initial state, seed, integrator; its duration and logging
    are the recorder's).  Default: from rest, ideal sensors, the reference
    :func:`excitation`; an experiment without a reference gets that excitation too.
    ``h``: physics step [s] (default: the experiment's, or without one the block period
    divided into steps of at most 1e-4 s).  Raises :class:`ParameterError` for blocks
    that cannot run, and if the run diverges."""
    from flexjoint.sim.simulate import simulate

    blocks = list(blocks)
    for b in blocks:  # refused as simulate() does, before its rate (unknown) is read
        for _, c in compiled_in(b):
            if not c.allow_native:
                raise native_refusal(c)
    if not blocks:
        raise ParameterError("blocks", blocks, "at least one block description")
    last = len(blocks) - 1
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or index != last:
        raise ParameterError(
            "index",
            index,
            f"{last}, the last block (its command u is the one the engine holds)",
        )
    target = blocks[last]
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
    writers = [b for b in blocks[:index] if "theta_d" in b.build(robot).writes]
    if writers:
        writer = writers[-1]
        per_w = period_steps(writer.rate_hz, h, writer.name)
        if per_w % per:
            raise ParameterError(
                f"{target.name}.rate_hz",
                target.rate_hz,
                f"a multiple of the outer block's rate {writer.rate_hz:g} Hz",
            )
    steps = int(round(duration / h))
    exp = exp.replace(
        duration=duration,
        h=h,
        log_every=max(1, steps),
        raise_on_divergence=True,
        log_sampled_bus=True,
    )
    sampled = simulate(robot, blocks, exp).bus
    # one row per tick of any block: keep the target's ticks (the multiples of its
    # period); the run's last sample ticks the blocks once more (Simulator::run)
    step = np.rint(sampled["t"] / h).astype(np.int64)
    rows = np.flatnonzero(step % per == 0)[:ticks]
    if rows.size < ticks:
        raise RuntimeError(f"recording: {rows.size} ticks recorded, expected {ticks}")
    bus = np.zeros((ticks, bus_size(n)))
    bus[:, 0] = sampled["t"][rows]
    for f in BUS_FIELDS:
        # set-point fields: those of an outer block; what the block itself wrote
        # (gravity compensation) is not an input
        if f in sampled and (writers or f not in _SETPOINT):
            i0 = bus_index(f, 0, n)
            bus[:, i0 : i0 + n] = sampled[f][rows]
    if writers:
        bus[:, bus_index("has_setpoint", 0, n)] = 1.0
    return Recording(bus=bus, u=np.array(sampled["u"][rows], float), period=period, h=h)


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
