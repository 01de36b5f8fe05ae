"""The benchmark command runs and reports finite figures; the flexjoint and MuJoCo models
of the comparison have the same dynamics (a correctness test of the comparison)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest


def _positive(v):
    return isinstance(v, (int, float)) and math.isfinite(v) and v > 0


@pytest.fixture(scope="module")
def bench_cwd(tmp_path_factory):
    """An empty working directory for the bench run (it must stay empty)."""
    return tmp_path_factory.mktemp("bench-cwd")


@pytest.fixture(scope="module")
def report(bench_cwd):
    out = subprocess.run(
        [sys.executable, "-m", "flexjoint.cli", "bench", "--quick", "--json"],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=bench_cwd,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    # stderr carries the progress lines only (MuJoCo's warnings are counted in the report)
    stray = [ln for ln in out.stderr.splitlines() if ln.strip() and not ln.startswith("[bench]")]
    assert not stray, stray[:5]
    lines = [ln for ln in out.stdout.splitlines() if ln.strip()]
    assert len(lines) == 1, out.stdout[-2000:]  # one JSON object, nothing else on stdout
    return json.loads(lines[0])


def test_headline_keys_finite_positive(report):
    keys = [
        "fjr1_wall_s",
        "fjr1_cpu_s",
        "fjr1_speedup_vs_python",
        "panda_step_over_aba",
        "panda_rk4_step_over_aba",
        "panda_realtime_factor",
        "panda_realtime_factor_cpu",
        "tick_median_us",
        "tick_p999_us",
        "panda_10khz_step_over_aba",
        "panda_10khz_realtime_factor",
    ]
    for k in keys:
        assert _positive(report[k]), (k, report.get(k))
    assert report["tick_p999_us"] >= report["tick_median_us"]
    assert "Hz" in report["tick_controller"]


def test_mujoco_figures(report):
    pytest.importorskip("mujoco")
    for k in ("mujoco_speedup", "mujoco_speedup_same_step", "mujoco_speedup_same_step_rk4"):
        assert _positive(report[k]), (k, report.get(k))
    steps = report["mujoco_steps"]
    assert set(steps) == {
        "flexjoint_rk4",
        "flexjoint_semi_implicit",
        "mujoco_Euler",
        "mujoco_implicitfast",
        "mujoco_RK4",
    }
    for k, v in steps.items():
        assert v is not None, k
        assert _positive(v["h_s"]) and v["error_rad"] <= report["mujoco_accuracy_tol_rad"]
    # the reference is meaningful: MuJoCo's fine RK4 lands on it
    assert report["mujoco_rk4_fine_vs_reference_rad"] < 1e-6
    assert report["mujoco_rk4_fine_warnings"] == 0


def test_python_baseline_is_the_same_model(report):
    # the plain-Python loop and the engine integrate the same testbed
    assert report["baseline_vs_engine_theta"] < 1e-8
    assert report["baseline_vs_engine_q"] < 1e-8


def test_flexjoint_and_mujoco_dynamics_agree():
    pytest.importorskip("mujoco")
    pytest.importorskip("pinocchio")
    from flexjoint.bench import mujoco_fjr

    for seed_state in (None, (np.linspace(-0.5, 0.5, 7), np.linspace(1.0, -1.0, 7))):
        if seed_state is None:
            a = mujoco_fjr.dynamics_agreement()
        else:
            a = mujoco_fjr.dynamics_agreement(*seed_state)
        # rotor bodies of 1e-7 kg are the only modelling difference
        assert a["mass_matrix_rel"] < 1e-6, a
        assert a["bias_rel"] < 1e-6, a
        assert a["rotor_inertia_rel"] < 1e-8, a
        assert a["ddq_rel"] < 1e-6, a
        assert a["ddtheta_rel"] < 1e-6, a


def test_flexjoint_and_mujoco_trajectories_agree():
    pytest.importorskip("mujoco")
    from flexjoint.bench import mujoco_fjr

    T = 0.1
    fj = mujoco_fjr.flexjoint_trajectory(20000, "rk4", T)
    mj, warnings = mujoco_fjr.mujoco_trajectory(20000, "RK4", T)
    assert warnings == 0
    motion = np.max(np.abs(fj - fj[0]))
    assert motion > 0.05  # the scenario moves
    assert np.max(np.abs(fj - mj)) < 1e-6 * max(1.0, motion) * 10


def test_scipy_baseline_reaches_the_engine_accuracy(report):
    # the headline Python baseline is solve_ivp at a tolerance that reaches the engine's
    # accuracy (RK4, h = 1e-4 s) on the same metric against the same tight reference
    best = report["scipy_equal_accuracy_best"]
    assert best is not None and best["method"] in ("RK45", "LSODA")
    assert (
        report["scipy_equal_accuracy_theta_error_rad"] <= report["engine_rk4_1e-4_theta_error_rad"]
    )
    # the reference resolves the engine's error: ten times finer steps, a much smaller
    # error (RK4 with the load evaluated at the stage times)
    assert (
        report["engine_rk4_1e-5_theta_error_window_rad"]
        < 0.1 * report["engine_rk4_1e-4_theta_error_window_rad"]
    )
    assert _positive(report["fjr1_speedup_vs_python_loop"])
    assert report["fjr1_speedup_vs_python"] == pytest.approx(
        report["scipy_equal_accuracy_wall_30s_scaled"] / report["fjr1_wall_s"]
    )


def test_quick_run_keeps_the_working_directory_clean(report, bench_cwd):
    assert list(bench_cwd.iterdir()) == []  # no MUJOCO_LOG.TXT or other droppings
    assert isinstance(report["log"], list)
    assert all("[quick run: rough]" in v for v in report["verdicts"].values() if v != "n/a")


def test_verdicts_and_failed_targets():
    from flexjoint.bench import TARGETS, failed_targets, verdicts

    assert ("fjr1_speedup_vs_python", ">=", 40.0) in TARGETS
    good = {"fjr1_speedup_vs_python": 48.0, "fjr1_cpu_s": 0.041, "quick": False}
    v = verdicts(good)
    assert v["fjr1_speedup_vs_python"].startswith("PASS (48 >= 40)")
    assert v["panda_step_over_aba"] == "n/a"
    assert failed_targets({**good, "verdicts": v}) == []
    bad = {**good, "fjr1_speedup_vs_python": 30.0}
    bad["verdicts"] = verdicts(bad)
    assert failed_targets(bad) == ["fjr1_speedup_vs_python"]
    assert failed_targets({**bad, "quick": True}) == []
    # a loaded machine stretches the wall time: it is reported, never judged
    slow_wall = {**good, "fjr1_wall_s": 9.0, "panda_realtime_factor": 0.1}
    assert failed_targets({**slow_wall, "verdicts": verdicts(slow_wall)}) == []
    assert all("wall" not in key for key, _, _ in TARGETS)
    assert not any(key.endswith("realtime_factor") for key, _, _ in TARGETS)
