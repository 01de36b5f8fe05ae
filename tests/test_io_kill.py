"""Output folders survive a kill at every rename: run, reproduce, identify plan and export c
are killed (SIGKILL) before and after each rename(2)/renameat(2)/renameat2(2) of their
output folder by an LD_PRELOAD shim (tests/fj_rename_shim.c, compiled here with cc).

After every kill: the user's files are intact, and the output folder holds the previous
result or the new one (a whole-folder swap: exactly one of them at every instant; a
swap of entries into a folder with other files, or an export: every entry present, old
or new, the set completed by the journal).  Recovery (:func:`flexjoint._io.recover`, what the next run does
first) leaves exactly the old or the new result and no temporary copy; the next run
(run at the first and the last kill point of each case) then succeeds and leaves the new
result.  Also without renameat2 (the two-rename
fallback).  The driver (tests/fj_kill_driver.py) forks from one warm interpreter, so the
whole file takes seconds.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from fj_toml import tiny_scenario

HERE = Path(__file__).resolve().parent

TINY = tiny_scenario(title="a tiny scenario for the crash tests", claim=True)

USER = {"notes.txt": "the user's notes\n", "data/raw.csv": "t,x\n0,1\n"}


def _user_in(prefix: str) -> dict:
    return {f"{prefix}{k}": v for k, v in USER.items()}


def _cases(tiny: str) -> list[dict]:
    run = ["run", tiny, "--out", "{P}/out"]
    rep = ["reproduce", tiny, "--out", "{P}/out", "--jobs", "1"]
    plan = ["identify", "plan", "prbs", "--out", "{P}/out", "--duration", "1"]
    exp = ["export", "c", tiny, "--out", "{P}/out"]
    # the same three-file set without the closed-loop test vectors of `export c` (fast)
    filt = ["export", "filter", "--num", "1", "--den", "1", "-0.5", "--dt", "0.1"]
    filt += ["--out", "{P}/out"]
    beside = {"beside.txt": "next to the output folder\n"}
    return [
        # no previous result: one rename of the staging folder
        {"name": "run-new", "argv": run, "user": beside},
        # a previous result alone in its folder: the whole folder is exchanged
        {"name": "run-own", "whole": True, "setup": run, "argv": run, "user": beside},
        {"name": "reproduce-own", "whole": True, "setup": rep, "argv": rep, "user": beside},
        {"name": "plan-own", "whole": True, "setup": plan, "argv": plan, "user": beside},
        {
            "name": "plan-own-norenameat2",  # out -> old, new -> out: recover() puts back
            "whole": True,
            "setup": plan,
            "argv": plan,
            "user": beside,
            "no_renameat2": True,
        },
        {"name": "export-own", "setup": exp, "argv": exp + ["--precision", "float"]},
        {"name": "export-own-norenameat2", "setup": filt, "argv": filt, "no_renameat2": True},
        # the user's files beside flexjoint's in the folder: the entries, journalled
        # (run: a sample of its 15 renames; export and plan: every one)
        {
            "name": "run-mixed",
            "setup": run,
            "argv": run,
            "user": _user_in("out/"),
            "points": [1, 2, 3, 8, -2, -1],
        },
        {"name": "plan-mixed", "setup": plan, "argv": plan, "user": _user_in("out/")},
        {"name": "export-force", "argv": filt + ["--force"], "user": _user_in("out/")},
        {
            "name": "export-force-norenameat2",
            "argv": filt + ["--force"],
            "user": _user_in("out/"),
            "no_renameat2": True,
        },
        {
            "name": "plan-mixed-norenameat2",
            "setup": plan,
            "argv": plan,
            "user": _user_in("out/"),
            "no_renameat2": True,
        },
    ]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler (cc) for the LD_PRELOAD shim")
    if not sys.platform.startswith("linux"):
        pytest.skip("LD_PRELOAD shim: Linux only")
    base = tmp_path_factory.mktemp("kill")
    shim = base / "fj_rename_shim.so"
    subprocess.run(
        [cc, "-shared", "-fPIC", "-O1", "-o", str(shim), str(HERE / "fj_rename_shim.c"), "-ldl"],
        check=True,
    )
    tiny = base / "tiny.toml"
    tiny.write_text(TINY)
    cases = _cases(str(tiny))
    for c in cases:
        c["work"] = str(base / c["name"])
    (base / "cases.json").write_text(json.dumps(cases))
    env = dict(os.environ, LD_PRELOAD=str(shim), PYTHONDONTWRITEBYTECODE="1", MPLBACKEND="Agg")
    r = subprocess.run(
        [
            sys.executable,
            str(HERE / "fj_kill_driver.py"),
            str(base / "cases.json"),
            str(base / "report.json"),
        ],
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    sys.stderr.write(r.stderr)
    steps = json.loads((base / "report.json").read_text())
    return {c["name"]: [s for s in steps if s["case"] == c["name"]] for c in cases}, cases


CASE_NAMES = [c["name"] for c in _cases("tiny.toml")]


@pytest.mark.parametrize("name", CASE_NAMES)
def test_a_kill_at_any_rename_loses_nothing_and_the_next_run_recovers(report, name):
    steps, cases = report
    case = next(c for c in cases if c["name"] == name)
    got = steps[name]
    assert got, f"{name}: no rename under the output folder was seen"
    whole = case.get("whole", False)
    fallback = case.get("no_renameat2", False)
    entries = "setup" in case and not whole  # entry by entry into an existing result
    for s in got:
        where = f"{name}: kill {'after' if s['after'] else 'before'} rename {s['rename']}/{s['of']}"
        assert s["killed"], where
        for phase in ("at_kill", "recovered", "next"):
            if phase in s:
                assert s[phase]["user_intact"], f"{where}: user files changed ({phase})"
        k = s["at_kill"]["kind"]
        if whole and not fallback:
            assert k in ("old", "new"), f"{where}: {k} at the kill"
        if entries and not fallback:  # each entry exchanged in place: none ever missing
            assert set(s["old_top"]) <= set(s["at_kill"]["top"]), f"{where}: {s['at_kill']}"
        elif "setup" not in case and "user" in case and "out/" not in "".join(case["user"]):
            assert k in ("absent", "new"), f"{where}: {k} at the kill"
        assert s["recover_error"] is None, f"{where}: {s['recover_error']}"
        rec = s["recovered"]
        allowed = (
            ("old", "new")
            if ("setup" in case or "out/" in "".join(case["user"]))
            else (
                "absent",
                "new",
            )
        )
        assert rec["kind"] in allowed, f"{where}: {rec['kind']} after recovery"
        assert rec["leftovers"] == [], f"{where}: left {rec['leftovers']}"
        if "next" in s:
            assert s["next_status"] == 0, where
            assert s["next"]["user_intact"], f"{where}: user files changed by the next run"
            assert s["next"]["kind"] == "new" and s["next"]["leftovers"] == [], (
                f"{where}: {s['next']}"
            )
    assert sum("next" in s for s in got) >= 1


def test_the_shim_sees_every_swap(report):
    """The per-entry swap of a folder with user files renames every entry (and writes
    the journal), so it is killed at many more points than the whole-folder exchange."""
    steps, _ = report
    assert steps["plan-own"][0]["of"] - 1 == 1  # signal.csv, then one RENAME_EXCHANGE
    assert steps["plan-own-norenameat2"][0]["of"] - 1 == 2  # out -> old, new -> out
    # killed between the two: nothing under the name, the next command puts one back
    between = [s for s in steps["plan-own-norenameat2"] if s["rename"] == 2 and s["after"]]
    assert between[0]["at_kill"]["kind"] == "absent"
    assert between[0]["recovered"]["kind"] in ("old", "new")
    # exports add to a folder: the journal, then the 3 files and the marker, each
    # exchanged (or, without renameat2, moved aside) and its old copy moved
    assert steps["export-own"][0]["of"] == 1 + 2 * 4
    assert steps["export-own-norenameat2"][0]["of"] == 1 + 2 * 4
    # the user's files do not collide with them: one rename each
    assert steps["export-force"][0]["of"] == 1 + 4
    # run: the journal, 6 entries and the marker, each exchanged and its old copy moved
    assert steps["run-mixed"][0]["of"] - steps["run-own"][0]["of"] == 1 + 2 * 7 - 1
