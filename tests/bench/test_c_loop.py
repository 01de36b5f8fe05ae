"""The hand-written C loop of the 1-DOF testbed (flexjoint.bench.c_loop): it computes the
engine's numbers bit for bit, so that ``engine_over_c_loop`` compares the same work.  No
timing is asserted (only that the figures exist)."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from flexjoint.bench import HEADLINE_KEYS, TARGETS, c_loop, fjr1, verdicts
from flexjoint.export import toolchain

TB = fjr1.TESTBED
# the testbed with both load pulses (ramps up, hold, ramps down) inside a 0.4 s run
EARLY = replace(TB, ramp=0.03, pulses=((0.05, 0.15, 1.0), (0.22, 0.3, -1.0)))


@pytest.fixture(scope="module")
def exe(tmp_path_factory):
    try:
        toolchain.find("gcc")
    except toolchain.ToolMissing as e:
        pytest.fail(str(e), pytrace=False)
    return c_loop.build(tmp_path_factory.mktemp("c-loop"))


def _hex(state):
    return {k: float(v).hex() for k, v in state.items()}


@pytest.mark.parametrize(
    "tb, duration",
    [
        (EARLY, 0.4),  # stick, both load pulses and their ramps, release
        (fjr1.TESTBED, 5.6),  # the bench's testbed: rest, then the first ramp from 5 s
        # no Stribeck
        (replace(TB, friction=replace(TB.friction, f_s=TB.friction.f_c), load=40.0, ramp=0.0), 5.3),
    ],
)
def test_c_loop_equals_engine_bit_for_bit(exe, tb, duration):
    ref, c_step = c_loop.c_loop(exe, duration, tb)
    got, e_step = c_loop.engine(duration, tb)
    assert _hex(got) == _hex(ref)
    assert set(ref) == set(c_loop.STATE)
    # the run moved the motor and the bristles (an all-zero state would match trivially)
    assert abs(ref["theta"]) > 1e-6 and abs(ref["z"]) > 1e-9
    assert c_step > 0 and e_step > 0


def test_comparison_tells_different_arithmetic_apart(exe):
    # one parameter off by one ulp in the C loop's input: the final states differ
    tb = replace(EARLY, pd=replace(EARLY.pd, Kc=math.nextafter(EARLY.pd.Kc, math.inf)))
    ref, _ = c_loop.c_loop(exe, 0.4, tb)
    got, _ = c_loop.engine(0.4, EARLY)
    assert _hex(got) != _hex(ref)


def test_loop_arguments_carry_every_digit():
    args = c_loop.loop_args(0.4, replace(EARLY, drive=replace(EARLY.drive, D=17.000000000000004)))
    assert args[:3] == ["4000", "20", "1"]
    assert float.fromhex(args[3 + 4]) == 17.000000000000004  # h, J, B, K, D
    assert args[3 + 14] == "2"  # two pulses follow
    assert len(args) == 3 + 14 + 1 + 2 * 4


def test_bench_reports_the_ratio_and_its_target():
    r = c_loop.bench(quick=True)
    assert "c_loop_error" not in r, r.get("c_loop_error")
    assert r["c_loop_bit_identical"] is True
    for k in ("engine_over_c_loop", "c_loop_ns_per_step", "engine_cpu_ns_per_step"):
        assert isinstance(r[k], float) and math.isfinite(r[k]) and r[k] > 0, (k, r[k])
    assert r["engine_over_c_loop"] == pytest.approx(
        r["engine_cpu_ns_per_step"] / r["c_loop_ns_per_step"]
    )
    assert ("engine_over_c_loop", "<=", 1.3) in TARGETS
    assert "engine_over_c_loop" in HEADLINE_KEYS
    assert verdicts({"engine_over_c_loop": 1.31})["engine_over_c_loop"].startswith("FAIL")
    assert verdicts({"engine_over_c_loop": 1.29})["engine_over_c_loop"].startswith("PASS")


def test_bench_without_a_compiler_says_what_to_install(monkeypatch):
    def missing(tool):
        raise toolchain.ToolMissing(f"{tool}: not found, expected it installed")

    monkeypatch.setattr(toolchain, "find", missing)
    r = c_loop.bench(quick=True)
    assert r["engine_over_c_loop"] is None
    assert "gcc: not found" in r["c_loop_error"]


def test_the_benchmark_programs_share_one_timing_header(tmp_path):
    """fjr1_loop.c and the generated code's harness read the clock and sort the times
    with the functions of one header, written next to each program."""
    from importlib import resources

    from flexjoint.bench._common import write_c_sources
    from flexjoint.bench.export_bench import harness_source

    loop = resources.files("flexjoint.bench").joinpath("fjr1_loop.c").read_text()
    harness = harness_source("kim32", ("theta", "q"), 1)
    write_c_sources(tmp_path, {"loop.c": loop, "harness.c": harness})
    header = (tmp_path / "fj_timing.h").read_text()
    assert "clock_gettime" in header and "fj_cmp_double" in header
    for name in ("loop.c", "harness.c"):
        text = (tmp_path / name).read_text()
        assert '#include "fj_timing.h"' in text
        assert "clock_gettime" not in text and "fj_clock_ns(" in text and "fj_cmp_double" in text
