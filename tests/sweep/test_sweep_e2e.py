"""End to end with the real scenario runner: a shortened kim2014-testbed (12 s instead of
45 s, the metric windows moved inside) under friction, inertia and Q time-constant
variations.  Engines: the local one (threads; the process pool against threads is in
test_sweep_threads.py), and a real Dask cluster of two worker processes on loopback
started here."""

import json
import os
import signal
import subprocess
import sys
import time

import pandas as pd
import psutil
import pytest
from sweep_fakes import kim_short_sweep

from flexjoint.cli import main as cli_main
from flexjoint.sweep import load_sweep, reproduce_run, run_sweep

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PY = sys.executable
RUNS = 24
VOLATILE = ["elapsed_s", "worker", "attempts"]  # where and how fast, not what

SHORT = kim_short_sweep(
    "kim2014-short",
    "kim2014-testbed, 12 s, for tests",
    RUNS,
    11,
    extra="""
[[vary]]
field = "drive.B"
dist = "uniform"
low = -0.3
high = 0.3
mode = "relative"
""",
)


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("sweepfile") / "kim2014-short.toml"
    p.write_text(SHORT)
    return str(p)


@pytest.fixture(scope="module")
def reference(sweep_file, tmp_path_factory):
    """The sweep on the local engine (2 threads): the table every other run must match."""
    out = tmp_path_factory.mktemp("ref") / "out"
    res = run_sweep(sweep_file, out, workers=2, progress=False)
    return res, res.frame()


@pytest.fixture(scope="module")
def cluster(reference):  # after the local reference: keeps that process single-threaded
    from distributed import LocalCluster

    c = LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, host="127.0.0.1", dashboard_address=None
    )
    yield c
    c.close()


def stable(df):
    return df.drop(columns=VOLATILE).reset_index(drop=True)


def test_local_sweep_table_and_figures(reference, sweep_file):
    res, df = reference
    assert res.runs == RUNS and res.ok + res.diverged + res.failed == RUNS
    assert list(df["index"]) == list(range(RUNS))
    assert res.failed == 0
    # the 3 ms Q time constant destabilises some low-inertia samples; they are rows too
    div = df[df.status == "diverged"]
    assert len(div) > 0 and (div["param:variants.dob.controllers.0.tau"] == 0.003).all()
    assert div["diverged_t"].between(0.0, 12.0).all()
    assert div["diverged_state"].str.startswith("dob:").all()
    ok = df[df.status == "ok"]
    assert ok["metric:dob.realised_stiffness"].between(45, 55).all()
    # varied parameters as applied: f_s moves with f_c, B within +-30 %
    assert (df["param:friction.f_s"] / df["param:friction.f_c"]).sub(
        14.0 / 12.0
    ).abs().max() < 1e-12
    assert df["draw:friction.f_c"].between(-0.5, 1.0).all()
    assert df["param:drive.B"].between(2.3 * 0.7, 2.3 * 1.3).all()
    claims = [c for c in df.columns if c.startswith("claim:")]
    assert "claim:dob-stiffness" in claims and df["claim:dob-stiffness"].dtype == "boolean"
    for f in res.figures:
        assert os.path.getsize(f) > 5000
    # any run is reproducible alone from (seed, index)
    rec = reproduce_run(load_sweep(sweep_file), 7)
    row = df.loc[df["index"] == 7].iloc[0]
    assert rec["status"] == row["status"]
    assert rec["metrics"]["dob.realised_stiffness"] == pytest.approx(
        row["metric:dob.realised_stiffness"], rel=1e-12, nan_ok=True
    )


def test_same_table_on_dask(reference, cluster, sweep_file, tmp_path):
    _, ref = reference
    res = run_sweep(
        sweep_file,
        tmp_path / "dask",
        engine="dask",
        scheduler=cluster.scheduler_address,
        progress=False,
        figures=False,
    )
    assert res.computed == RUNS
    pd.testing.assert_frame_equal(stable(res.frame()), stable(ref))


def test_dask_worker_killed_mid_sweep(reference, cluster, sweep_file, tmp_path):
    _, ref = reference
    mine = {p.pid for p in psutil.Process().children(recursive=True)}
    killed = []

    def kill(rec):
        # the worker that just finished a run has more queued: kill it while it runs one
        if not killed:
            pid = int(rec["worker"].rsplit(":", 1)[1])
            assert pid in mine  # a worker process of the cluster started by this test
            time.sleep(0.05)  # it has started its next queued run (runs take ~0.1-0.3 s)
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    res = run_sweep(
        sweep_file,
        tmp_path / "dask-kill",
        engine="dask",
        scheduler=cluster.scheduler_address,
        progress=False,
        figures=False,
        on_record=kill,
    )
    assert killed and not _gone(killed)
    df = res.frame()
    assert sorted(os.listdir(tmp_path / "dask-kill" / "runs")) == [
        f"r{i:08d}.json" for i in range(RUNS)
    ]
    assert list(df["index"]) == list(range(RUNS))  # every run exactly once
    pd.testing.assert_frame_equal(stable(df), stable(ref))
    # the cluster heals: the nanny restarted the worker
    from distributed import Client

    with Client(cluster.scheduler_address, timeout="10s") as c:
        c.wait_for_workers(2, timeout=30)


def _cli(*args):
    return [PY, "-m", "flexjoint.cli", "sweep", *args]


def _wait_records(folder, n, proc, timeout=90):
    t0 = time.time()
    while time.time() - t0 < timeout:
        if (
            os.path.isdir(folder)
            and len([f for f in os.listdir(folder) if f.endswith(".json")]) >= n
        ):
            return
        if proc.poll() is not None:
            raise AssertionError(f"sweep ended early: {proc.returncode} {proc.stderr.read()}")
        time.sleep(0.05)
    raise AssertionError("no records appeared")


def _gone(pids, timeout=10.0):
    t0 = time.time()
    while time.time() - t0 < timeout:
        alive = [p for p in pids if psutil.pid_exists(p) and psutil.Process(p).status() != "zombie"]
        if not alive:
            return []
        time.sleep(0.1)
    return alive


# The CLI test extends the sweep to RUNS_CLI runs (run i is the same whatever the total),
# so that interrupting it after a few records cannot race with its normal end, even on an
# idle machine where the 24-run sweep finishes in about a second.
RUNS_CLI = 160


def _default_sigint():
    """Child set-up: a shell running the suite in the background (CI) starts it with
    SIGINT ignored, which the sweep would inherit; Ctrl-C must reach it here."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _stop_after(args, runs_dir, n, sig, env=None):
    """Start ``flexjoint sweep ARGS``, send ``sig`` once ``n`` records are on disk; return
    (status, stderr, indices on disk), having checked that the table holds exactly those."""
    p = subprocess.Popen(
        _cli(*args),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=REPO,
        preexec_fn=_default_sigint,
    )
    _wait_records(runs_dir, n, p)
    kids = [c.pid for c in psutil.Process(p.pid).children(recursive=True)]
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    assert "Traceback" not in err, err
    assert not _gone(kids), "pool processes outlived the interrupted sweep"
    names = os.listdir(runs_dir)
    assert all(f.endswith(".json") for f in names), names  # whole records only
    on_disk = sorted(int(f[1:9]) for f in names)
    table = pd.read_parquet(runs_dir.parent / "results.parquet")
    assert list(table["index"]) == on_disk  # every finished run, and only those
    return p.returncode, err, on_disk


def test_cli_ctrl_c_tables_every_finished_run(sweep_file, tmp_path):
    """Ctrl-C: status 130 and the resume line; the table holds exactly the records on
    disk (a record written as the signal arrives included), no pool process is left."""
    out = tmp_path / "int"
    args = (sweep_file, "--out", str(out), "--workers", "2", "--no-figures", "--quiet")
    status, err, on_disk = _stop_after(
        args + ("--runs", str(RUNS_CLI)), out / "runs", 3, signal.SIGINT
    )
    assert status == 130 and "resume" in err.splitlines()[-1], (status, err)
    assert 3 <= len(on_disk) < RUNS_CLI


def test_cli_interrupted_and_killed_then_resumed(reference, sweep_file, tmp_path):
    _, ref = reference
    out = tmp_path / "cli"
    runs_dir = out / "runs"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    args = (
        sweep_file,
        "--out",
        str(out),
        "--workers",
        "2",
        "--no-figures",
        "--runs",
        str(RUNS_CLI),
    )

    # Ctrl-C: status 130, the finished runs are kept and already tabled
    status, err, on_disk = _stop_after(args, runs_dir, 3, signal.SIGINT, env)
    assert status == 130 and "resume" in err.splitlines()[-1], (status, err)
    n_int = len(on_disk)
    assert n_int < RUNS_CLI

    # SIGKILL of the sweep process while runs are in flight
    p = subprocess.Popen(
        _cli(*args), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=REPO
    )
    _wait_records(runs_dir, n_int + 3, p)
    kids = [c.pid for c in psutil.Process(p.pid).children(recursive=True)]
    os.kill(p.pid, signal.SIGKILL)
    p.communicate(timeout=30)
    left = _gone(kids)
    for pid in left:  # never leave processes behind, but fail: workers must follow the parent
        os.kill(pid, signal.SIGKILL)
    assert not left, f"pool processes outlived the killed sweep: {left}"
    n_kill = len([f for f in os.listdir(runs_dir) if f.endswith(".json")])
    assert n_int + 3 <= n_kill < RUNS_CLI

    # resume: only the missing runs are computed; every run present exactly once
    done = subprocess.run(
        _cli(*args, "--json", "--quiet"),
        capture_output=True,
        text=True,
        env=env,
        cwd=REPO,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    assert summary["runs"] == RUNS_CLI and summary["computed"] == RUNS_CLI - n_kill
    assert summary["resumed"] == n_kill
    assert summary["ok"] + summary["diverged"] + summary["failed"] == RUNS_CLI
    assert sorted(os.listdir(runs_dir)) == [f"r{i:08d}.json" for i in range(RUNS_CLI)]
    df = pd.read_parquet(summary["table"])
    assert list(df["index"]) == list(range(RUNS_CLI))
    # the first RUNS runs are the reference sweep's, value for value
    pd.testing.assert_frame_equal(stable(df.iloc[:RUNS]), stable(ref))


def test_cli_sigterm_stops_like_ctrl_c(sweep_file, tmp_path):
    """SIGTERM (a batch system's stop, `kill`): status 143 after writing the table of
    exactly the records on disk, no pool process left."""
    out = tmp_path / "term"
    args = (sweep_file, "--out", str(out), "--workers", "2", "--no-figures", "--quiet")
    status, err, on_disk = _stop_after(
        args + ("--runs", str(RUNS_CLI)), out / "runs", 3, signal.SIGTERM
    )
    assert status == 143, (status, err)
    assert err.strip().splitlines()[-1] == (
        "flexjoint sweep: interrupted (SIGTERM); finished runs are saved, run the same "
        "command again to resume"
    ), err
    assert 3 <= len(on_disk) < RUNS_CLI


def _one_line_error(capsys, argv):
    status = cli_main(argv)
    err = capsys.readouterr().err.strip()
    assert status == 2 and "\n" not in err and "Traceback" not in err, err
    return err


def test_bad_input(sweep_file, tmp_path, capsys):
    # an unknown scenario field fails before any run starts
    bad = tmp_path / "bad-field.toml"
    bad.write_text(SHORT.replace('field = "drive.B"', 'field = "drive.Bx"'))
    err = _one_line_error(capsys, ["sweep", str(bad), "--out", str(tmp_path / "o1"), "--quiet"])
    assert "drive.Bx" in err
    assert not (tmp_path / "o1").exists()
    # an invalid distribution
    bad.write_text(SHORT.replace("low = -0.3\nhigh = 0.3", "low = 0.3\nhigh = -0.3"))
    err = _one_line_error(capsys, ["sweep", str(bad), "--out", str(tmp_path / "o2"), "--quiet"])
    assert "bad-field.toml: vary.2 (drive.B).low: got 0.3, expected a value below high" in err
    # an unknown sweep name
    err = _one_line_error(capsys, ["sweep", "no-such-sweep", "--quiet"])
    assert "kim2014-friction" in err
    # a scheduler that cannot be reached: status 2, the runs already saved stay
    out = tmp_path / "o3"
    assert (
        cli_main(
            [
                "sweep",
                sweep_file,
                "--out",
                str(out),
                "--runs",
                "3",
                "--workers",
                "1",
                "--quiet",
                "--no-figures",
            ]
        )
        == 0
    )
    capsys.readouterr()
    before = sorted(os.listdir(out / "runs"))
    t0 = time.time()
    err = _one_line_error(
        capsys,
        [
            "sweep",
            sweep_file,
            "--out",
            str(out),
            "--engine",
            "dask",
            "--scheduler",
            "tcp://127.0.0.1:9",
            "--quiet",
        ],
    )
    assert "--scheduler" in err and "tcp://127.0.0.1:9" in err and time.time() - t0 < 30
    assert sorted(os.listdir(out / "runs")) == before and len(before) == 3
    err = _one_line_error(
        capsys, ["sweep", sweep_file, "--scheduler", "tcp://127.0.0.1:9", "--quiet"]
    )
    assert "--engine dask" in err


def test_cli_dask_local_cluster(reference, sweep_file, tmp_path):
    """--engine dask without --scheduler: the CLI starts (and stops) its own LocalCluster."""
    _, ref = reference
    done = subprocess.run(
        _cli(
            sweep_file,
            "--out",
            str(tmp_path / "d"),
            "--engine",
            "dask",
            "--workers",
            "2",
            "--runs",
            "6",
            "--json",
            "--quiet",
            "--no-figures",
        ),
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    assert (summary["runs"], summary["engine"], summary["workers"]) == (6, "dask", 2)
    df = pd.read_parquet(summary["table"])
    first = ref[ref["index"] < 6]
    assert set(df.columns) <= set(first.columns)  # (divergence columns only where any diverged)
    pd.testing.assert_frame_equal(stable(df), stable(first[list(df.columns)]))
