"""Kill a flexjoint command at each rename of its output folder (run by tests/test_io_kill.py
under ``LD_PRELOAD=fj_rename_shim.so``; not a test module).

``python fj_kill_driver.py CASES.json REPORT.json``.  Each case names a command line
(``argv`` for :func:`flexjoint.cli.main`, with ``{P}`` for the case's folder), the
command that writes the previous result (``setup``, or none: no previous result) and
the user's files (``user``: path relative to ``{P}`` -> text).  The driver imports
flexjoint once and forks a child per step, so a step costs the command's own work only:

1. the initial folder ``T`` (setup run + user files) is made once;
2. a full run counts the renames under ``{P}`` (the shim's counter) and lists the new
   result's files;
3. for every rename n (or the sample ``points``) and before/after it: ``{P}`` = a fresh
   copy of ``T``; a child runs the command and is killed at rename n; the state is
   classified; :func:`flexjoint._io.recover` runs (what the next command does first);
   classified again; at the first and the last kill (every one with ``next_always``) a
   child then runs the command to the end; classified again.

A state is the files under ``{P}/out`` other than the user's, by inode: ``old`` (exactly
the previous files, same inodes), ``new`` (exactly the new result's paths, none an old
inode; hard links in ``pins/`` keep the old inodes from being reused), ``absent``, or ``mixed``; plus whether every user file is intact and what hidden
leftovers of flexjoint exist.  The report is a JSON list of steps.
"""

from __future__ import annotations

import contextlib
import ctypes
import io
import json
import os
import shutil
import signal
import sys
import time


def _files(root: str) -> dict[str, int]:
    out = {}
    for d, _, names in os.walk(root):
        for n in names:
            p = os.path.join(d, n)
            out[os.path.relpath(p, root)] = os.lstat(p).st_ino
    return out


def _fork(fn) -> int:
    """Run ``fn()`` in a child (stdout and stderr to /dev/null); its wait status."""
    pid = os.fork()
    if pid == 0:
        code = 70
        try:
            null = os.open(os.devnull, os.O_WRONLY)
            os.dup2(null, 1)
            os.dup2(null, 2)
            sys.stdout = io.TextIOWrapper(os.fdopen(1, "wb", closefd=False))
            sys.stderr = io.TextIOWrapper(os.fdopen(2, "wb", closefd=False))
            code = int(fn() or 0)
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(code)
    _, status = os.waitpid(pid, 0)
    return status


def _run_case(case, cli, shim, _io) -> list:
    report: list = []
    work = case["work"]
    tpl, P = os.path.join(work, "T"), os.path.join(work, "P")
    os.environ["FJ_SHIM_MATCH"] = P + os.sep
    if case.get("no_renameat2"):
        os.environ["FJ_SHIM_NO_RENAMEAT2"] = "1"
    else:
        os.environ.pop("FJ_SHIM_NO_RENAMEAT2", None)
    _io._renameat2 = None

    def argv(base, where):
        return [a.replace("{P}", where) for a in base]

    os.makedirs(tpl)
    if case.get("setup"):
        assert _fork(lambda: cli(argv(case["setup"], tpl))) == 0, case["name"]
    for rel, text in case.get("user", {}).items():
        os.makedirs(os.path.dirname(os.path.join(tpl, rel)), exist_ok=True)
        with open(os.path.join(tpl, rel), "w") as fh:
            fh.write(text)
    user = set(case.get("user", {}))
    out_rel = case.get("out", "out")

    def fresh():
        shutil.rmtree(P, ignore_errors=True)
        shutil.copytree(tpl, P, symlinks=True)

    def state(old):
        out = os.path.join(P, out_rel)
        files = _files(P)
        mine = {
            os.path.relpath(os.path.join(P, r), out): i
            for r, i in files.items()
            if r not in user and (r + os.sep).startswith(out_rel + os.sep)
        }
        hidden = sorted(r for r in mine if "flexjoint-" in r)
        mine = {r: i for r, i in mine.items() if "flexjoint-" not in r}
        leftovers = hidden + sorted(
            n for n in os.listdir(P) if n.startswith(f".{os.path.basename(out)}.")
        )
        if not os.path.lexists(out):
            kind = "absent"
        elif old is not None and mine == old:
            kind = "old"
        elif set(mine) == new_names and not set(mine.values()) & set((old or {}).values()):
            kind = "new"
        else:
            kind = "mixed"
        intact = all(
            os.path.isfile(os.path.join(P, r)) and open(os.path.join(P, r)).read() == t
            for r, t in case.get("user", {}).items()
        )
        top = sorted({r.split(os.sep)[0] for r in mine})
        return {"kind": kind, "user_intact": intact, "leftovers": leftovers, "top": top}

    def old_files():
        out = os.path.join(P, out_rel)
        if not os.path.isdir(out):
            return None
        return {
            os.path.relpath(os.path.join(P, r), out): i
            for r, i in _files(P).items()
            if r not in user and (r + os.sep).startswith(out_rel + os.sep)
        }

    count_file = os.path.join(work, "count")

    def counted_run():
        shim.fj_shim_arm(0, 0)
        code = cli(argv(case["argv"], P))
        with open(count_file, "w") as fh:
            fh.write(str(shim.fj_shim_count()))
        return code

    fresh()
    status = _fork(counted_run)
    assert status == 0, (case["name"], status)
    n = int(open(count_file).read())
    new_names = set(old_files() or {})
    new_names = {r for r in new_names if "flexjoint-" not in r}
    out_abs = os.path.join(P, out_rel)
    points = list(range(1, n + 1))
    if case.get("points"):  # a sample: 1-based, negative from the end
        points = sorted({p if p > 0 else n + 1 + p for p in case["points"] if abs(p) <= n})
    t0 = time.monotonic()
    for k in points:
        for after in (0, 1):
            fresh()
            old = old_files()
            # hard links keep the old inodes allocated, so no new file can reuse one
            pins = os.path.join(work, "pins")
            shutil.rmtree(pins, ignore_errors=True)
            os.makedirs(pins)
            for i, rel in enumerate(old or {}):
                os.link(os.path.join(out_abs, rel), os.path.join(pins, str(i)))

            def killed(k=k, after=after):
                shim.fj_shim_arm(k, after)
                return cli(argv(case["argv"], P))

            step = {"case": case["name"], "rename": k, "of": n, "after": bool(after)}
            step["old_top"] = sorted({r.split(os.sep)[0] for r in old or {}})
            st = _fork(killed)
            step["killed"] = os.WIFSIGNALED(st) and os.WTERMSIG(st) == signal.SIGKILL
            step["at_kill"] = state(old)

            try:  # here: this process is not armed, the shim never kills it
                with _io._locked(os.path.dirname(out_abs)):
                    _io.recover(out_abs)
                step["recover_error"] = None
            except Exception as e:
                step["recover_error"] = repr(e)
            step["recovered"] = state(old)
            if (k, after) in ((points[0], 0), (points[-1], 1)) or case.get("next_always"):
                step["next_status"] = _fork(
                    lambda: (shim.fj_shim_arm(0, 0), cli(argv(case["argv"], P)))[1]
                )
                step["next"] = state(old)
            report.append(step)
    sys.stderr.write(
        f"{case['name']}: {n} renames, {2 * len(points)} kills in {time.monotonic() - t0:.1f} s\n"
    )
    return report


def main(cases_path: str, report_path: str) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import control  # noqa: F401  (warm imports before forking: export filter's)

    import flexjoint.export.c  # noqa: F401
    import flexjoint.export.cli  # noqa: F401
    import flexjoint.identify.plan  # noqa: F401
    import flexjoint.report.figures  # noqa: F401
    import flexjoint.report.html  # noqa: F401
    import flexjoint.report.interactive  # noqa: F401
    import flexjoint.scenarios.cli  # noqa: F401
    from flexjoint import _io
    from flexjoint.cli import main as cli

    shim = ctypes.CDLL(None)
    shim.fj_shim_count.restype = ctypes.c_long
    shim.fj_shim_arm.argtypes = [ctypes.c_long, ctypes.c_int]
    cases = json.load(open(cases_path))
    # one run here first (never armed, never killed): fonts, figure and report machinery
    # are loaded once, not in every child
    warm = next((c for c in cases if c["argv"][0] == "run"), None)
    if warm is not None:
        where = os.path.join(os.path.dirname(warm["work"]), "warm")
        with open(os.devnull, "w") as null, contextlib.redirect_stdout(null):
            cli([a.replace("{P}", where) for a in warm["argv"]])
    report = []
    for case in cases:
        report += _run_case(case, cli, shim, _io)
    with open(report_path, "w") as fh:
        json.dump(report, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
