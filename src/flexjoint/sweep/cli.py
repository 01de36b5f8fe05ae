"""``flexjoint sweep FILE|NAME [--engine local|threads|processes|dask] [--scheduler ADDRESS] [--workers N]
[--out DIR] [--runs N] [--force] [--no-figures] [--quiet] [--durable] [--retry-failed]
[--json] [--allow-native]``."""

from __future__ import annotations

import json
import signal
import sys
from typing import Any

from flexjoint._util import add_command
from flexjoint.cli import USER_ERRORS, error_line, positive_int

__all__ = ["register", "main"]


_SWEEP = """run a Monte Carlo / design sweep over a scenario (resumable)

Run a sweep file or a shipped sweep (see `flexjoint list`). Finished runs are persisted
one by one in OUT/runs/; running the same command again resumes. Writes
OUT/results.parquet and OUT/figures/*.png.
"""


def register(subparsers: Any) -> None:
    """Add the ``sweep`` sub-command to the ``flexjoint`` parser."""
    p = add_command(subparsers, "sweep", main, _SWEEP)
    p.add_argument("sweep", metavar="FILE|NAME", help="a sweep TOML file or a shipped sweep name")
    p.add_argument(
        "--engine",
        choices=("local", "threads", "processes", "dask"),
        default="local",
        help="local (default): threads of this process, or worker processes when "
        "--allow-native lets compiled controllers run a user's shared object (a crash "
        "then costs one run, not the sweep); threads or processes to choose; dask: a "
        "Dask distributed cluster",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="Dask scheduler address (tcp://host:port); default: start a LocalCluster",
    )
    p.add_argument(
        "--workers",
        metavar="N",
        type=positive_int,
        default=None,
        help="threads or worker processes (default: every core)",
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        default=None,
        help="results folder (default: ./flexjoint-sweeps/NAME)",
    )
    p.add_argument(
        "--runs",
        metavar="N",
        type=positive_int,
        default=None,
        help="run count (overrides the sweep file's)",
    )
    p.add_argument("--no-figures", action="store_true", help="skip the summary figures")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument(
        "--retry-failed",
        action="store_true",
        help="run again the runs recorded as failed (e.g. after fixing their cause)",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="with a --runs below the runs OUT holds: write the table of the first N only",
    )
    p.add_argument(
        "--durable",
        action="store_true",
        help="fsync every run record (survives an OS crash, not only a kill)",
    )
    p.add_argument(
        "--json",
        action="store_true",
        help="end with one JSON object: runs, ok, diverged, failed, table, ...",
    )
    p.add_argument(
        "--allow-native",
        action="store_true",
        help='load and run the shared objects of compiled controllers (kind = "compiled", '
        "in the scenario or an override: native code); refused without it",
    )


def main(args: Any) -> int:
    """Run the sweep described by parsed ``args``; return the exit status."""
    from flexjoint.sweep.schema import load_sweep
    from flexjoint.sweep.study import run_sweep

    if args.scheduler is not None and args.engine != "dask":
        sys.stderr.write(
            "flexjoint sweep: error: --scheduler: given, expected only with --engine dask\n"
        )
        return 2
    try:
        spec = load_sweep(args.sweep)
        res = run_sweep(
            spec,
            args.out,
            engine=args.engine,
            workers=args.workers,
            scheduler=args.scheduler,
            runs=args.runs,
            progress=not args.quiet,
            figures=not args.no_figures,
            durable=args.durable,
            retry_failed=args.retry_failed,
            force=args.force,
            allow_native=args.allow_native,
        )
    except USER_ERRORS as e:
        sys.stderr.write(error_line("flexjoint sweep", e))
        return 2
    except KeyboardInterrupt as e:  # Ctrl-C, or SIGTERM (Interrupted): the table is written
        signum = int(getattr(e, "signum", signal.SIGINT))
        how = "" if signum == signal.SIGINT else f" ({signal.Signals(signum).name})"
        sys.stderr.write(
            f"flexjoint sweep: interrupted{how}; finished runs are saved, run the same "
            "command again to resume\n"
        )
        return 128 + signum
    if args.json:
        d = res.to_dict()
        print(json.dumps(d))
    else:
        print(
            f"{res.name}: {res.runs} runs ({res.ok} ok, {res.diverged} diverged, "
            f"{res.failed} failed; {res.computed} run now, {res.resumed} resumed) "
            f"in {res.elapsed_s:.1f} s -> {res.table}"
        )
        for f in res.figures:
            print(f"  figure: {f}")
    return 0
