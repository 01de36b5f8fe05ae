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
    for key in ("batch_step_cpu_ns", "single_step_cpu_ns", "batch_step_speedup"):
        assert math.isfinite(r[key]) and r[key] > 0, key
    assert math.isclose(
        r["batch_step_speedup"], r["single_step_cpu_ns"] / r["batch_step_cpu_ns"], rel_tol=1e-12
    )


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
