"""One arithmetic: the generated double-precision step reproduces the native block tick
by tick, on the buses the native block saw over each shipped scenario variant (its own
signals and sensors, its whole duration), through the simulator adapter (P_sim_*, a
shared object called with ctypes); the single-precision deviation is measured."""

from __future__ import annotations

import numpy as np
import pytest
from fj_export_helpers import SCENARIO_VARIANTS, Adapter, deviation, prefix_of, shared_object

from flexjoint.export.c import generate_c, write_files
from flexjoint.export.vectors import bus_size, scenario_recording
from flexjoint.scenarios import load

#: |u - u_native| / max(1, peak |u_native|) of the double code (the issue's 1e-12)
DOUBLE_RTOL = 1e-12
#: the same of the float code replayed open loop over a whole scenario (docs/export.md:
#: measured at most 0.025, the planar arm's DOB over 15 s)
FLOAT_REPLAY_BOUND = 0.05


@pytest.mark.parametrize(
    ("scenario", "variant"), SCENARIO_VARIANTS, ids=[f"{s}:{v}" for s, v in SCENARIO_VARIANTS]
)
def test_double_step_equals_the_native_block_tick_by_tick(tmp_path, scenario, variant):
    sc = load(scenario)
    blocks, robot, rec = scenario_recording(sc, variant)
    assert rec.bus.shape == (rec.ticks, bus_size(robot.n))
    assert rec.ticks >= 1000 and np.max(np.abs(rec.u)) > 0.1  # a real run, not zeros
    prefix = prefix_of(scenario, variant)
    worst = {}
    for precision in ("double", "float"):
        gen = generate_c(blocks, robot, precision=precision, prefix=prefix, recording=rec)
        d = tmp_path / precision
        write_files(gen.files, d)
        lib = Adapter(shared_object(d / f"{prefix}.c", d), prefix)
        assert lib.n == robot.n
        assert lib.period == rec.period  # period_steps * h, as the engine configures it
        assert lib.state_size == gen.state_bytes
        worst[precision] = deviation(lib.replay(rec.bus), rec.u)
    print(
        f"{scenario}:{variant}: {rec.ticks} ticks, double {worst['double']:.3g}, "
        f"float {worst['float']:.3g}"
    )
    assert worst["double"] <= DOUBLE_RTOL
    assert worst["float"] <= FLOAT_REPLAY_BOUND
