"""The sweep machinery (schema, sampler, store, local engine, resume) with a pure runner.

End-to-end behaviour with the real scenario runner is in test_sweep_e2e.py.
"""

import json
import os

import numpy as np
import pandas as pd
import pytest
from sweep_fakes import analytic_runner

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


def test_local_pool_retries_runs_of_a_dead_worker(tmp_path):
    import signal

    import psutil

    s = spec(runs=12, overrides={"delay": 0.2})
    killed = []

    def kill_one(rec):
        if not killed:  # the pool process that just finished a run: it has another in flight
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
    assert killed and list(df["index"]) == list(range(12))
    assert (df["attempts"] > 1).any()  # the runs in flight were retried
    assert (df.loc[df.status == "failed", "error"].str.startswith("ValueError")).all()


class _SyncPool:
    """A stand-in for ProcessPoolExecutor that runs each task at submit, in this process.

    Pools number ``breaks`` (0 = the first pool made) break on run ``victim``: its future
    reports the broken pool (it was on the worker that died) and the next submit raises
    BrokenProcessPool, as a pool whose manager thread has seen a worker die does.  Every
    other run's future already holds its record when submit returns.
    """

    breaks: set = set()
    victim = -1
    orphan = False  # the victim's future is never resolved (the pool is only marked broken)
    made: list = []

    def __init__(self, max_workers=None, mp_context=None, initializer=None):
        self.will_break = len(self.made) in self.breaks
        self.broken = self._broken = False
        self.made.append(self)

    def submit(self, fn, task):
        from concurrent.futures import Future
        from concurrent.futures.process import BrokenProcessPool

        if self.broken:
            raise BrokenProcessPool(
                "A child process terminated abruptly, the process pool is not usable anymore"
            )
        f = Future()
        if self.will_break and task.index == self.victim:
            self.broken = self._broken = True
            if not self.orphan:
                f.set_exception(
                    BrokenProcessPool("terminated abruptly while the future was running")
                )
        else:
            f.set_result(fn(task))
        return f

    def shutdown(self, wait=True, cancel_futures=False):
        pass


def _tasks(n, attempt=1):
    from flexjoint.sweep.execute import RunTask

    return [
        RunTask(
            index=i,
            cell=0,
            scenario="unused",
            overrides={"a": 1.0, "b": 0.5},
            runner=analytic_runner,
            attempt=attempt,
        )
        for i in range(n)
    ]


def test_local_pool_broken_at_submit_is_retried_on_a_fresh_pool(monkeypatch):
    """submit() raising BrokenProcessPool (the pool broke after the last wait) is a broken
    pool like any other: records already computed are kept, the run on the dead worker is
    charged one attempt, the run whose submit was refused none."""
    import concurrent.futures

    from flexjoint.sweep.engines import local_records

    monkeypatch.setattr(concurrent.futures, "ProcessPoolExecutor", _SyncPool)
    # 2 workers: 4 runs in flight; first pool: runs 0-3 finish, 4 and 5 finish unseen,
    # 6 is on the dead worker, the submit of run 7 raises
    monkeypatch.setattr(_SyncPool, "breaks", {0})
    monkeypatch.setattr(_SyncPool, "victim", 6)
    monkeypatch.setattr(_SyncPool, "made", [])
    recs = list(local_records(_tasks(12), 2))
    assert sorted(r["index"] for r in recs) == list(range(12))
    assert len(_SyncPool.made) == 2
    assert {r["index"]: r["attempts"] for r in recs if r["attempts"] != 1} == {6: 2}
    assert all(r["status"] == "ok" for r in recs)

    # the attempt limit still holds: a run whose pools keep breaking ends as failed
    monkeypatch.setattr(_SyncPool, "breaks", {0, 1, 2})
    monkeypatch.setattr(_SyncPool, "victim", 1)
    monkeypatch.setattr(_SyncPool, "made", [])
    recs = {r["index"]: r for r in local_records(_tasks(4), 2)}
    assert sorted(recs) == [0, 1, 2, 3] and len(_SyncPool.made) == 4
    assert recs[1]["status"] == "failed" and recs[1]["attempts"] == 3
    assert recs[1]["error"] == "worker process died (3 attempts)"
    assert all(recs[i]["status"] == "ok" and recs[i]["attempts"] == 1 for i in (0, 2, 3))


def test_local_pool_marked_broken_with_an_unresolved_future_does_not_hang(monkeypatch):
    """The last run's future is never resolved by a pool marked broken: the wait notices."""
    import concurrent.futures

    from flexjoint.sweep import engines

    monkeypatch.setattr(concurrent.futures, "ProcessPoolExecutor", _SyncPool)
    monkeypatch.setattr(engines, "_POLL_S", 0.05)
    monkeypatch.setattr(_SyncPool, "breaks", {0})
    monkeypatch.setattr(_SyncPool, "victim", 5)
    monkeypatch.setattr(_SyncPool, "orphan", True)
    monkeypatch.setattr(_SyncPool, "made", [])
    recs = {r["index"]: r for r in engines.local_records(_tasks(6), 2)}
    assert sorted(recs) == list(range(6)) and len(_SyncPool.made) == 2
    assert recs[5]["status"] == "ok" and recs[5]["attempts"] == 2


def test_local_pool_worker_dies_just_before_a_submit(tmp_path, monkeypatch):
    """A real pool whose worker is killed, and seen dead, right before the 5th submit: that
    submit raises BrokenProcessPool; the sweep goes on on a fresh pool and loses no run."""
    import concurrent.futures
    import signal
    import time

    real = concurrent.futures.ProcessPoolExecutor
    killed = []

    class KillBeforeSubmit(real):
        calls = 0

        def submit(self, fn, *args, **kwargs):
            type(self).calls += 1
            if type(self).calls == 5:  # runs 0-3 in flight on 2 workers
                p = next(p for p in self._processes.values() if p.is_alive())
                os.kill(p.pid, signal.SIGKILL)
                killed.append(p.pid)
                deadline = time.monotonic() + 30
                while not self._broken and time.monotonic() < deadline:
                    time.sleep(0.005)
                assert self._broken, "the pool did not notice its dead worker"
            return super().submit(fn, *args, **kwargs)

    monkeypatch.setattr(concurrent.futures, "ProcessPoolExecutor", KillBeforeSubmit)
    s = spec(runs=12, overrides={"delay": 0.2})
    r = run_sweep(
        s, tmp_path / "o", runner=analytic_runner, workers=2, progress=False, figures=False
    )
    df = r.frame().set_index("index")
    assert killed and list(df.index) == list(range(12)) and r.computed == 12
    assert (df.loc[[0, 1, 2, 3], "attempts"] > 1).any()  # the runs in flight were retried
    assert df.loc[4, "attempts"] == 1  # its submit was refused: it never ran on that pool
    assert (df.loc[df.status == "failed", "error"].str.startswith("ValueError")).all()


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

        def submit(self, fn, task, pure, key):
            return Future(fn, task, key)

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
