"""Designed = simulated = exported: every shipped scenario's controller, generated as C,
compiled as a shared object and run by the simulator through function pointers
(flexjoint.sim.CompiledController), gives the native block's closed loop to 1e-12
relative in double precision.  Single precision is measured and bounded."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from fj_export_helpers import SCENARIO_VARIANTS, need, prefix_of

from flexjoint.export import export_c, toolchain
from flexjoint.scenarios import build, load
from flexjoint.scenarios.runner import run_variant
from flexjoint.sim import CompiledController

SETPOINT = ("theta_d", "dtheta_d", "ddtheta_d", "tau_d", "dtau_d")
SERIES = ("theta", "dtheta", "q", "u", "tau_s")


def _deviation(ref, got) -> float:
    """Largest |difference| over the series, relative to each series' largest |value|."""
    worst = 0.0
    for k in SERIES:
        a, b = getattr(ref, k), getattr(got, k)
        assert a.shape == b.shape, k
        worst = max(worst, float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(a))), 1e-300)))
    return worst


def _closed_loop(tmp_path: Path, scenario: str, variant: str, precision: str) -> tuple:
    cc = need("gcc")
    sc = load(scenario)
    var = sc.model.variants[sc.variants.index(variant)]
    rb = build.robot(sc)
    specs = build.controllers(sc, var)
    prefix = prefix_of(scenario, variant)
    files = export_c(
        specs if len(specs) > 1 else specs[0],
        rb,
        tmp_path,
        precision=precision,
        prefix=prefix,
        h=sc.model.h,
    )
    src = [f for f in files if f.suffix == ".c" and not f.stem.endswith("_test")]
    so = toolchain.compile_c(
        cc, src, tmp_path / f"lib{prefix}.so", flags=["-O2", "-fPIC", "-shared"]
    )
    inner = specs[-1]
    needed = tuple(c for c in inner.build(rb).reads if c in SETPOINT)
    ref, _ = run_variant(sc, variant)
    sc.derived["controllers"][variant] = [
        *specs[:-1],
        CompiledController(library=str(so), prefix=prefix, reads=needed),
    ]
    got, _ = run_variant(sc, variant)
    assert got.meta["blocks"][-1] == "compiled"
    return ref, got


@pytest.mark.parametrize(
    ("scenario", "variant"), SCENARIO_VARIANTS, ids=[f"{s}:{v}" for s, v in SCENARIO_VARIANTS]
)
def test_double_equals_the_native_closed_loop(tmp_path, scenario, variant):
    ref, got = _closed_loop(tmp_path, scenario, variant, "double")
    assert not ref.diverged and not got.diverged
    assert _deviation(ref, got) <= 1e-12


#: measured float deviations (docs/export.md); the bound is a regression guard
FLOAT_CASES = [
    ("kim2014-testbed", "dob"),
    ("leejung-onewheel", "dob-q31"),
    ("letien-ptp", "c5-observer"),
]


@pytest.mark.parametrize(
    ("scenario", "variant"), FLOAT_CASES, ids=[f"{s}:{v}" for s, v in FLOAT_CASES]
)
def test_float_deviation_is_small(tmp_path, scenario, variant, record_property):
    ref, got = _closed_loop(tmp_path, scenario, variant, "float")
    dev = _deviation(ref, got)
    record_property("float_deviation", dev)
    (tmp_path / "deviation.json").write_text(json.dumps({"deviation": dev}))
    assert not got.diverged
    assert 1e-12 < dev < 1e-2, dev  # single precision: visible, and small
