"""Benchmarks of the native engine and the ``flexjoint bench`` command.

Four measurements, each a ratio measured side by side in one run (timing a shared,
noisy machine in absolute terms says little):

1. :mod:`~flexjoint.bench.fjr1`: the 1-DOF testbed of Kim & Chung (30 s, RK4 at 10 kHz,
   LuGre, 500 Hz motor PD) against plain-Python/SciPy implementations of the same model
   (:mod:`~flexjoint.bench.python_baseline`).  ``fjr1_speedup_vs_python`` is against a
   ``solve_ivp`` prototype run at the tolerance that reaches the engine's accuracy
   (method and tolerance searched); ``fjr1_speedup_vs_python_loop`` against a scalar
   Python RK4 loop at the same step; ``fjr1_speedup_vs_numpy_loop`` and
   ``fjr1_speedup_vs_solve_ivp`` (RK45, rtol 1e-8, fixed) are context;
2. :mod:`~flexjoint.bench.panda`: the 7-DOF Panda with LuGre friction: cost of one
   physics step over one call of Pinocchio's ABA (the yardstick; the engine itself runs
   flexjoint's revolute-tree dynamics, timed alongside), and the real-time factor;
3. :mod:`~flexjoint.bench.mujoco_fjr`: flexjoint against MuJoCo on the same
   flexible-joint Panda, at equal accuracy and at the same step;
4. :mod:`~flexjoint.bench.ticks`: wall time of single controller ticks;
5. :mod:`~flexjoint.bench.export_bench`: the generated C code's tick against the native
   block's, and its Cortex-M4F code and state sizes;
6. :mod:`~flexjoint.bench.batch`: the batched engine's step per run against the
   one-at-a-time step (CPU time, side by side), and the runs per CPU-second of whole-
   scenario sweeps on the local engine.
7. :mod:`~flexjoint.bench.c_loop`: the engine's one-at-a-time step on the 1-DOF testbed
   against a hand-written C loop of the same arithmetic (compiled here; the final states
   must agree bit for bit): ``engine_over_c_loop``.

``flexjoint bench [--quick] [--json]`` runs them all; ``--json`` prints one JSON object
on stdout (progress goes to stderr).  :func:`run_all` returns the same dictionary.
"""

from __future__ import annotations

import importlib
import json
import os
import platform
import sys
import time
from typing import Any

from flexjoint._util import add_command, jsonable
from flexjoint.bench._common import finite_or_none, progress

__all__ = ["run_all", "register", "verdicts", "failed_targets", "HEADLINE_KEYS", "TARGETS"]

#: keys that every report has (a value may be null when a part could not run)
HEADLINE_KEYS = (
    "fjr1_wall_s",
    "fjr1_cpu_s",
    "fjr1_speedup_vs_python",
    "panda_aba_us",
    "panda_native_fd_us",
    "panda_step_over_aba",
    "panda_rk4_step_over_aba",
    "panda_step_over_native_fd",
    "panda_rk4_step_over_native_fd",
    "panda_realtime_factor",
    "panda_realtime_factor_cpu",
    "mujoco_speedup",
    "mujoco_speedup_same_step",
    "tick_median_us",
    "tick_p999_us",
    "engine_over_c_loop",
)

#: target of each headline figure: (key, comparison, bound).  The 1-DOF target is 40x a
#: SciPy prototype at equal accuracy (the old 500x would need 5-13 ns a step: see
#: docs/performance.md).  Every target is a ratio, a size or a CPU time (``*_cpu*``: the
#: simulating thread's CPU time), never an absolute wall time, which a shared, loaded
#: machine stretches; the wall-time figures stay in the report for information.
TARGETS = (
    ("fjr1_speedup_vs_python", ">=", 40.0),
    ("fjr1_cpu_s", "<", 0.050),
    ("panda_step_over_aba", "<=", 1.5),
    ("panda_rk4_step_over_aba", "<=", 5.0),
    ("panda_realtime_factor_cpu", ">=", 20.0),
    ("mujoco_speedup", ">=", 2.0),
    ("engine_over_c_loop", "<=", 1.3),
    ("export_kim32_tick_ratio", "<=", 1.0),
    ("export_letien5_7dof_tick_ratio", "<=", 1.0),
    ("export_kim32_m4_text_bytes", "<=", 1024),
    ("export_kim32_m4_state_bytes", "<=", 64),
    ("batch_step_speedup", ">=", 4.0),
    ("sweep_runs_per_core_s_kim", ">=", 20.0),
    ("sweep_runs_per_core_s_letien7dof", ">=", 10.0),
)


def _clean(obj):
    """JSON-safe copy: non-finite floats become null, other objects a number or null."""
    return jsonable(obj, other=finite_or_none)


def verdicts(report: dict) -> dict:
    """PASS / FAIL (or n/a) of each target; with ``report["quick"]`` the figures are rough
    and each verdict says so."""
    out = {}
    rough = " [quick run: rough]" if report.get("quick") else ""
    for key, op, bound in TARGETS:
        v = report.get(key)
        if v is None:
            out[key] = "n/a"
            continue
        ok = {"<": v < bound, "<=": v <= bound, ">=": v >= bound}[op]
        out[key] = (
            f"PASS ({v:.4g} {op} {bound:g}){rough}"
            if ok
            else f"FAIL ({v:.4g}, target {op} {bound:g}){rough}"
        )
    return out


def failed_targets(report: dict) -> list[str]:
    """The targets a full (not ``--quick``) run missed."""
    if report.get("quick"):
        return []
    return [k for k, v in report.get("verdicts", {}).items() if str(v).startswith("FAIL")]


#: the benchmarks after the 1-DOF baselines, in order: (module of flexjoint.bench, its
#: progress line); each module's ``bench(quick=...)`` returns its report keys
_SUITES = (
    ("c_loop", "fjr1: the engine's step against a hand-written C loop of the same arithmetic"),
    ("panda", "panda: step cost and real-time factor"),
    ("mujoco_fjr", "mujoco: comparison on the flexible-joint Panda"),
    ("ticks", "ticks: controller tick timing"),
    ("export_bench", "export: generated C against the native blocks"),
    ("batch", "batch: batched engine against one run at a time; sweep runs per CPU-second"),
)


def run_all(quick: bool = False) -> dict:
    """Run every benchmark; ``quick`` shortens each to a few seconds in total (for
    tests: the figures are then rough)."""
    from flexjoint.bench import fjr1, python_baseline

    t_start = time.perf_counter()
    report: dict = {
        "quick": bool(quick),
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
    }
    progress("fjr1: native engine, 30 s simulated")
    report.update(fjr1.bench(repeats=3 if quick else 7))
    progress("fjr1: plain-Python baseline")
    base = python_baseline.bench(sim_seconds=0.1 if quick else 1.0)
    report.update(base)
    # the scalar RK4 loop (same discrete model as the engine, agrees to 1e-16)
    report["fjr1_speedup_vs_python_loop"] = (
        base["python_baseline_wall_30s_scaled"] / report["fjr1_wall_s"]
    )
    report.update(python_baseline.agreement(duration=6.0 if not quick else 5.5))
    # the headline: a solve_ivp prototype at the engine's accuracy (h = 1e-4 s)
    progress("fjr1: solve_ivp prototype at the engine's accuracy (method/tolerance search)")
    if quick:
        eq = python_baseline.equal_accuracy(
            window=(5.0, 7.0), methods=("RK45", "LSODA"), tols=(1e-6, 1e-9, 1e-11), full_run=False
        )
    else:
        eq = python_baseline.equal_accuracy()
    report.update(eq)
    if eq.get("scipy_equal_accuracy_speedup"):  # engine timed next to the SciPy run
        report["fjr1_speedup_vs_python"] = eq["scipy_equal_accuracy_speedup"]
    elif eq.get("scipy_equal_accuracy_wall_30s_scaled"):
        report["fjr1_speedup_vs_python"] = (
            eq["scipy_equal_accuracy_wall_30s_scaled"] / report["fjr1_wall_s"]
        )
    if not quick:
        progress("fjr1: numpy-array and solve_ivp prototypes (context)")
        var = python_baseline.bench_variants(sim_seconds=0.2)
        report.update(var)
        report["fjr1_speedup_vs_numpy_loop"] = (
            var["python_numpy_wall_30s_scaled"] / report["fjr1_wall_s"]
        )
        report["fjr1_speedup_vs_solve_ivp"] = (
            var["python_scipy_solve_ivp_wall_30s_scaled"] / report["fjr1_wall_s"]
        )
    for name, what in _SUITES:
        progress(what)
        report.update(importlib.import_module(f"flexjoint.bench.{name}").bench(quick=quick))
    from flexjoint.bench import batch

    report.update(batch.sweep_rates(quick=quick))
    report["verdicts"] = verdicts(report)
    report["bench_wall_s"] = time.perf_counter() - t_start
    for k in HEADLINE_KEYS:
        report.setdefault(k, None)
    return _clean(report)


def _summary(report: dict) -> str:
    lines = ["flexjoint benchmarks" + (" (quick)" if report.get("quick") else "")]
    fmt = lambda v: "null" if v is None else (f"{v:.4g}" if isinstance(v, float) else str(v))  # noqa: E731
    for k in HEADLINE_KEYS:
        lines.append(f"  {k:28s} {fmt(report.get(k))}")
    lines.append("  steps found at equal accuracy (MuJoCo comparison):")
    for k, v in (report.get("mujoco_steps") or {}).items():
        lines.append(f"    {k:28s} " + ("none" if v is None else f"h = {v['h_s']:.3g} s"))
    lines.append("  targets:")
    for k, v in report.get("verdicts", {}).items():
        lines.append(f"    {k:28s} {v}")
    return "\n".join(lines)


def _cmd(args) -> int:
    """Run the benchmarks in a scratch folder (MuJoCo writes MUJOCO_LOG.TXT into the
    working directory), with what C code prints and Python's warnings collected into the
    report's ``"log"`` instead of on stdout/stderr; stderr carries the progress lines."""
    import tempfile
    import warnings

    cwd = os.getcwd()
    sys.stdout.flush()
    saved = os.dup(1)
    with tempfile.TemporaryDirectory(prefix="flexjoint-bench-") as scratch:
        log_path = os.path.join(scratch, "native-output.txt")
        log_fd = os.open(log_path, os.O_WRONLY | os.O_CREAT, 0o600)
        os.dup2(log_fd, 1)
        os.close(log_fd)
        os.chdir(scratch)
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                report = run_all(quick=args.quick)
        finally:
            sys.stdout.flush()
            os.dup2(saved, 1)
            os.close(saved)
            os.chdir(cwd)
        log = [f"{w.category.__name__}: {w.message}" for w in caught]
        for name in sorted(os.listdir(scratch)):  # native output, MUJOCO_LOG.TXT, ...
            with open(os.path.join(scratch, name), errors="replace") as f:
                log += [f"{name}: {ln.rstrip()}" for ln in f if ln.strip()]
    report["log"] = log
    if args.json:
        sys.stdout.write(json.dumps(report) + "\n")
    else:
        sys.stdout.write(_summary(report) + "\n")
    failed = failed_targets(report)
    if failed:
        sys.stderr.write(f"flexjoint bench: targets missed: {', '.join(failed)}\n")
        return 1
    return 0


_BENCH = """run the performance benchmarks

Time the native engine: the 1-DOF testbed against plain Python, the 7-DOF Panda against
native ABA, flexjoint against MuJoCo at equal accuracy, and single controller ticks.
Exit status 1 when a full run misses a target.
"""


def register(subparsers: Any) -> None:
    """Add ``flexjoint bench [--quick] [--json]`` to the CLI."""
    p = add_command(subparsers, "bench", _cmd, _BENCH)
    p.add_argument(
        "--quick",
        action="store_true",
        help="short runs (a few seconds, rough figures; targets reported, not enforced)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
