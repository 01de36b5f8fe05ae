"""``flexjoint list``, ``flexjoint run FILE|NAME``, ``flexjoint reproduce [ID ...]``."""

from __future__ import annotations

import json
import os
import shutil
import sys
import time
from pathlib import Path

from flexjoint._io import FORCE_HELP
from flexjoint.cli import positive_int

__all__ = ["register"]


def register(subparsers) -> None:
    p = subparsers.add_parser("list", help="list the shipped scenarios (and sweeps)")
    p.set_defaults(func=cmd_list)

    p = subparsers.add_parser("run", help="run one scenario (a shipped name or a TOML file)")
    p.add_argument("scenario", metavar="FILE|NAME")
    p.add_argument("--out", default=None, help="run directory (default results/<name>)")
    p.add_argument(
        "--variant", action="append", default=None, help="run only this variant (repeatable)"
    )
    p.add_argument(
        "--strict",
        action="store_true",
        help="exit with status 1 when a claim does not hold or a variant diverged",
    )
    _native_flag(p)
    p.add_argument("--force", action="store_true", help=FORCE_HELP)
    p.set_defaults(func=cmd_run)

    p = subparsers.add_parser("reproduce", help="run the papers' experiments and write the report")
    p.add_argument("ids", nargs="*", metavar="ID", help="scenario names (default: all shipped)")
    p.add_argument("--out", default="results", help="output directory (default results)")
    p.add_argument("--force", action="store_true", help=FORCE_HELP)
    p.add_argument(
        "--json", action="store_true", help="print the claims as one JSON array on stdout"
    )
    p.add_argument(
        "--jobs", metavar="N", type=positive_int, default=None, help="worker processes (default 2)"
    )
    _native_flag(p)
    p.set_defaults(func=cmd_reproduce)


def _native_flag(p) -> None:
    p.add_argument(
        "--allow-native",
        action="store_true",
        help="load and run the shared objects of compiled controllers (kind = "
        '"compiled": native code run in this process); refused without it',
    )


def cmd_list(args) -> int:
    from flexjoint.scenarios import list_scenarios

    print("scenarios:")
    for name, title in list_scenarios():
        print(f"  {name:<20} {title}")
    try:
        from flexjoint.sweep import list_sweeps  # provided by the sweep layer, if present
    except ImportError:
        return 0
    sweeps = list(list_sweeps())
    if sweeps:
        print("sweeps:")
        for item in sweeps:
            name, title = (item if isinstance(item, (tuple, list)) else (item, ""))[:2]
            print(f"  {name:<20} {title}")
    return 0


def _command_line() -> str:
    return "flexjoint " + " ".join(sys.argv[1:])


def _refuse_sweep(name: str) -> None:
    """``flexjoint run`` of a shipped sweep's name: say so instead of "not found"."""
    from flexjoint.scenarios import list_scenarios
    from flexjoint.scenarios.errors import ScenarioError
    from flexjoint.sweep import list_sweeps

    if name in {n for n, _ in list_scenarios()} or os.path.exists(name):
        return
    sweeps = [item[0] if isinstance(item, (tuple, list)) else item for item in list_sweeps()]
    if name in sweeps:
        raise ScenarioError(
            name, "file", f"is a sweep, expected a scenario: run it with `flexjoint sweep {name}`"
        )


def cmd_run(args) -> int:
    from flexjoint._io import check_output_dir, output_dir
    from flexjoint.report.rundir import write_scenario_dir
    from flexjoint.scenarios import load, run

    _refuse_sweep(args.scenario)
    sc = load(args.scenario)
    out = Path(args.out) if args.out else Path("results") / sc.name
    check_output_dir(out, force=args.force)
    res = run(sc, variants=args.variant, allow_native=args.allow_native)
    with output_dir(out, command="run", force=args.force) as tmp:
        write_scenario_dir(res, tmp, command=_command_line())
    _print_claims(res.claims)
    for v, d in res.diverged.items():
        print(
            f"{sc.name}.{v}: diverged at t = {d['t']:.4g} s ({d['state']}); if the "
            f"controller is meant to be stable, try a smaller physics step "
            f"(h = {sc.model.h:g} s now, e.g. h = {sc.model.h / 2:g})"
        )
    print(f"run directory: {out}")
    if args.strict:
        failed = [c["claim"] for c in res.claims if not c["holds"]]
        if failed or res.diverged:
            what = ([f"claims that do not hold: {', '.join(failed)}"] if failed else []) + (
                [f"diverged: {', '.join(res.diverged)}"] if res.diverged else []
            )
            sys.stderr.write(f"flexjoint run: --strict: {'; '.join(what)}\n")
            return 1
    return 0


def _print_claims(claims) -> None:
    from flexjoint.report.html import fmt_value

    for c in claims:
        mark = "holds" if c["holds"] else "DOES NOT HOLD"
        print(
            f"{c['scenario']}.{c['claim']}: {mark}  ({c['metric']} = {fmt_value(c['value'])}; "
            f"{c['criterion']})"
        )


def _work(name: str, sub: str, command: str, allow_native: bool = False) -> dict:
    """Worker: run one scenario, write its directory, return its report section."""
    import matplotlib

    matplotlib.use("Agg")
    from flexjoint._io import write_marker
    from flexjoint.report.rundir import write_scenario_dir
    from flexjoint.scenarios import load, run

    t0 = time.perf_counter()
    res = run(load(name), allow_native=allow_native)
    os.mkdir(sub)
    sec = write_scenario_dir(res, sub, command=command)
    write_marker(sub, "reproduce")  # `flexjoint run --out` may replace it later
    sec["elapsed_s"] = time.perf_counter() - t0
    return sec


def _child(conn, name: str, sub: str, command: str, allow_native: bool = False) -> None:
    """A reproduce worker process (forked): run one scenario, send its section or error."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    try:
        msg: tuple = ("ok", _work(name, sub, command, allow_native))
    except BaseException as e:  # sent to the parent, which raises it
        msg = ("error", e)
    try:
        conn.send(msg)
    except Exception:  # an exception that cannot be pickled: its type and message
        err = msg[1]
        conn.send(("error", RuntimeError(f"{type(err).__name__}: {err}".splitlines()[0])))
    conn.close()


def _pool(jobs: int, order, tmp: Path, command: str, allow_native: bool = False):
    """Run each scenario of ``order`` in a forked process of its own, ``jobs`` at a time;
    yield ``(name, section, None)`` as they finish, or ``(name, None, how)`` for one whose
    process died without a result (``how``: ``SIGSEGV``, ``exit status 1``).  An exception
    raised by a scenario is raised here; the processes still running are then stopped."""
    import multiprocessing as mp
    from multiprocessing.connection import wait

    from flexjoint.errors import exit_text

    ctx = mp.get_context("fork")
    queue = list(order)
    running: dict = {}  # process -> (scenario name, parent end of its pipe)
    try:
        while queue or running:
            while queue and len(running) < jobs:
                sc, p = queue.pop(0)
                parent, child = ctx.Pipe(duplex=False)
                proc = ctx.Process(
                    target=_child, args=(child, p, str(tmp / sc.name), command, allow_native)
                )
                proc.start()
                child.close()
                running[proc] = (sc.name, parent)
            ends = {c: proc for proc, (_, c) in running.items()}
            ends.update({proc.sentinel: proc for proc in running})
            for proc in {ends[x] for x in wait(list(ends))}:
                name, conn = running[proc]
                msg = None
                try:
                    if conn.poll(0):
                        msg = conn.recv()  # (a large section: read while it is written)
                except (EOFError, OSError):  # died, perhaps in the middle of sending
                    pass
                if msg is None and proc.is_alive():
                    continue  # (woken by data not yet complete: wait again)
                del running[proc]
                conn.close()
                proc.join()
                if msg is None:
                    yield name, None, exit_text(proc.exitcode)
                elif msg[0] == "error":
                    raise msg[1]
                else:
                    yield name, msg[1], None
    finally:  # a scenario's error or Ctrl-C: do not wait for the others
        for proc in running:
            if proc.is_alive():
                proc.terminate()
        for proc in running:
            proc.join()


class _NothingToReport(Exception):
    """Every scenario's worker process died: no report (the output folder stays as it
    was); ``crashed`` names each scenario and how its process died."""

    def __init__(self, crashed: dict[str, str]):
        super().__init__("every scenario's worker process died")
        self.crashed = crashed


def cmd_reproduce(args) -> int:
    """``flexjoint reproduce``: exit status 0, 1 when a scenario's worker process died
    (one line each; the other scenarios' results are kept), 2 for bad input."""
    try:
        return _reproduce(args)
    except _NothingToReport as e:
        for name, how in e.crashed.items():
            sys.stderr.write(
                f"flexjoint reproduce: error: {name}: its worker process died ({how})\n"
            )
        return 1


def _reproduce(args) -> int:
    from tqdm import tqdm

    from flexjoint._io import check_output_dir, output_dir
    from flexjoint._util import jsonable
    from flexjoint.errors import ParameterError
    from flexjoint.report.rundir import write_report_dir
    from flexjoint.scenarios import build, list_scenarios, load

    names = args.ids or [n for n, _ in list_scenarios()]
    scs = [load(n) for n in names]  # validate everything before any work
    for sc in scs:  # and refuse (or load) every compiled controller
        for var in sc.model.variants:
            build.run_controllers(sc, var, args.allow_native)
    labels = [sc.name for sc in scs]
    if len(set(labels)) != len(labels):
        raise ParameterError("ids", names, "each scenario once")
    check_output_dir(args.out, force=args.force)
    jobs = args.jobs if args.jobs is not None else min(2, os.cpu_count() or 1)
    command = _command_line()
    t0 = time.perf_counter()
    sections: dict[str, dict] = {}
    crashed: dict[str, str] = {}  # scenario -> how its worker process died
    with output_dir(args.out, command="reproduce", force=args.force) as stage:
        tmp = Path(stage)
        paths = [sc.source for sc in scs]
        bar = tqdm(total=len(scs), desc="reproduce", unit="scenario", file=sys.stderr, disable=None)
        try:
            if jobs == 1 or len(scs) == 1:
                for sc, p in zip(scs, paths):
                    sections[sc.name] = _work(p, str(tmp / sc.name), command, args.allow_native)
                    bar.update(1)
            else:
                # longest first, so the two workers finish together; each scenario in a
                # process of its own, so a process that dies names its scenario
                order = sorted(zip(scs, paths), key=lambda sp: -_cost(sp[0]))
                for name, sec, died in _pool(jobs, order, tmp, command, args.allow_native):
                    if sec is None:
                        crashed[name] = died
                    else:
                        sections[name] = sec
                    bar.set_postfix_str(name)
                    bar.update(1)
        finally:
            bar.close()
        for name in crashed:  # whatever it had begun to write
            shutil.rmtree(tmp / name, ignore_errors=True)
        ordered = [sections[n] for n in labels if n in sections]  # (not the crashed)
        if not ordered:  # nothing to report: OUT stays as it was (the staging is dropped)
            raise _NothingToReport(crashed)
        write_report_dir(ordered, tmp, command=command)
    claims = [c for s in ordered for c in s["claims"]]
    elapsed = time.perf_counter() - t0
    if args.json:
        keys = (
            "scenario",
            "claim",
            "metric",
            "value",
            "criterion",
            "holds",
            "text",
            "published",
            "target",
            "note",
        )
        sys.stdout.write(
            json.dumps(jsonable([{k: c.get(k) for k in keys} for c in claims]), allow_nan=False)
            + "\n"
        )
    else:
        _print_claims(claims)
        held = sum(c["holds"] for c in claims)
        print(
            f"{held}/{len(claims)} claims hold; report: {Path(args.out) / 'report.html'} "
            f"({elapsed:.1f} s)"
        )
    for name, how in crashed.items():
        sys.stderr.write(
            f"flexjoint reproduce: error: {name}: its worker process died ({how}); the "
            f"other scenarios' results are in {args.out}\n"
        )
    return 1 if crashed else 0


def _cost(sc) -> float:
    """Rough simulation cost (steps x joints^2 x variants) for scheduling."""
    m = sc.model
    return m.duration / m.h * (sc.n**2) * len(m.variants)
