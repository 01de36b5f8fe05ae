"""The local engines (threads, processes) run the scenario runner's runs in batches (their
simulations in the batched engine): the table is the one of runs executed one by one,
a worker process that dies in a batch costs no run an attempt, and an interrupted sweep
resumes to the same table."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pandas as pd
import pytest
from sweep_fakes import interrupt_after, kim_short_sweep

from flexjoint.sweep import engines, run_sweep

RUNS = 8
SHORT = kim_short_sweep("kim2014-batches", "kim2014-testbed, 12 s, for the batch tests", RUNS, 5)
VOLATILE = ["elapsed_s", "worker", "attempts"]


def stable(df):
    return df.drop(columns=VOLATILE).reset_index(drop=True)


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("batchsweep") / "kim2014-batches.toml"
    p.write_text(SHORT)
    return str(p)


@pytest.fixture(scope="module")
def one_by_one(sweep_file, tmp_path_factory):
    """The table of the runs executed one at a time (batches of one: the engine before)."""
    mp = pytest.MonkeyPatch()
    mp.setattr(engines, "BATCH_RUNS", 1)
    try:
        res = run_sweep(
            sweep_file,
            tmp_path_factory.mktemp("one") / "o",
            workers=2,
            progress=False,
            figures=False,
        )
    finally:
        mp.undo()
    assert res.ok + res.diverged == RUNS
    return res.frame()


def test_batched_table_equals_the_one_by_one_table(sweep_file, one_by_one, tmp_path):
    res = run_sweep(sweep_file, tmp_path / "o", workers=1, progress=False, figures=False)
    df = res.frame()
    pd.testing.assert_frame_equal(stable(df), stable(one_by_one))
    assert (df["attempts"] == 1).all()
    # the runs did go in batches: the runs of a batch share out its time, one run at a
    # time each has its own
    assert df.groupby("elapsed_s").size().max() == engines.BATCH_RUNS
    assert one_by_one.groupby("elapsed_s").size().max() == 1


# Runs in a fresh interpreter: its workers are forked from a single-threaded process, so
# they run the patched execute_batch (a pytest session that started a Dask cluster before
# is multi-threaded, and its pool would start clean forkserver workers instead).
DIE_ONCE = """
import json, os, sys
from flexjoint.sweep import engines, run_sweep

flag, sweep_file, out = sys.argv[1:4]
real = engines.execute_batch


def die_once(batch):  # the first batch kills its worker, as a crash in native code
    try:
        os.unlink(flag)
    except FileNotFoundError:
        return real(batch)
    os._exit(9)


engines.execute_batch = die_once
res = run_sweep(sweep_file, out, engine="processes", workers=2, progress=False, figures=False)
print(json.dumps({"failed": res.failed, "table": res.table}))
"""


def test_a_worker_that_dies_in_a_batch_charges_no_run(sweep_file, one_by_one, tmp_path):
    flag = tmp_path / "die-once"
    flag.write_text("")
    proc = subprocess.run(
        [sys.executable, "-c", DIE_ONCE, str(flag), sweep_file, str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert not flag.exists()  # it did die once
    df = pd.read_parquet(out["table"])
    assert out["failed"] == 0 and (df["attempts"] == 1).all()
    pd.testing.assert_frame_equal(stable(df), stable(one_by_one))


def test_interrupted_after_one_batch_resumes_to_the_same_table(sweep_file, one_by_one, tmp_path):
    out = tmp_path / "o"
    stop_after_a_batch, got = interrupt_after(engines.BATCH_RUNS)

    with pytest.raises(KeyboardInterrupt):
        run_sweep(
            sweep_file, out, workers=1, progress=False, figures=False, on_record=stop_after_a_batch
        )
    assert sorted(got) == list(range(engines.BATCH_RUNS))  # one whole batch, persisted
    assert len(os.listdir(out / "runs")) == engines.BATCH_RUNS
    res = run_sweep(sweep_file, out, workers=1, progress=False, figures=False)
    assert (res.resumed, res.computed) == (engines.BATCH_RUNS, RUNS - engines.BATCH_RUNS)
    pd.testing.assert_frame_equal(stable(res.frame()), stable(one_by_one))


def test_dask_runs_one_task_per_batch_with_the_same_table(sweep_file, one_by_one, tmp_path):
    # last in this file: the cluster's threads make this process multi-threaded
    pytest.importorskip("distributed")
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        res = run_sweep(
            sweep_file,
            tmp_path / "o",
            engine="dask",
            scheduler=cluster.scheduler_address,
            progress=False,
            figures=False,
        )
    df = res.frame()
    pd.testing.assert_frame_equal(stable(df), stable(one_by_one))
    assert df.groupby("elapsed_s").size().max() == engines.BATCH_RUNS  # one task a batch


def test_the_runs_take_the_scenarios_the_up_front_check_made_and_give_the_same_table(
    tmp_path, monkeypatch
):
    from flexjoint.scenarios.loader import Scenario
    from flexjoint.sweep import execute

    text = SHORT.split("[[vary]]")[0] + '[[vary]]\nfield = "seed"\ngrid = [0, 1, 2, 3]\n'
    path = tmp_path / "seeds.toml"
    path.write_text(text.replace(f"runs = {RUNS}", "runs = 4"))
    made = []
    real = Scenario.with_overrides

    def counted(self, overrides):
        made.append(dict(overrides))
        return real(self, overrides)

    monkeypatch.setattr(Scenario, "with_overrides", counted)
    kept = run_sweep(str(path), tmp_path / "kept", workers=2, progress=False, figures=False)
    assert kept.computed == 4
    assert len(made) == 4  # each run's scenario checked once, by the up-front check
    assert not execute._CHECKED  # and each handed to its run
    made.clear()
    monkeypatch.setattr(execute, "_CHECKED_MAX", 0)  # nothing kept: every run checks again
    again = run_sweep(str(path), tmp_path / "again", workers=2, progress=False, figures=False)
    assert len(made) == 8
    pd.testing.assert_frame_equal(stable(kept.frame()), stable(again.frame()))


def test_a_scenario_file_edited_between_two_sweeps_of_one_process_is_run_as_edited(
    tmp_path, monkeypatch
):
    from importlib import resources

    from flexjoint.sweep import execute

    base = resources.files("flexjoint.scenarios") / "data" / "kim2014-testbed.toml"
    scenario = tmp_path / "testbed.toml"
    scenario.write_text(base.read_text())
    text = SHORT.replace('scenario = "kim2014-testbed"', f'scenario = "{scenario}"')
    sweep = tmp_path / "edited.toml"
    sweep.write_text(text.replace(f"runs = {RUNS}", "runs = 2"))
    monkeypatch.setattr(execute, "_CHECKED_MAX", 0)  # the workers load the scenario themselves
    col = "metric:pd.deflection"
    first = run_sweep(str(sweep), tmp_path / "a", workers=1, progress=False, figures=False)
    scenario.write_text(base.read_text().replace("Kc = 50.0\nKd = 5.0", "Kc = 80.0\nKd = 5.0", 1))
    second = run_sweep(str(sweep), tmp_path / "b", workers=1, progress=False, figures=False)
    a, b = first.frame()[col], second.frame()[col]
    assert (b < a).all()  # the stiffer PD deflects less: the edited file ran
