"""The thread engine: a sweep's batches on threads of the driving process.  Its tables
equal the process pool's value for value (a 1-DOF and a 7-DOF scenario, run twice on
threads, once with threads switching as often as the interpreter allows); ``local``
means threads unless the sweep may run code flexjoint did not write; an interrupted
sweep on threads keeps exactly the runs it persisted, leaves no thread behind, and
resumes to the same table."""

from __future__ import annotations

import sys
import threading

import pandas as pd
import pytest
from sweep_fakes import analytic_runner, interrupt_after, kim_short_sweep, signal_on_write

from flexjoint.cli import main as cli_main
from flexjoint.sweep import engines, run_sweep
from flexjoint.sweep.engines import local_engine

VOLATILE = ["elapsed_s", "worker", "attempts"]  # where and how fast, not what

KIM = kim_short_sweep("kim2014-threads", "kim2014-testbed, 12 s, threads against processes", 8, 7)

# the Panda with Cartesian metrics (one Pinocchio model shared by the threads), Le-Tien's
# Kq = "auto" designs (one content cache shared by the threads), noise seeds per run
LETIEN = """
name = "letien-threads"
title = "letien-7dof, threads against processes"
scenario = "letien-7dof"
runs = 6
seed = 3
seed_field = "seed"

[[vary]]
field = "variants.c5-observer.controllers.0.Lambda"
grid = [4.0, 6.0, 8.0]

[[vary]]
field = "variants.c1-pid.controllers.0.lugre_scale"
dist = "uniform"
low = 0.6
high = 0.8
"""


def stable(df):
    return df.drop(columns=VOLATILE).reset_index(drop=True)


def _file(tmp_path_factory, text: str, name: str) -> str:
    p = tmp_path_factory.mktemp(name) / f"{name}.toml"
    p.write_text(text)
    return str(p)


@pytest.mark.parametrize("text", [KIM, LETIEN], ids=["kim2014-1dof", "letien-7dof"])
def test_threads_twice_and_processes_give_one_table(text, tmp_path_factory):
    sweep = _file(tmp_path_factory, text, "s")
    out = tmp_path_factory.mktemp("out")
    kw = dict(workers=2, progress=False, figures=False)
    procs = run_sweep(sweep, out / "p", engine="processes", **kw)
    first = run_sweep(sweep, out / "t1", **kw)  # local: threads
    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-5)  # the GIL changes hands as often as it can
    try:
        second = run_sweep(sweep, out / "t2", engine="threads", **kw)
    finally:
        sys.setswitchinterval(old)
    assert (procs.engine, first.engine, second.engine) == ("processes", "threads", "threads")
    ref = procs.frame()
    assert procs.failed == 0 and len(ref) == procs.runs
    for res in (first, second):
        df = res.frame()
        pd.testing.assert_frame_equal(stable(df), stable(ref))
        # two threads of this process ran it, in batches
        assert df["worker"].str.rsplit("/", n=1).str[0].nunique() == 1
        assert set(df["worker"].str.rsplit("/", n=1).str[1]) == {"t0", "t1"}
        assert df.groupby("elapsed_s").size().max() == engines.BATCH_RUNS
    assert ref["worker"].nunique() == 2  # two processes
    assert not [t for t in threading.enumerate() if t.name.startswith("flexjoint-sweep")]


def test_local_is_threads_unless_the_sweep_runs_code_we_did_not_write(tmp_path):
    assert local_engine(custom_runner=False, allow_native=False) == "threads"
    assert local_engine(custom_runner=True, allow_native=False) == "processes"
    assert local_engine(custom_runner=False, allow_native=True) == "processes"
    from flexjoint.sweep.schema import load_sweep

    spec = load_sweep(
        {"name": "fake", "scenario": "unused", "runs": 3, "vary": [{"field": "a", "grid": [1.0]}]}
    )
    res = run_sweep(spec, tmp_path / "o", runner=analytic_runner, progress=False, figures=False)
    assert res.engine == "processes" and res.ok == 3
    # asked for explicitly, a custom runner runs on threads too (same records)
    res2 = run_sweep(
        spec,
        tmp_path / "o2",
        runner=analytic_runner,
        engine="threads",
        progress=False,
        figures=False,
    )
    assert res2.engine == "threads"
    pd.testing.assert_frame_equal(stable(res2.frame()), stable(res.frame()))


def test_interrupted_on_threads_keeps_what_it_persisted_and_resumes(tmp_path_factory):
    sweep = _file(tmp_path_factory, KIM, "kim")
    out = tmp_path_factory.mktemp("int") / "o"
    stop_after_a_batch, got = interrupt_after(engines.BATCH_RUNS)

    with pytest.raises(KeyboardInterrupt):
        run_sweep(
            sweep,
            out,
            engine="threads",
            workers=2,
            progress=False,
            figures=False,
            on_record=stop_after_a_batch,
        )
    # the other thread's batch was being computed: it is not persisted, no thread is left
    assert not [t for t in threading.enumerate() if t.name.startswith("flexjoint-sweep")]
    on_disk = sorted(int(p.name[1:9]) for p in (out / "runs").glob("r*.json"))
    assert on_disk == sorted(got) and len(got) == engines.BATCH_RUNS
    assert list(pd.read_parquet(out / "results.parquet")["index"]) == on_disk
    res = run_sweep(sweep, out, engine="threads", workers=2, progress=False, figures=False)
    assert (res.resumed, res.computed, res.runs) == (4, 4, 8)
    ref = run_sweep(
        sweep,
        tmp_path_factory.mktemp("ref") / "o",
        engine="processes",
        workers=2,
        progress=False,
        figures=False,
    )
    pd.testing.assert_frame_equal(stable(res.frame()), stable(ref.frame()))


def test_a_failing_and_a_diverging_run_on_threads_are_records(tmp_path):
    from flexjoint.sweep.schema import load_sweep

    spec = load_sweep(
        {
            "name": "fake",
            "scenario": "unused",
            "runs": 6,
            "vary": [{"field": "a", "grid": [1.0, 2.0]}, {"field": "b", "grid": [0.5, 1.0]}],
        }
    )
    res = run_sweep(
        spec,
        tmp_path / "o",
        runner=analytic_runner,
        engine="threads",
        workers=2,
        progress=False,
        figures=False,
    )
    df = res.frame().set_index("index")
    assert (res.ok, res.diverged, res.failed) == (2, 2, 2)
    assert df.loc[df["param:a"] == 2.0, "error"].str.startswith("ValueError: a: got 2.0").all()
    assert (df.loc[(df["param:a"] == 1.0) & (df["param:b"] == 1.0), "status"] == "diverged").all()


def test_cli_engines(tmp_path_factory, capsys):
    import json

    out = tmp_path_factory.mktemp("cli")
    with pytest.raises(SystemExit) as e:
        cli_main(["sweep", "kim2014-friction", "--engine", "fibers", "--out", str(out / "x")])
    err = capsys.readouterr().err.strip().splitlines()
    assert e.value.code == 2 and len(err) == 1 and "--engine" in err[0] and "threads" in err[0]
    assert not any(out.iterdir())
    sweep = _file(tmp_path_factory, KIM, "kim")
    for engine, ran in (("local", "threads"), ("processes", "processes")):
        argv = ["sweep", sweep, "--runs", "2", "--engine", engine, "--workers", "2"]
        status = cli_main([*argv, "--out", str(out / engine), "--no-figures", "--quiet", "--json"])
        summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
        assert status == 0 and (summary["engine"], summary["ok"]) == (ran, 2)


@pytest.mark.parametrize("signame", ["SIGINT", "SIGTERM"])
def test_a_signal_on_threads_stops_with_the_table_of_the_records_on_disk(
    tmp_path, monkeypatch, signame
):
    """The signal comes the moment the 3rd record file is in place: the sweep stops, its
    threads are joined before run_sweep raises, and the table holds exactly the records
    on disk (that one included)."""
    import signal

    from flexjoint.sweep.schema import load_sweep

    sig = getattr(signal, signame)
    signal_on_write(monkeypatch, sig)
    spec = load_sweep(
        {
            "name": "fake",
            "scenario": "unused",
            "runs": 40,
            "overrides": {"delay": 0.05},
            "vary": [{"field": "a", "grid": [0.5, 1.0]}],
        }
    )
    out = tmp_path / "o"
    with pytest.raises(KeyboardInterrupt) as e:
        run_sweep(
            spec,
            out,
            runner=analytic_runner,
            engine="threads",
            workers=2,
            progress=False,
            figures=False,
        )
    assert getattr(e.value, "signum", signal.SIGINT) == sig
    assert not [t for t in threading.enumerate() if t.name.startswith("flexjoint-sweep")]
    on_disk = sorted(int(p.name[1:9]) for p in (out / "runs").glob("r*.json"))
    assert 3 <= len(on_disk) < 40 and not list((out / "runs").glob("*.tmp"))
    assert list(pd.read_parquet(out / "results.parquet")["index"]) == on_disk
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL
