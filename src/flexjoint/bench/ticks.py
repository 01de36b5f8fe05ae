"""Controller-tick benchmark: wall time of single controller ticks on the 7-DOF Panda.

Each block of the Panda benchmark's controller (see :mod:`flexjoint.bench.panda`) is
timed tick by tick inside a real closed-loop run (``Simulator.time_block_ticks``: the
block sees the sampled plant state, the references and the set-points of the outer
blocks).  The headline figures are those of the fastest-rate block (the 3 kHz inner
loop: the real-time-critical one); every block's median and 99.9th percentile are listed.
Each figure includes one ``steady_clock`` reading (about 20 ns).
"""

from __future__ import annotations

import numpy as np

from flexjoint.bench._common import progress
from flexjoint.errors import ParameterError


def bench(quick: bool = False) -> dict:
    from flexjoint.bench.panda import (
        H12,
        build_simulator,
        controllers,
        initial_state,
        reference,
        robot,
    )
    from flexjoint.models import Constant

    rb = robot("lugre")
    specs, label = controllers(rb, H12, cascade=True)
    x0, g = initial_state(rb)
    ticks = 3000 if quick else 30000  # 1 s / 10 s of the 3 kHz loop
    sim, periods = build_simulator(
        rb,
        specs,
        H12,
        "semi_implicit",
        feedforward=[Constant(float(v)) for v in g],
        x0=x0,
        ref=reference(),
    )
    progress(f"ticks: timing {len(specs)} blocks, {label}")
    per_block = {}
    fastest = min(range(len(specs)), key=lambda i: periods[i])
    head = None
    for i, (spec, per) in enumerate(zip(specs, periods)):
        n = max(100, ticks * periods[fastest] // per)
        d = np.asarray(sim.time_block_ticks(i, n, per)) * 1e6
        stats = {
            "rate_hz": spec.rate_hz,
            "ticks": int(d.size),
            "median_us": float(np.median(d)),
            "p999_us": float(np.percentile(d, 99.9)),
            "max_us": float(d.max()),
        }
        per_block[f"{i}.{spec.name}"] = stats
        if i == fastest:
            head = stats
    if head is None:  # the fastest block is one of the timed blocks
        raise ParameterError("controllers", label, "at least one block to time")
    return {
        "tick_median_us": head["median_us"],
        "tick_p999_us": head["p999_us"],
        "tick_controller": label,
        "tick_block": f"{fastest}.{specs[fastest].name}",
        "tick_blocks": per_block,
    }
