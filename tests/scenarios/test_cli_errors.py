"""CLI error paths: every user or OS error ends in exit status 2 and one line on stderr
(prefix once, no traceback); a failing reproduce worker does not wait for the others."""

import os
import subprocess
import sys
import time
from pathlib import Path

from flexjoint.cli import main as cli_main

# the console script next to this interpreter (not `from conftest import ...`: with
# several test folders collected together, `conftest` may be another folder's)
FLEXJOINT = os.path.join(os.path.dirname(sys.executable), "flexjoint")


def _one_line(*args, cwd=None):
    done = subprocess.run([FLEXJOINT, *args], capture_output=True, text=True, timeout=120, cwd=cwd)
    err = done.stderr.strip()
    assert done.returncode == 2, (done.returncode, done.stderr)
    assert "Traceback" not in done.stderr and err and "\n" not in err, done.stderr
    return err


def test_reproduce_out_below_a_file():
    err = _one_line("reproduce", "--out", "/etc/passwd/x", "leejung-onewheel")
    assert err == "flexjoint reproduce: error: /etc/passwd: File exists", err


def test_reproduce_jobs_zero(tmp_path):
    err = _one_line("reproduce", "--out", str(tmp_path / "r"), "--jobs", "0", "leejung-onewheel")
    assert "--jobs" in err and "'0'" in err and "integer >= 1" in err, err
    assert not (tmp_path / "r").exists()


def test_reproduce_duplicate_id(tmp_path):
    err = _one_line(
        "reproduce", "--out", str(tmp_path / "r"), "leejung-onewheel", "leejung-onewheel"
    )
    assert err.startswith("flexjoint reproduce: error: ids: got ['leejung-onewheel', "), err
    assert err.count("reproduce") == 1 and "expected each scenario once" in err, err
    assert not (tmp_path / "r").exists()


def test_sweep_out_is_a_file(tmp_path):
    f = tmp_path / "plain"
    f.write_text("x")
    err = _one_line("sweep", "kim2014-friction", "--out", str(f), "--quiet", "--no-figures")
    assert err.startswith("flexjoint sweep: error: ") and str(f) in err, err
    # a folder below a regular file: an OSError from mkdir, still one line
    err = _one_line("sweep", "kim2014-friction", "--out", str(f / "sub"), "--quiet", "--no-figures")
    assert err.startswith("flexjoint sweep: error: ") and str(f) in err, err
    assert f.read_text() == "x"


FAIL, SLOW = "leejung-onewheel", "kim2014-testbed"


def fake_work(name, sub, command, allow_native=False):  # module level: picklable (forked pool)
    if os.path.basename(sub) == FAIL:
        time.sleep(0.5)  # let the other worker start its (long) run
        raise ValueError("fake: a worker error")  # (ParameterError does not unpickle)
    time.sleep(60)
    raise AssertionError("not terminated")


def test_reproduce_worker_error_does_not_wait(tmp_path, capsys, monkeypatch):
    import flexjoint.scenarios.cli as scli

    monkeypatch.setattr(scli, "_work", fake_work)
    t0 = time.perf_counter()
    status = cli_main(["reproduce", "--out", str(tmp_path / "r"), "--jobs", "2", FAIL, SLOW])
    elapsed = time.perf_counter() - t0
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and err[-1] == "flexjoint reproduce: error: fake: a worker error", err
    assert elapsed < 20, elapsed
    assert os.listdir(tmp_path) == []  # neither the output nor its temporary folder


def test_run_of_a_sweep_name_says_it_is_a_sweep(tmp_path):
    err = _one_line("run", "kim2014-friction", "--out", str(tmp_path / "r"))
    assert "is a sweep" in err and "flexjoint sweep kim2014-friction" in err, err
    assert not (tmp_path / "r").exists()


def test_run_of_a_mistyped_name_suggests_the_closest(tmp_path):
    err = _one_line("run", "kim2014-testbd", "--out", str(tmp_path / "r"))
    assert "did you mean 'kim2014-testbed'?" in err, err


def test_run_strict_exit_status(tmp_path):
    from flexjoint.scenarios import load, run

    # a claim that cannot hold: the stick's PD residual below zero
    base = load("leejung-onewheel")
    names = base.variants
    claim = f"""
[[claims]]
id = "impossible"
text = "a metric below -1"
metric = "{names[0]}.{base.model.metrics[0].name}"
op = "<"
value = -1.0
"""
    p = tmp_path / "strict.toml"
    src = Path(__file__).parents[2] / "src/flexjoint/scenarios/data/leejung-onewheel.toml"
    p.write_text(src.read_text() + claim)
    ok = subprocess.run(
        [FLEXJOINT, "run", "leejung-onewheel", "--strict", "--out", str(tmp_path / "a")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    holds = all(c["holds"] for c in run(base, keep_results=False).claims)
    assert ok.returncode == (0 if holds else 1), ok.stderr
    bad = subprocess.run(
        [FLEXJOINT, "run", str(p), "--strict", "--out", str(tmp_path / "b")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert bad.returncode == 1, (bad.returncode, bad.stderr)
    assert "--strict" in bad.stderr and "impossible" in bad.stderr, bad.stderr
    assert (tmp_path / "b").is_dir()  # the run directory is still written
    lax = subprocess.run(
        [FLEXJOINT, "run", str(p), "--out", str(tmp_path / "c")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert lax.returncode == 0, lax.stderr


CRASH = "letien-step"


def crash_work(name, sub, command, allow_native=False):  # module level: forked workers
    import signal

    import flexjoint.scenarios.cli as scli

    if os.path.basename(sub) == CRASH:
        import faulthandler

        faulthandler.disable()  # (pytest's, inherited: no stack dump of this crash)
        os.kill(os.getpid(), signal.SIGSEGV)  # as a crash in native code
        time.sleep(10)
    return scli._real_work(name, sub, command, allow_native)


def test_reproduce_worker_crash_names_the_scenario_and_keeps_the_others(
    tmp_path, capsys, monkeypatch
):
    """A worker process that dies (here SIGSEGV) is not a traceback: one line names the
    scenario it ran, status 1, and the other scenario's results are written."""
    import json

    import flexjoint.scenarios.cli as scli

    monkeypatch.setattr(scli, "_real_work", scli._work, raising=False)
    monkeypatch.setattr(scli, "_work", crash_work)
    out = tmp_path / "r"
    status = cli_main(["reproduce", "--out", str(out), "--jobs", "2", CRASH, FAIL])
    cap = capsys.readouterr()
    err = cap.err.strip().splitlines()
    assert status == 1, cap.err
    assert "Traceback" not in cap.err
    assert err[-1] == (
        f"flexjoint reproduce: error: {CRASH}: its worker process died (SIGSEGV); "
        f"the other scenarios' results are in {out}"
    ), err
    assert (out / FAIL).is_dir() and not (out / CRASH).exists()
    assert set(json.loads((out / "metrics.json").read_text())) == {FAIL}
    assert (out / "report.html").is_file()
    assert f"{FAIL}." in cap.out  # its claims are printed as usual
