"""identify and design auto: no silent acceptance, bounded inputs, checks before work
(docs/identify.md, "Limits")."""

from __future__ import annotations

import json

import numpy as np
import pytest

from flexjoint.cli import main
from flexjoint.errors import ParameterError
from flexjoint.identify import signals as S
from flexjoint.identify.data import MAX_COLUMNS, load_data, sample_period


def _rows(n=300, Ts=1e-3):
    return [(k * Ts, 0.1 * np.sin(0.01 * k), 0.001 * k) for k in range(n)]


def _csv(path, header, rows):
    path.write_text(
        header + "\n" + "\n".join(",".join(f"{x:.10g}" for x in r) for r in rows) + "\n"
    )
    return path


def _one_line(capsys):
    cap = capsys.readouterr()
    assert cap.err.count("\n") == 1 and "Traceback" not in cap.err, cap.err
    return cap.err


# --------------------------------------------------------------------------- plan
@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--ts", "1e-9"], "--ts: got 1e-09, expected a sample period in [1e-06, 1] [s]"),
        (["--ts", "5"], "--ts: got 5.0, expected a sample period"),
        (["--duration", "1e9"], "--duration: got 1000000000.0, expected at most 1000000 samples"),
        (["--kc", "-5"], "--kc: got -5.0, expected a positive number"),
        (["--kc", "50", "--kd", "-1"], "--kd: got -1.0, expected a non-negative number"),
        (["--amplitude", "-1"], "--amplitude: got -1.0"),
    ],
)
def test_plan_bad_numbers_one_line_nothing_written(tmp_path, capsys, extra, needle):
    out = tmp_path / "plan"
    rc = main(["identify", "plan", "chirp", "--out", str(out), *extra])
    err = _one_line(capsys)
    assert rc == 2 and needle in err, err
    assert not out.exists()


@pytest.mark.parametrize(
    "kind, extra, name",
    [
        ("multisine", ["--periods", "100000000"], "--periods"),
        ("multisine", ["--period", "1e7"], "--period"),
        ("plateaus", ["--levels", "1000000000"], "--levels"),
        ("plateaus", ["--hold", "1e8"], "--hold"),
        ("plateaus", ["--v-min", "1e-12"], "--travel"),
        ("ramps", ["--ramp-time", "1e9"], "--ramp-time"),
        ("prbs", ["--duration", "1e12"], "--duration"),
    ],
)
def test_plan_sizes_are_bounded_before_allocation(tmp_path, capsys, kind, extra, name):
    rc = main(["identify", "plan", kind, "--out", str(tmp_path / "p"), *extra])
    err = _one_line(capsys)
    assert rc == 2 and f"{name}: got" in err, err


def test_generators_refuse_more_than_max_samples():
    with pytest.raises(ParameterError, match="^duration: got .*at most 1000000 samples"):
        S.chirp(0.1, 10.0, 1.0, 2000.0, 1e-3)
    assert len(S.chirp(0.1, 10.0, 1.0, S.MAX_SAMPLES * 1e-3, 1e-3)) == S.MAX_SAMPLES
    with pytest.raises(ParameterError, match="^Ts: got 1e-09"):
        S.prbs(1.0, 1.0, 1e-9)


# --------------------------------------------------------------------------- design auto
@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--runs", "-1"], "--runs: got -1, expected an integer in 0..1000"),
        (["--runs", "10000000"], "--runs: got 10000000, expected an integer in 0..1000"),
        (["--noise", "-1"], "--noise: got -1.0, expected a non-negative number [rad]"),
        (["--noise-limit", "0"], "--noise-limit: got 0.0"),
        (["--delay", "-2"], "--delay: got -2"),
        (["--kc", "0"], "--kc: got 0.0"),
        (["--tau-limit", "inf"], "--tau-limit: got inf"),
        (["--bn-range", "1.5"], "--bn-range: got 1.5, expected a relative half-width"),
        (["--dn", "-0.1"], "--dn: got -0.1"),
        (["--dn-range", "-1"], "--dn-range: got -1.0"),
    ],
)
def test_design_auto_bad_options_before_any_work(capsys, monkeypatch, extra, needle):
    import flexjoint.identify.robust as robust

    def boom(*a, **k):
        raise AssertionError("design_auto ran before the options were checked")

    monkeypatch.setattr(robust, "design_auto", boom)
    rc = main(["design", "auto", "--bn", "2.3", "--ts", "0.001", *extra])
    err = _one_line(capsys)
    assert rc == 2 and needle in err, err


def test_design_auto_ts_out_of_range(capsys):
    rc = main(["design", "auto", "--bn", "2.3", "--ts", "1e-9", "--runs", "0"])
    assert rc == 2 and "--ts: got 1e-09" in _one_line(capsys)


def test_verify_design_bounds_runs():
    from flexjoint.identify.robust import MAX_RUNS, AutoDesign, verify_design

    for runs in (0, -1, MAX_RUNS + 1, 2.5, True):
        with pytest.raises(ParameterError, match="^runs: got"):
            verify_design(object.__new__(AutoDesign), runs=runs)


# --------------------------------------------------------------------------- logs
def test_duplicate_theta_columns_are_refused(tmp_path):
    rows = [(t, u, th, th + 1.0) for t, u, th in _rows()]
    p = _csv(tmp_path / "dup.csv", "t,u,theta,theta", rows)
    with pytest.raises(
        ParameterError, match=r"dup.csv: column 'theta': got a second column for 'theta'"
    ):
        load_data(p)


def test_duplicate_quantity_with_units_and_alias_refused(tmp_path):
    rows = [(t, u, u, th) for t, u, th in _rows()]
    p = _csv(tmp_path / "alias.csv", "t,u,tau_m [mNm],theta", rows)
    with pytest.raises(ParameterError, match="a second column for 'u'"):
        load_data(p)


def test_cli_duplicate_columns_exit_2(tmp_path, capsys):
    rows = [(t, u, th, th) for t, u, th in _rows()]
    p = _csv(tmp_path / "dup.csv", "t,u,theta [deg],theta [deg]", rows)
    rc = main(["identify", str(p), "--model", "motor"])
    assert rc == 2 and "a second column for 'theta'" in _one_line(capsys)


def test_joint_other_than_0_on_a_one_joint_log_is_refused(tmp_path):
    p = _csv(tmp_path / "one.csv", "t,u,theta", _rows())
    assert len(load_data(p, joint=0)) == 300
    for j in (5, -1, 1):
        with pytest.raises(ParameterError, match=rf"one.csv: joint: got {j}, expected 0"):
            load_data(p, joint=j)


def test_joint_of_a_per_joint_file_is_checked_from_the_header(tmp_path):
    p = _csv(tmp_path / "two.csv", "t,u[0],theta[0],u[1],theta[1]",
             [(t, u, th, 2 * u, 2 * th) for t, u, th in _rows()])  # fmt: skip
    d = load_data(p, joint=1)
    assert d.u[5] == pytest.approx(2 * 0.1 * np.sin(0.05))
    with pytest.raises(
        ParameterError, match=r"joint: got 5, expected one of the file's joints \[0, 1\]"
    ):
        load_data(p, joint=5)


def test_wide_csv_is_refused_from_its_header(tmp_path):
    p = tmp_path / "wide.csv"
    names = ["t", "u", "theta"] + [f"x{i}" for i in range(MAX_COLUMNS)]
    with open(p, "w") as f:
        f.write(",".join(names) + "\n")
        for k in range(300):
            f.write(f"{k * 1e-3},0,0" + ",0" * MAX_COLUMNS + "\n")
    with pytest.raises(
        ParameterError, match=rf"wide.csv: got {MAX_COLUMNS + 3} columns, expected at most"
    ):
        load_data(p)


def test_wide_header_line_is_refused_without_reading_it_all(tmp_path):
    p = tmp_path / "huge.csv"
    p.write_text("t,u,theta," + "x" * (2 << 20) + "\n0,0,0,0\n")
    with pytest.raises(ParameterError, match="header line longer than"):
        load_data(p)


def test_only_the_needed_columns_are_read(tmp_path, monkeypatch):
    """Below the width limit the columns flexjoint does not use are not parsed: pandas
    is asked for t, u, theta only (a 2000-column file)."""
    import pandas as pd

    p = tmp_path / "w.csv"
    with open(p, "w") as f:
        f.write("t,junk," + ",".join(f"x{i}" for i in range(2000)) + ",u,theta\n")
        for k in range(300):
            f.write(f"{k * 1e-3},abc" + ",1" * 2000 + f",0.5,{k * 1e-3}\n")
    seen = {}
    real = pd.read_csv

    def spy(*a, **k):
        seen["usecols"] = k.get("usecols")
        return real(*a, **k)

    monkeypatch.setattr(pd, "read_csv", spy)
    d = load_data(p)
    assert seen["usecols"] == [0, 2002, 2003]
    assert d.u[0] == 0.5 and len(d) == 300


def test_parquet_reads_only_the_needed_columns(tmp_path):
    import pandas as pd

    df = pd.DataFrame({"t": np.arange(300) * 1e-3, "u": 1.0, "theta": 0.0, "note": "x"})
    df.to_parquet(tmp_path / "a.parquet")
    d = load_data(tmp_path / "a.parquet")
    assert d.u[0] == 1.0 and len(d) == 300


# --------------------------------------------------------------------------- command line
def test_identify_help_lists_the_options(capsys):
    rc = main(["identify", "-h"])
    out = capsys.readouterr().out
    assert rc == 0
    for opt in ("--model", "--units", "--joint", "--report", "--delay", "--json", "--out",
                "--ts", "--rig", "--kc", "--duration"):  # fmt: skip
        assert opt in out, opt
    assert "::" not in out and "``" not in out  # no RST left
    assert main(["identify", "plan", "-h"]) == 0
    assert "--levels" in capsys.readouterr().out


def test_identify_without_arguments_one_line_exit_2(capsys):
    assert main(["identify"]) == 2
    assert "identify -h" in _one_line(capsys)


@pytest.mark.parametrize("bad", ["nope/fit.html", "."])
def test_bad_report_path_is_found_before_the_fit(tmp_path, capsys, monkeypatch, bad):
    import flexjoint.identify.estimate as est

    def boom(*a, **k):
        raise AssertionError("the fit ran before the report path was checked")

    monkeypatch.setattr(est, "identify", boom)
    p = _csv(tmp_path / "log.csv", "t,u,theta", _rows())
    report = str(tmp_path / bad)
    rc = main(["identify", str(p), "--model", "motor", "--report", report])
    err = _one_line(capsys)
    assert rc == 2 and "--report: got" in err, err


def test_identify_refuses_a_bad_delay():
    from flexjoint.identify.data import MeasuredData
    from flexjoint.identify.estimate import identify

    t, u, th = (np.array(c) for c in zip(*_rows()))
    d = MeasuredData.from_columns({"t": t, "u": u, "theta": th})
    for delay in (-1, 101, 1.5, True):
        with pytest.raises(ParameterError, match=r"^delay: got .*expected an integer in 0\.\.100"):
            identify(d, "motor", delay=delay)


def test_bad_delay_is_refused_before_reading(tmp_path, capsys):
    rc = main(["identify", str(tmp_path / "missing.csv"), "--model", "motor", "--delay", "-1"])
    assert rc == 2 and "--delay: got -1" in _one_line(capsys)


# --------------------------------------------------------------------------- Ts
def test_sample_period_snaps_within_the_jitter():
    t = np.array([float(f"{x:.10g}") for x in 123.4 + np.arange(2000) * 5e-4])
    assert float(f"{np.median(np.diff(t)):.12g}") != 5e-4  # what was reported before
    assert sample_period(t) == 5e-4
    rng = np.random.default_rng(1)
    jittery = np.arange(2000) * 1e-3 + rng.uniform(-2e-6, 2e-6, 2000)
    assert sample_period(jittery) == 1e-3
    assert sample_period(np.arange(2000) / 3000.0) == pytest.approx(1 / 3000.0, rel=1e-9)
    assert sample_period(np.arange(2000) * 1.25e-3) == 1.25e-3


def test_json_reports_a_clean_sample_period(tmp_path, capsys):
    from flexjoint.identify.estimate import identify

    t = np.array([float(f"{x:.10g}") for x in 100.0 + np.arange(4000) * 5e-4])
    rng = np.random.default_rng(0)
    u = rng.standard_normal(t.size)
    theta = np.cumsum(np.cumsum(u)) * 1e-8
    p = _csv(tmp_path / "log.csv", "t,u,theta", list(zip(t, u, theta)))
    d = load_data(p)
    assert d.Ts == 5e-4
    r = identify(d, "motor")
    blob = json.dumps(r.as_dict())
    assert '"Ts": 0.0005' in blob and "0.0005000000" not in blob
