"""Sweep throughput: runs per second of the kim2014-testbed scenario (full 45 s, all three
variants) under friction and inertia variations, on the local engine (threads, its
default since issue 19; the figures of docs/performance.md "Sweeps (issue 6)" are of the
process pool) with 1 and 2 workers and on a Dask LocalCluster of 2 worker processes
(loopback).

    .venv/bin/python benchmarks/bench_sweep.py            # 1000 runs per engine
    .venv/bin/python benchmarks/bench_sweep.py --runs 200 --json

Reported: wall time of ``run_sweep`` (draws, runs, persisting every record, the Parquet
table; no figures), runs/s, the 2-over-1 process speed-up (target >= 1.8) and Dask's
overhead against the 2-process local pool (target <= 20 %).  The Dask cluster is started
before the timed sweep (its start-up is reported separately).  The machine's load average
is printed: other work on the cores makes both ratios worse; ``mean run`` (time inside a
run, measured by the worker) and ``busy`` (share of the workers' wall time spent inside
runs) separate that contention from the engines' own overhead.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time

SWEEP = {
    "name": "bench-kim2014",
    "title": "kim2014-testbed under friction and inertia variations (benchmark)",
    "scenario": "kim2014-testbed",
    "seed": 1,
    "vary": [
        {
            "field": "friction.f_c",
            "also": ["friction.f_s"],
            "dist": "uniform",
            "low": -0.5,
            "high": 1.0,
            "mode": "relative",
        },
        {"field": "drive.B", "dist": "uniform", "low": -0.3, "high": 0.3, "mode": "relative"},
    ],
}


def timed(spec, out, runs, workers, **kw):
    from flexjoint.sweep import run_sweep

    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    res = run_sweep(
        spec,
        out,
        runs=runs,
        progress=False,
        figures=False,
        workers=None if "scheduler" in kw else workers,
        **kw,
    )
    wall = time.perf_counter() - t0
    assert res.runs == runs and res.computed == runs, res
    run_s = res.frame()["elapsed_s"]
    # busy: share of the workers' wall time spent inside runs (the rest: start-up,
    # scheduling, persisting); mean_run_s rises when other work competes for the cores
    return {
        "wall_s": round(wall, 2),
        "runs_per_s": round(runs / wall, 2),
        "mean_run_s": round(float(run_s.mean()), 4),
        "busy": round(float(run_s.sum()) / (wall * workers), 3),
        "ok": res.ok,
        "diverged": res.diverged,
        "failed": res.failed,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)

    from flexjoint.sweep import load_sweep

    spec = load_sweep(dict(SWEEP, runs=args.runs))
    tmp = tempfile.mkdtemp(prefix="bench-sweep-")
    out: dict = {"runs": args.runs, "cores": os.cpu_count(), "load_before": os.getloadavg()[0]}
    try:
        # warm-up (imports, scenario load) so that it is not charged to the first engine
        timed(spec, os.path.join(tmp, "warm"), 2, 1)
        # local first (threads; a process pool would fork warm workers: no Dask thread yet)
        out["local_1"] = timed(spec, os.path.join(tmp, "l1"), args.runs, 1)
        out["local_2"] = timed(spec, os.path.join(tmp, "l2"), args.runs, 2)
        from distributed import LocalCluster

        t0 = time.perf_counter()
        cluster = LocalCluster(
            n_workers=2,
            processes=True,
            threads_per_worker=1,
            host="127.0.0.1",
            dashboard_address=None,
        )
        out["dask_cluster_start_s"] = round(time.perf_counter() - t0, 2)
        try:
            out["dask_2"] = timed(
                spec,
                os.path.join(tmp, "d2"),
                args.runs,
                2,
                engine="dask",
                scheduler=cluster.scheduler_address,
            )
        finally:
            cluster.close()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    out["load_after"] = os.getloadavg()[0]
    out["speedup_2_over_1"] = round(out["local_1"]["wall_s"] / out["local_2"]["wall_s"], 3)
    out["dask_overhead"] = round(out["dask_2"]["wall_s"] / out["local_2"]["wall_s"] - 1.0, 3)
    if args.json:
        print(json.dumps(out))
    else:
        print(
            f"{args.runs} runs of kim2014-testbed (load average {out['load_before']:.2f} -> "
            f"{out['load_after']:.2f}, {out['cores']} cores)"
        )
        for k in ("local_1", "local_2", "dask_2"):
            r = out[k]
            print(
                f"  {k:8s} {r['wall_s']:8.2f} s  {r['runs_per_s']:7.2f} runs/s  "
                f"mean run {r['mean_run_s']:.3f} s  busy {100 * r['busy']:.1f} %  "
                f"(ok {r['ok']}, diverged {r['diverged']}, failed {r['failed']})"
            )
        print(f"  speed-up 2 over 1 process: {out['speedup_2_over_1']:.2f}x (target >= 1.8)")
        print(
            f"  Dask overhead vs local pool: {100 * out['dask_overhead']:+.1f} % (target <= 20 %); "
            f"cluster start {out['dask_cluster_start_s']:.1f} s, not included"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
