"""The generated-code benchmark (flexjoint.bench.export_bench): its keys are finite, the
per-tick ratios are measured against the native blocks in the same run, and the Cortex-M4F
sizes of the Kim 3-2 DOB meet their targets."""

from __future__ import annotations

import math

import pytest

from flexjoint.bench import TARGETS, export_bench
from flexjoint.export import toolchain


def test_export_bench_quick():
    for tool in ("gcc", "arm-none-eabi-gcc", "arm-none-eabi-size"):
        try:
            toolchain.find(tool)
        except toolchain.ToolMissing as e:
            pytest.fail(str(e), pytrace=False)
    r = export_bench.bench(quick=True)
    assert "export_error" not in r
    for key in export_bench.CASES:
        for k in ("tick_ns", "native_tick_ns", "tick_ratio", "batch_tick_ns"):
            v = r[f"export_{key}_{k}"]
            assert isinstance(v, float) and math.isfinite(v) and v > 0, (key, k, v)
        assert r[f"export_{key}_tick_ratio"] == pytest.approx(
            r[f"export_{key}_tick_ns"] / r[f"export_{key}_native_tick_ns"]
        )
    assert 0 < r["export_kim32_m4_text_bytes"] <= 1024
    assert 0 < r["export_kim32_m4_state_bytes"] <= 64
    assert r["export_letien5_7dof_m4_state_bytes"] > r["export_kim32_m4_state_bytes"]
    assert {k for k, _, _ in TARGETS} >= {
        "export_kim32_tick_ratio",
        "export_letien5_7dof_tick_ratio",
        "export_kim32_m4_text_bytes",
        "export_kim32_m4_state_bytes",
    }
