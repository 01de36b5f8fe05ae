"""The sweep machinery (schema, sampler, store, local engine, resume) with a pure runner.

End-to-end behaviour with the real scenario runner is in test_sweep_e2e.py.
"""

import json
import os
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
from sweep_fakes import analytic_runner, crashing_runner, signal_on_write

from flexjoint.sweep import SweepError, draw, list_sweeps, load_sweep, run_sweep
from flexjoint.sweep.sampler import grid_cell
from flexjoint.sweep.store import RunStore

BASE = {
    "name": "fake",
    "scenario": "unused",
    "runs": 24,
    "seed": 7,
    "vary": [
        {"field": "a", "grid": [0.5, 1.0, 2.0]},
        {"field": "b", "dist": "uniform", "low": -1.0, "high": 1.0},
    ],
}


def spec(**kw):
    d = json.loads(json.dumps(BASE))
    d.update(kw)
    return load_sweep(d)


# --- schema ----------------------------------------------------------------------------
@pytest.mark.parametrize(
    "vary, words",
    [
        (
            {"field": "b", "dist": "uniform", "low": 1.0, "high": 0.5},
            "low: got 1.0, expected a value below high",
        ),
        (
            {"field": "b", "dist": "normal", "mean": 0.0, "std": -1.0},
            "std: got -1.0, expected a positive number",
        ),
        (
            {"field": "b", "dist": "loguniform", "low": 0.0, "high": 2.0},
            "low: got 0.0, expected a positive number",
        ),
        ({"field": "b", "dist": "uniform", "low": 0.0}, "high: got None"),
        ({"field": "b", "dist": "gamma", "low": 0.0, "high": 1.0}, "dist"),
        (
            {"field": "b", "grid": [1.0], "dist": "uniform", "low": 0, "high": 1},
            "exactly one of grid",
        ),
        ({"field": "b", "grid": []}, "at least one value"),
        ({"field": "b", "dist": "uniform", "low": 0, "high": 1, "sigma": 2}, "no such key"),
        (
            {"field": "b", "dist": "normal", "mean": 0.0, "std": 1.0, "low": 9.0, "high": 10.0},
            "truncation",
        ),
    ],
)
def test_invalid_distributions_are_one_line_errors(vary, words):
    with pytest.raises(SweepError) as e:
        spec(vary=[vary])
    msg = str(e.value)
    assert "\n" not in msg and words in msg and "vary.0" in msg


def test_other_schema_errors():
    with pytest.raises(SweepError, match="runs"):
        spec(runs=None)
    with pytest.raises(SweepError, match="no such key"):
        spec(repeats=3)
    with pytest.raises(SweepError, match="appears twice"):
        spec(vary=[BASE["vary"][1], BASE["vary"][1]])
    with pytest.raises(SweepError, match="maps.0.x"):
        spec(maps=[{"x": "zz", "y": "b", "color": "positive"}])
    # a grid-only sweep needs no run count: one run per grid point
    s = spec(
        runs=None, vary=[{"field": "a", "grid": [1, 2]}, {"field": "c", "grid": ["x", "y", "z"]}]
    )
    assert s.runs == 6 and s.n_cells == 6


def test_file_errors_name_the_file(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(
        'scenario = "x"\nruns = 3\n[[vary]]\nfield = "b"\ndist = "loguniform"\nlow = -1.0\nhigh = 2.0\n'
    )
    with pytest.raises(SweepError, match=r"^bad.toml: vary.0 \(b\).low: got -1.0"):
        load_sweep(str(p))
    with pytest.raises(SweepError, match="shipped sweep name"):
        load_sweep("no-such-sweep")


def test_shipped_sweeps_listed_and_valid():
    names = dict(list_sweeps())
    assert "kim2014-friction" in names and names["kim2014-friction"]
    for name in names:
        s = load_sweep(name)
        assert s.runs >= 100


# --- sampler -------------------------------------------------------------------------
def test_draws_reproducible_from_seed_and_index_alone():
    s = spec()
    d5 = draw(s, 5)
    assert draw(s, 5) == d5
    # independent of other varied fields and of their order
    s2 = spec(vary=[BASE["vary"][1], {"field": "c", "dist": "normal", "mean": 0, "std": 1}])
    assert draw(s2, 5).values["b"] == d5.values["b"]
    assert draw(spec(seed=8), 5).values["b"] != d5.values["b"]
    # the documented recipe
    import zlib

    rng = np.random.default_rng([7, 5, zlib.crc32(b"b")])
    assert d5.values["b"] == rng.uniform(-1.0, 1.0)


def test_grid_cycles_and_distributions_in_range():
    s = spec(
        runs=300,
        vary=[
            {"field": "a", "grid": [1, 2]},
            {"field": "c", "grid": [10, 20, 30]},
            {"field": "u", "dist": "loguniform", "low": 0.1, "high": 10.0},
            {"field": "n", "dist": "normal", "mean": 1.0, "std": 0.5, "low": 0.5},
            {"field": "r", "dist": "uniform", "low": -0.5, "high": 1.0, "mode": "relative"},
            {"field": "k", "dist": "uniform", "low": 0.7, "high": 1.3, "mode": "scale"},
        ],
    )
    cells = [grid_cell(s, i)[1] for i in range(6)]
    assert cells == [
        {"a": 1, "c": 10},
        {"a": 1, "c": 20},
        {"a": 1, "c": 30},
        {"a": 2, "c": 10},
        {"a": 2, "c": 20},
        {"a": 2, "c": 30},
    ]
    nominal = {"r": 4.0, "k": 2.0}.__getitem__
    ds = [draw(s, i, nominal) for i in range(300)]
    u = np.array([d.values["u"] for d in ds])
    n = np.array([d.values["n"] for d in ds])
    r = np.array([d.values["r"] for d in ds])
    k = np.array([d.values["k"] for d in ds])
    assert u.min() >= 0.1 and u.max() <= 10.0
    assert abs(np.mean(np.log10(u))) < 0.15  # log-uniform: log symmetric about 1
    assert n.min() >= 0.5
    assert r.min() >= 2.0 and r.max() <= 8.0  # 4 * (1 - 0.5) .. 4 * (1 + 1)
    assert np.allclose([d.variates["r"] * 4.0 + 4.0 for d in ds], r)
    assert k.min() >= 1.4 and k.max() <= 2.6
    with pytest.raises(ValueError, match="nominal"):
        draw(s, 0)


# --- store, local engine, resume ---------------------------------------------------------
def test_local_sweep_records_every_status_and_resumes(tmp_path):
    s = spec()
    out = tmp_path / "out"
    r = run_sweep(s, out, runner=analytic_runner, workers=2, progress=False)
    df = r.frame()
    assert r.runs == 24 and r.computed == 24 and r.ok + r.diverged + r.failed == 24
    assert list(df["index"]) == list(range(24))
    failed = df[df.status == "failed"]
    assert len(failed) == 8 and (failed["param:a"] == 2.0).all()
    assert failed["error"].str.startswith("ValueError: a: got 2.0").all()
    div = df[df.status == "diverged"]
    assert (div["param:b"] > 0.9).all() and (div["diverged_t"] == 1.5).all()
    assert div["diverged_state"].str.contains("q\\[0\\] = nan").all()
    ok = df[df.status == "ok"]
    assert np.allclose(ok["metric:v.prod"], ok["param:a"] * ok["param:b"])
    assert (ok["claim:positive"] == (ok["metric:v.prod"] > 0)).all()
    assert {os.path.basename(f) for f in r.figures} >= {"metrics.png", "claims.png", "map-1.png"}

    # remove five records and an interrupted write: only those five run again
    for i in (0, 3, 11, 12, 23):
        os.unlink(out / "runs" / f"r{i:08d}.json")
    (out / "runs" / "r00000003.json.999.tmp").write_text("{")
    r2 = run_sweep(s, out, runner=analytic_runner, workers=2, progress=False, figures=False)
    assert (r2.computed, r2.resumed, r2.runs) == (5, 19, 24)
    assert not [f for f in os.listdir(out / "runs") if f.endswith(".tmp")]
    pd.testing.assert_frame_equal(
        r2.frame().drop(columns=["elapsed_s", "worker"]), df.drop(columns=["elapsed_s", "worker"])
    )
    # extend the same sweep to more runs: only the new ones run
    r3 = run_sweep(
        s, out, runs=30, runner=analytic_runner, workers=1, progress=False, figures=False
    )
    assert (r3.computed, r3.runs) == (6, 30)
    # failed runs count as finished, unless asked to retry them
    r4 = run_sweep(
        s,
        out,
        runs=30,
        runner=analytic_runner,
        workers=1,
        progress=False,
        figures=False,
        retry_failed=True,
    )
    assert (r4.computed, r4.runs, r4.failed) == (10, 30, 10)
    # a different sweep is refused in the same folder
    with pytest.raises(SweepError, match="different sweep|holds results"):
        run_sweep(spec(seed=99), out, runner=analytic_runner, progress=False)


def test_local_pool_retries_the_run_of_a_worker_killed_from_outside(tmp_path):
    """SIGKILL of a worker from outside (as the OOM killer): the sweep loses no run; at
    most the run that worker had started is run again, every other run is untouched."""
    import signal

    import psutil

    s = spec(runs=12, overrides={"delay": 0.2})
    killed = []

    def kill_one(rec):
        if not killed:  # the worker that just finished a run: its next one is queued
            pid = int(rec["worker"].rsplit(":", 1)[1])
            assert pid in {p.pid for p in psutil.Process().children(recursive=True)}
            killed.append(pid)
            os.kill(pid, signal.SIGKILL)

    r = run_sweep(
        s,
        tmp_path / "o",
        runner=analytic_runner,
        workers=2,
        progress=False,
        figures=False,
        on_record=kill_one,
    )
    df = r.frame()
    assert killed and list(df["index"]) == list(range(12)) and r.computed == 12
    assert (df["attempts"] > 1).sum() <= 1 and df["attempts"].max() <= 2
    assert (df.loc[df.status == "failed", "error"].str.startswith("ValueError")).all()


def _tasks(n, attempt=1, runner=analytic_runner, **over):
    from flexjoint.sweep.execute import RunTask

    return [
        RunTask(
            index=i,
            cell=0,
            scenario="unused",
            overrides={"a": 1.0, "b": 0.5, **{k: v[i] for k, v in over.items()}},
            runner=runner,
            attempt=attempt,
        )
        for i in range(n)
    ]


def test_local_pool_worker_killed_between_runs_costs_no_attempt():
    """A worker killed while it runs nothing (here: it has finished its only run) is not
    a failure of any run: the other worker's run goes on, nobody is charged."""
    import signal

    from flexjoint.sweep.engines import local_records

    gen = local_records(_tasks(2, delay=[0.0, 2.0]), 2)
    first = next(gen)
    os.kill(int(first["worker"].rsplit(":", 1)[1]), signal.SIGKILL)
    recs = {r["index"]: r for r in [first, *gen]}
    assert sorted(recs) == [0, 1]
    assert all(r["status"] == "ok" and r["attempts"] == 1 for r in recs.values()), recs


def test_local_pool_runner_that_cannot_be_pickled_is_a_failed_record():
    from flexjoint.sweep.engines import local_records

    recs = list(local_records(_tasks(3, runner=lambda sc, ov: {}), 2))
    assert sorted(r["index"] for r in recs) == [0, 1, 2]
    assert all(r["status"] == "failed" and "pickle" in r["error"] for r in recs), recs


def _die_at_start(conn):  # a worker process that cannot even start (forked: no pickling)
    os._exit(5)


def test_local_pool_workers_that_die_before_any_run_end_the_sweep(monkeypatch):
    """Workers that die before their first run (a broken environment) are not started
    again forever: after max_attempts x workers such deaths, the runs left are failed
    records that say so."""
    from flexjoint.sweep import engines

    monkeypatch.setattr(engines, "_worker_main", _die_at_start)
    monkeypatch.setattr(
        engines, "_mp_context", lambda: __import__("multiprocessing").get_context("fork")
    )
    recs = list(engines.local_records(_tasks(5), 2))
    assert sorted(r["index"] for r in recs) == list(range(5))
    assert all(r["status"] == "failed" for r in recs)
    assert (
        recs[0]["error"] == "worker process died before its first run (exit status 5; 6 processes)"
    )


def test_dask_engine_asks_the_future_not_its_status(monkeypatch):
    """A Dask run that finished can lose its result when its worker dies before the result
    is fetched; the scheduler recomputes it.  Its status is then "lost" (result() waits
    for the recomputation), or result() raises what the recomputation raised
    (KilledWorker): neither may become a bogus failed record or end the sweep."""
    pytest.importorskip("distributed")
    import distributed
    from distributed.scheduler import KilledWorker

    from flexjoint.sweep import engines

    class Future:
        def __init__(self, fn, task, key):
            self.fn, self.task, self.key = fn, task, key
            lost = task.attempt == 1 and task.index in (2, 5)
            self.status = "lost" if lost and task.index == 2 else "finished"

        def result(self):
            if self.task.attempt == 1 and self.task.index == 5:
                raise KilledWorker(self.key, None, 3)  # its recomputation killed workers
            return self.fn(self.task)  # (recomputed for run 2)

        def exception(self):
            return None  # (after waiting, as Future.exception does)

        def release(self):
            pass

    class Client:
        loop = None

        def run(self, fn):
            pass

        def submit(self, fn, task, *args, pure, key):
            return Future(lambda t: fn(t, *args), task, key)

        def close(self):
            pass

    class AsCompleted:
        def __init__(self, futures, loop=None):
            self.queue = list(futures)

        def add(self, f):
            self.queue.append(f)

        def __iter__(self):
            while self.queue:
                yield self.queue.pop(0)

    monkeypatch.setattr(engines, "_connect", lambda scheduler, workers: (Client(), None))
    monkeypatch.setattr(distributed, "as_completed", AsCompleted)
    recs = {r["index"]: r for r in engines.dask_records(_tasks(8), 2)}
    assert sorted(recs) == list(range(8))
    assert all(r["status"] == "ok" for r in recs.values()), recs[2]
    assert {i: r["attempts"] for i, r in recs.items() if r["attempts"] != 1} == {5: 2}


def test_record_files_are_whole_json(tmp_path):
    s = spec()
    st = RunStore(tmp_path / "o", s)
    st.open()
    st.write({"index": 4, "status": "ok", "metrics": {"x": float("nan")}})
    assert st.done() == {4}
    assert np.isnan(st.records()[0]["metrics"]["x"])
    assert os.listdir(tmp_path / "o" / "runs") == ["r00000004.json"]


# --- a worker that dies is charged to its own run only ------------------------------------
A12 = [round(0.1 * k, 1) for k in range(1, 13)]  # run i has a = A12[i]


def crash_spec(crash_file, how="exit", once=False, runs=12):
    over = {"b": 0.5, "delay": 0.1, "crash_file": str(crash_file), "crash_at": 0.6, "how": how}
    if once:
        over["crash_once"] = True
    return spec(runs=runs, vary=[{"field": "a", "grid": A12}], overrides=over)


@pytest.mark.parametrize("how", ["exit", "segv", "kill"])
def test_a_crashing_run_is_charged_alone(tmp_path, how):
    """Run 5 kills its worker on every attempt (os._exit, SIGSEGV, SIGKILL) while the
    other worker and the queued runs are busy: run 5 alone is failed, after 3 attempts;
    every other run is ok at its first attempt."""
    flag = tmp_path / "crash"
    flag.write_text("")
    r = run_sweep(
        crash_spec(flag, how),
        tmp_path / "o",
        runner=crashing_runner,
        workers=2,
        progress=False,
        figures=False,
    )
    df = r.frame().set_index("index")
    assert list(df.index) == list(range(12)) and r.failed == 1
    assert df.loc[5, "status"] == "failed" and df.loc[5, "attempts"] == 3
    assert df.loc[5, "error"].startswith("worker process died"), df.loc[5, "error"]
    assert df.loc[5, "error"].endswith("3 attempts)"), df.loc[5, "error"]
    others = df.drop(index=5)
    assert (others["status"] == "ok").all(), others[["status", "error"]]
    assert (others["attempts"] == 1).all(), others["attempts"]


def test_a_run_that_dies_once_is_a_success_on_its_second_attempt(tmp_path):
    flag = tmp_path / "crash"
    flag.write_text("")
    r = run_sweep(
        crash_spec(flag, "segv", once=True),
        tmp_path / "o",
        runner=crashing_runner,
        workers=2,
        progress=False,
        figures=False,
    )
    df = r.frame().set_index("index")
    assert r.failed == 0 and (df["status"] == "ok").all()
    assert df["attempts"].to_dict() == {i: 2 if i == 5 else 1 for i in range(12)}
    rec = json.loads((tmp_path / "o" / "runs" / "r00000005.json").read_text())
    assert rec["status"] == "ok" and rec["error"] is None and rec["attempts"] == 2


def test_retry_failed_with_a_crashing_run(tmp_path):
    """--retry-failed re-runs the crashing run alone (its neighbours were never failed);
    once its cause is gone, it is recorded as a success and no failure stays."""
    flag = tmp_path / "crash"
    flag.write_text("")
    s, out = crash_spec(flag), tmp_path / "o"
    kw = dict(runner=crashing_runner, workers=2, progress=False, figures=False)
    r1 = run_sweep(s, out, **kw)
    assert r1.failed == 1 and r1.frame().set_index("index").loc[5, "status"] == "failed"
    r2 = run_sweep(s, out, retry_failed=True, **kw)  # still crashing: the same single failure
    assert (r2.computed, r2.failed, r2.ok) == (1, 1, 11)
    flag.unlink()  # the cause is fixed
    r3 = run_sweep(s, out, retry_failed=True, **kw)
    df = r3.frame().set_index("index")
    assert (r3.computed, r3.failed, r3.ok) == (1, 0, 12)
    assert (df["status"] == "ok").all() and df["error"].isna().all()
    assert {json.loads(p.read_text())["status"] for p in (out / "runs").iterdir()} == {"ok"}


# --- a signal never separates the table from the records on disk --------------------------
@pytest.mark.parametrize("signame", ["SIGINT", "SIGTERM"])
def test_signal_right_after_a_record_is_written_still_tables_it(tmp_path, monkeypatch, signame):
    """The signal arrives the moment the 3rd record file is in place (the window where an
    exception would keep it out of the table): the sweep stops, the pool is stopped, and
    the table holds exactly the records on disk, that one included."""
    import signal

    import psutil

    sig = getattr(signal, signame)
    signal_on_write(monkeypatch, sig)
    before = {p.pid for p in psutil.Process().children(recursive=True)}
    out = tmp_path / "o"
    with pytest.raises(KeyboardInterrupt) as e:
        run_sweep(
            spec(runs=40, overrides={"delay": 0.05}),
            out,
            runner=analytic_runner,
            workers=2,
            progress=False,
            figures=False,
        )
    assert getattr(e.value, "signum", signal.SIGINT) == sig
    on_disk = sorted(int(p.name[1:9]) for p in (out / "runs").glob("r*.json"))
    assert len(on_disk) >= 3 and not list((out / "runs").glob("*.tmp"))
    assert list(pd.read_parquet(out / "results.parquet")["index"]) == on_disk
    # the workers are gone before run_sweep returns, and the handlers are restored
    assert {p.pid for p in psutil.Process().children(recursive=True)} <= before
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL


def test_local_pool_from_a_threaded_process_uses_forkserver_workers(tmp_path):
    """With other threads running (a notebook, a Dask client), workers come from the
    forkserver, not fork; the pipes and the attribution of a death are the same."""
    import threading

    from flexjoint.sweep import engines

    flag = tmp_path / "crash"
    flag.write_text("")
    tasks = [
        replace(
            t,
            overrides={**t.overrides, "a": A12[t.index], "crash_at": 0.3, "crash_file": str(flag)},
        )
        for t in _tasks(6, runner=crashing_runner)
    ]
    stop = threading.Event()
    t = threading.Thread(target=stop.wait, daemon=True)
    t.start()
    try:
        assert engines._mp_context().get_start_method() == "forkserver"
        recs = {r["index"]: r for r in engines.local_records(tasks, 2)}
    finally:
        stop.set()
    assert sorted(recs) == list(range(6))
    assert recs[2]["status"] == "failed" and recs[2]["attempts"] == 3
    assert recs[2]["error"] == "worker process died (exit status 7; 3 attempts)"
    assert all(recs[i]["status"] == "ok" and recs[i]["attempts"] == 1 for i in (0, 1, 3, 4, 5)), [
        (r["index"], r["status"], r["attempts"], r["error"]) for r in recs.values()
    ]


def test_dask_charges_a_worker_death_to_the_run_it_was_executing(tmp_path):
    """On a LocalCluster started by the engine, run 5 kills its worker (SIGSEGV) at every
    attempt; the runs queued on that worker come back with KilledWorker too, but they
    had not started (their start is announced on the scheduler): they are resubmitted
    without an attempt charged.  Run 5 alone fails, after exactly 3 worker deaths."""
    pytest.importorskip("distributed")
    from flexjoint.sweep import engines

    flag = tmp_path / "crash"
    flag.write_text("")
    tasks = [
        replace(
            t,
            overrides={
                **t.overrides,
                "a": A12[t.index],
                "delay": 0.1,
                "crash_at": 0.6,
                "crash_file": str(flag),
                "how": "segv",
            },
        )
        for t in _tasks(12, runner=crashing_runner)
    ]
    recs = {r["index"]: r for r in engines.dask_records(tasks, 2)}
    assert sorted(recs) == list(range(12))
    assert recs[5]["status"] == "failed" and recs[5]["attempts"] == 3
    assert recs[5]["error"] == "worker process died (3 attempts)"
    assert all(recs[i]["status"] == "ok" and recs[i]["attempts"] == 1 for i in recs if i != 5)
    assert len((tmp_path / "crash.deaths").read_text().split()) == 3  # (Dask alone: 12)


def test_local_pool_send_to_a_dying_worker_requeues_the_run(monkeypatch):
    """A worker can be dead (its end of the pipe closed) before is_alive() says so (the
    forkserver reports exits late): the send of a run to it fails. That run is not a
    failure: it goes back to the queue and runs on another worker."""
    from flexjoint.sweep import engines

    real_send = engines._Worker.send
    refused = []

    def send(self, task):
        if task.index == 3 and not refused:
            refused.append(self.proc.pid)
            raise BrokenPipeError(32, "Broken pipe")
        real_send(self, task)

    monkeypatch.setattr(engines._Worker, "send", send)
    recs = {r["index"]: r for r in engines.local_records(_tasks(8, delay=[0.05] * 8), 2)}
    assert refused and sorted(recs) == list(range(8))
    assert all(r["status"] == "ok" for r in recs.values()), recs
    assert recs[3]["attempts"] == 1 and recs[3]["worker"].rsplit(":", 1)[1] != str(refused[0])


def test_a_failed_record_has_the_fields_of_a_run_record():
    """The driver's record of a run that never reached a worker is the one task record
    (flexjoint.sweep.execute.new_record) with its failure filled in: same fields, same
    order, so the store's columns do not depend on where a run failed."""
    from flexjoint.sweep.engines import _failed
    from flexjoint.sweep.execute import new_record

    (task,) = _tasks(1, attempt=2)
    ok = new_record(task)
    bad = _failed(task, "ValueError: no")
    assert list(bad) == [*ok, "elapsed_s"]
    assert bad["status"] == "failed" and bad["error"] == "ValueError: no"
    assert bad["worker"] is None and bad["elapsed_s"] is None
    assert ok["worker"].endswith(f":{os.getpid()}") and ok["status"] == "ok"
    assert {k: bad[k] for k in ("index", "cell", "attempts")} == {
        "index": 0,
        "cell": 0,
        "attempts": 2,
    }
