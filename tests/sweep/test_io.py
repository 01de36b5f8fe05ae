"""atomic_write and its users: no temporary file survives a failed write."""

import os
import threading

import numpy as np
import pandas as pd
import pytest

from flexjoint._io import atomic_write, temp_name_pattern
from flexjoint.sim.result import SimulationResult


def _writer(text):
    def write(tmp):
        with open(tmp, "w") as fh:
            fh.write(text)

    return write


class Boom(Exception):
    pass


def test_failed_write_leaves_no_temp_and_keeps_old_content(tmp_path):
    target = tmp_path / "a.json"
    atomic_write(target, _writer("old"))
    assert target.read_text() == "old"

    def half_then_raise(tmp):
        with open(tmp, "w") as fh:
            fh.write("partial")
        raise Boom()

    for exc_fn in (half_then_raise, lambda tmp: (_ for _ in ()).throw(KeyboardInterrupt())):
        with pytest.raises((Boom, KeyboardInterrupt)):
            atomic_write(target, exc_fn)
        assert target.read_text() == "old"
        assert os.listdir(tmp_path) == ["a.json"]


def test_temp_file_is_hidden_sibling_with_pid_and_token(tmp_path):
    seen = []

    def write(tmp):
        seen.append(tmp)
        _writer("x")(tmp)

    atomic_write(tmp_path / "t.parquet", write)
    atomic_write(tmp_path / "t.parquet", write)
    names = [os.path.basename(p) for p in seen]
    assert all(os.path.dirname(p) == str(tmp_path) for p in seen)
    assert names[0] != names[1]
    for n in names:
        m = temp_name_pattern("t.parquet").match(n)
        assert m and int(m.group(1)) == os.getpid(), n
    assert os.listdir(tmp_path) == ["t.parquet"]


def test_replace_failure_removes_temp(tmp_path):
    # os.replace of a file over a directory fails after write_fn succeeded
    (tmp_path / "d").mkdir()
    with pytest.raises(OSError):
        atomic_write(tmp_path / "d", _writer("x"))
    assert os.listdir(tmp_path) == ["d"] and os.listdir(tmp_path / "d") == []


def test_durable_write(tmp_path, monkeypatch):
    synced = []
    real = os.fsync

    def fsync(fd):
        synced.append(fd)
        real(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    target = tmp_path / "sub" / "r.json"
    target.parent.mkdir()
    atomic_write(target, _writer("durable"), durable=True)
    assert target.read_text() == "durable"
    assert len(synced) == (2 if hasattr(os, "O_DIRECTORY") else 1)  # file, then directory
    assert os.listdir(target.parent) == ["r.json"]
    synced.clear()
    atomic_write(target, _writer("fast"))
    assert target.read_text() == "fast" and synced == []


def test_concurrent_threads_do_not_collide(tmp_path):
    target = tmp_path / "c.txt"
    errors = []
    barrier = threading.Barrier(4)

    def work(k):
        def write(tmp):
            with open(tmp, "w") as fh:
                barrier.wait(timeout=5)  # all four temp files exist at the same time
                fh.write(str(k) * 1000)

        try:
            atomic_write(target, write)
        except BaseException as e:  # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    text = target.read_text()
    assert len(text) == 1000 and len(set(text)) == 1
    assert os.listdir(tmp_path) == ["c.txt"]


def _result():
    n = 5
    t = np.linspace(0.0, 0.04, n)
    z = np.zeros((n, 1))
    return SimulationResult(
        t=t,
        q=z,
        dq=z,
        theta=z,
        dtheta=z,
        z=z,
        tau_s=z,
        tau_f=z,
        u=z,
        tau_ext_link=z,
        tau_ext_motor=z,
        q_d=z,
        signals={},
    )


def test_to_parquet_on_unwritable_target_leaves_no_temp(tmp_path):
    r = _result()
    ok = tmp_path / "ok.parquet"
    r.to_parquet(ok)
    assert len(pd.read_parquet(ok)) == 5
    (tmp_path / "busy.parquet").mkdir()  # a directory in the way: the rename fails
    with pytest.raises(OSError):
        r.to_parquet(tmp_path / "busy.parquet")
    assert sorted(os.listdir(tmp_path)) == ["busy.parquet", "ok.parquet"]
    with pytest.raises(OSError):  # no such folder: the write itself fails
        r.to_parquet(tmp_path / "missing" / "x.parquet")
    assert sorted(os.listdir(tmp_path)) == ["busy.parquet", "ok.parquet"]


def test_store_cleans_table_temporaries(tmp_path):
    from flexjoint.sweep import load_sweep
    from flexjoint.sweep.store import RunStore

    spec = load_sweep(
        {
            "name": "io",
            "scenario": "unused",
            "runs": 2,
            "seed": 1,
            "vary": [{"field": "a", "grid": [1.0, 2.0]}],
        }
    )
    st = RunStore(tmp_path / "o", spec)
    st.open()
    out = tmp_path / "o"
    stale = [
        ".results.parquet.4242.0a1b2c.tmp",
        "results.parquet.4242.tmp",
        ".sweep.json.77.ff00.tmp",
    ]
    for n in stale:
        (out / n).write_text("x")
    (out / "runs" / ".r00000001.json.12.ab.tmp").write_text("{")
    (out / "notes.tmp").write_text("mine")  # not ours: left alone
    st.clean_temporaries()
    assert sorted(os.listdir(out)) == ["notes.tmp", "runs", "sweep.json"]
    assert os.listdir(out / "runs") == []
    st.write({"index": 1, "status": "ok", "metrics": {"m": 1.0}})
    path = st.write_table()
    assert os.path.basename(path) == "results.parquet"
    assert list(pd.read_parquet(path)["index"]) == [1]
    assert sorted(os.listdir(out)) == ["notes.tmp", "results.parquet", "runs", "sweep.json"]
