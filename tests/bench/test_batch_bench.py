"""The batched-engine benchmark (flexjoint.bench.batch): finite CPU-time figures, its
targets registered, and a sweep rate that counts the workers' CPU time."""

from __future__ import annotations

import math
import threading

from flexjoint.bench import TARGETS, batch


def test_batch_bench_quick_reports_a_ratio_of_cpu_times():
    r = batch.bench(quick=True)
    assert r["batch_runs"] == batch.RUNS
    assert r["batch_vectorised"] is True  # the 1-DOF testbed runs in SIMD lanes
    assert r["batch_simd"] in {"avx2", "generic"}
    assert r["batch_exact_exp"] in {"vector", "libm"}
    for key in ("batch_step_cpu_ns", "single_step_cpu_ns", "batch_step_speedup"):
        assert math.isfinite(r[key]) and r[key] > 0, key
    assert math.isclose(
        r["batch_step_speedup"], r["single_step_cpu_ns"] / r["batch_step_cpu_ns"], rel_tol=1e-12
    )
    for mode in ("moving", "moving_relaxed"):
        assert math.isclose(
            r[f"batch_step_speedup_{mode}"],
            r["single_step_cpu_ns_moving"] / r[f"batch_step_cpu_ns_{mode}"],
            rel_tol=1e-12,
        )


def test_the_timed_window_is_at_rest_and_the_moving_one_slides():
    # the testbed's first 5 s are before its load: every state stays 0; the sine
    # reference of the moving runs makes the motors slide past v_s = 0.05 rad/s
    rest, moving = batch._simulators(2), batch._simulators(2, moving=True)
    speeds = []
    for s in moving:
        s.reset()
        for _ in range(2000):
            s.step()
            speeds.append(abs(float(s.state[3])))
    assert max(speeds) > 0.05
    for s in rest:
        s.time_steps(2000)
        assert not s.state.any()


def test_batch_targets_are_the_issue_s():
    assert ("batch_step_speedup", ">=", 4.0) in TARGETS
    assert ("sweep_runs_per_core_s_kim", ">=", 20.0) in TARGETS
    assert ("sweep_runs_per_core_s_letien7dof", ">=", 10.0) in TARGETS


def test_sweep_rate_counts_the_runs_over_every_process_cpu_time():
    rate = batch.sweep_rate("kim2014-testbed", 1, workers=1, engine="processes")
    if threading.active_count() != 1:  # workers not forked from here: not countable
        assert rate is None
        return
    # one whole kim2014-testbed run (three variants of 45 s) costs well over 10 ms and
    # well under 100 s of CPU time
    assert rate is not None and 0.01 < rate < 100.0


def test_sweep_rate_on_threads_counts_every_thread_also_beside_other_threads():
    # (the process's CPU time covers its threads: countable whatever else runs)
    stop = threading.Event()
    other = threading.Thread(target=stop.wait, daemon=True)
    other.start()
    try:
        rate = batch.sweep_rate("kim2014-testbed", 2, workers=2)  # local: threads
        assert batch.sweep_rate("kim2014-testbed", 1, workers=1, engine="processes") is None
    finally:
        stop.set()
    assert rate is not None and 0.01 < rate < 100.0
