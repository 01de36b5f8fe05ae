"""Benchmark: the batched engine against the one-at-a-time engine (``batch_step_speedup``).

The 1-DOF testbed of :mod:`flexjoint.bench.fjr1` (LuGre friction, 500 Hz motor PD, the
pushing load on the link), 16 runs whose drive, friction and gains differ.  Each run is
stepped alone by its ``Simulator`` (``time_steps``), then the same 16 simulators are
stepped together by one ``BatchSimulator``; both on the calling thread, timed on its CPU
clock (:func:`time.thread_time`), side by side in one run.  The figure is the ratio of the
CPU time per run-step: one-at-a-time over batched.

``batch_step_speedup`` is the batched engine's default, exact mode (bit-identical to the
one-at-a-time engine; what ``simulate_batch`` and the sweeps run).  The testbed's first
5 s (the timed window) are at rest before the load arrives; ``*_moving`` keys time the same
runs with a sine reference under which every motor slides at up to about 0.13 rad/s, inside
the Stribeck band (where each lane and RK4 stage evaluates the exponential), in the exact
and the relaxed mode (``exact=False``: the Stribeck exponential by a vector exp).
"""

from __future__ import annotations

import time

from flexjoint.bench import fjr1
from flexjoint.bench._common import median_time

RUNS = 16  #: runs in the batch (four lane groups)


def _simulators(runs: int = RUNS, moving: bool = False):
    """The testbed's native simulators, one per run, with parameters moved run by run;
    ``moving``: with a sine reference (0.3 rad, 2 Hz) under which the motors slide."""
    from dataclasses import replace

    from flexjoint.models import Sine
    from flexjoint.sim.experiment import Experiment
    from flexjoint.sim.simulate import build_run

    sims = []
    for i in range(runs):
        tb = fjr1.TESTBED
        tb = replace(
            tb,
            drive=replace(tb.drive, B=2.0 + 0.04 * i),
            friction=replace(tb.friction, f_c=11.0 + 0.1 * i),
            pd=replace(tb.pd, Kc=45.0 + 0.5 * i),
        )
        setup = Experiment(
            duration=fjr1.DURATION,
            h=fjr1.H,
            external_torque_link=fjr1.external_torque(tb),
            log_every=fjr1.LOG_EVERY,
            seed=i,
            reference=Sine(0.3, 2.0) if moving else None,
        )
        built = build_run(fjr1.robot(tb), tb.pd, setup)
        sims.append(built.sim)
    return sims


def _ratio(sims, steps: int, repeats: int, exact: bool = True) -> tuple[float, float]:
    """CPU seconds per run-step of ``sims`` stepped alone and stepped in one batch."""
    from flexjoint import _core

    batch = _core.BatchSimulator(sims, exact=exact)

    def alone():
        for s in sims:
            s.time_steps(steps)

    one = median_time(alone, repeats, clock=time.thread_time) / (len(sims) * steps)
    together = median_time(lambda: batch.time_steps(steps), repeats, clock=time.thread_time)
    return one, together / (len(sims) * steps)


def bench(quick: bool = False) -> dict:
    """CPU time per run-step of the one-at-a-time and the batched engine, and their ratio."""
    from flexjoint import _core

    steps = 5_000 if quick else 50_000  # 0.5 s / 5 s simulated per run
    repeats = 1 if quick else 3
    sims = _simulators()
    one, together = _ratio(sims, steps, repeats)
    moving = _simulators(moving=True)
    one_m, together_m = _ratio(moving, steps, repeats)
    _, relaxed_m = _ratio(moving, steps, repeats, exact=False)
    return {
        "batch_runs": len(sims),
        "batch_vectorised": bool(_core.BatchSimulator(sims).vectorised),
        "batch_simd": str(_core.batch_simd_path()),
        "batch_exact_exp": str(_core.batch_exp_path()),
        "batch_step_cpu_ns": together * 1e9,
        "single_step_cpu_ns": one * 1e9,
        "batch_step_speedup": one / together,
        "single_step_cpu_ns_moving": one_m * 1e9,
        "batch_step_cpu_ns_moving": together_m * 1e9,
        "batch_step_speedup_moving": one_m / together_m,
        "batch_step_cpu_ns_moving_relaxed": relaxed_m * 1e9,
        "batch_step_speedup_moving_relaxed": one_m / relaxed_m,
    }


#: (bench key, shipped scenario, runs): the sweeps timed by :func:`sweep_rates`
SWEEPS = (
    ("sweep_runs_per_core_s_kim", "kim2014-testbed", 8),
    ("sweep_runs_per_core_s_letien7dof", "letien-7dof", 2),
)


def sweep_rate(scenario: str, runs: int, workers: int = 2, engine: str = "local") -> float | None:
    """Runs per CPU-second of a sweep of the whole shipped ``scenario`` (every variant,
    metrics and claims) on a local ``engine`` (``local``: threads for a shipped scenario;
    ``threads`` or ``processes``): ``runs`` runs that differ in the scenario's noise
    seed, after a one-run warm-up, CPU time of this process (all its threads) and of its
    worker processes.  ``None`` when the workers' CPU time cannot be counted (processes
    are this process's children only when it forks them, from a single thread)."""
    import os
    import resource
    import tempfile
    import threading

    from flexjoint.sweep import load_sweep, run_sweep
    from flexjoint.sweep.engines import local_engine

    ran = local_engine(custom_runner=False, allow_native=False) if engine == "local" else engine
    if ran == "processes" and threading.active_count() != 1:
        return None
    spec = load_sweep(
        {
            "name": f"bench-{scenario}",
            "scenario": scenario,
            "seed": 1,
            "vary": [{"field": "seed", "grid": list(range(runs))}],
        }
    )
    me, kids = resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN  # (SELF: every thread)

    def cpu() -> float:
        return sum(r.ru_utime + r.ru_stime for r in map(resource.getrusage, (me, kids)))

    with tempfile.TemporaryDirectory(prefix="flexjoint-bench-sweep-") as out:
        # warm-up (not timed): the first sweep of a process pays its imports and the
        # scenario's first load and designs, which its threads share and the forked
        # workers inherit
        run_sweep(
            spec,
            os.path.join(out, "warm"),
            runs=1,
            workers=1,
            engine=ran,
            progress=False,
            figures=False,
        )
        t0 = cpu()
        res = run_sweep(
            spec,
            os.path.join(out, "timed"),
            workers=workers,
            engine=ran,
            progress=False,
            figures=False,
        )
        used = cpu() - t0
    if res.engine != ran:
        return None
    return res.computed / used if used > 0 and res.computed == runs else None


def sweep_rates(quick: bool = False) -> dict:
    """:data:`SWEEPS`' runs per CPU-second (``quick``: the 1-DOF sweep only)."""
    out: dict = {}
    for key, scenario, runs in SWEEPS:
        if quick and scenario != "kim2014-testbed":
            out[key] = None
            continue
        out[key] = sweep_rate(scenario, 2 if quick else runs)
    return out
