"""Closed loop: every shipped scenario variant runs with its generated controller in the
loop, the shared object called by the engine through function pointers
(flexjoint.sim.CompiledController, no Python in the loop; a cascade's outer loop stays
native before it).  In double precision every logged series equals the native run bit
for bit over the whole scenario; the single-precision run's deviation is measured
(docs/export.md)."""

from __future__ import annotations

import numpy as np
import pytest
from fj_export_helpers import SCENARIO_VARIANTS, prefix_of, shared_object

from flexjoint.export.c import _default_ticks, generate_c, write_files
from flexjoint.export.vectors import scenario_recording
from flexjoint.scenarios import load
from flexjoint.scenarios.runner import run_variant
from flexjoint.sim import CompiledController

SERIES = ("theta", "dtheta", "q", "dq", "tau_s", "u")
#: max |x_float - x_native| / max(1, max |x_native|) over theta, q and u (measured: at
#: most 7.3e-3, the stick-slip limit cycle of kim2014-feedback measured-31)
FLOAT_CLOSED_LOOP_BOUND = 0.02


def _run(sc, variant, controllers):
    return run_variant(sc, variant, controllers)[0]


@pytest.mark.parametrize(
    ("scenario", "variant"), SCENARIO_VARIANTS, ids=[f"{s}:{v}" for s, v in SCENARIO_VARIANTS]
)
def test_closed_loop_with_the_generated_code(tmp_path, scenario, variant):
    sc = load(scenario)
    blocks, robot, rec = scenario_recording(sc, variant, ticks=_default_ticks(sc.n), excite=True)
    native = _run(sc, variant, blocks)
    worst = {}
    for precision in ("double", "float"):
        prefix = prefix_of(scenario, variant)
        gen = generate_c(blocks, robot, precision=precision, prefix=prefix, recording=rec)
        d = tmp_path / precision
        write_files(gen.files, d)
        compiled = CompiledController(
            library=str(shared_object(d / f"{prefix}.c", d)), prefix=prefix, allow_native=True
        )
        res = _run(sc, variant, [*blocks[:-1], compiled])
        assert len(res) == len(native) and not res.diverged
        if precision == "double":
            for k in SERIES:
                assert np.array_equal(getattr(res, k), getattr(native, k)), k
        worst[precision] = max(
            float(
                np.max(
                    np.abs(getattr(res, k) - getattr(native, k))
                    / np.maximum(1.0, np.max(np.abs(getattr(native, k)), axis=0))
                )
            )
            for k in ("theta", "q", "u")
        )
    print(f"{scenario}:{variant}: closed loop, float deviation {worst['float']:.3g}")
    assert worst["double"] == 0.0
    assert worst["float"] <= FLOAT_CLOSED_LOOP_BOUND
