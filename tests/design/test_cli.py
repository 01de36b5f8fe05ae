import argparse
import json
import os
import subprocess
import sys

import pytest
from fj_design_helpers import REPO

from flexjoint.design import cli

ONEWHEEL = ["--num", "0.095", "--den", "1", "0", "-5.57"]


def harness(argv, capsys):
    """Tiny top-level parser like the lead's flexjoint/cli.py."""
    top = argparse.ArgumentParser(prog="flexjoint")
    sub = top.add_subparsers(dest="command")
    cli.register(sub)
    try:
        args = top.parse_args(argv)
        rc = args.func(args)
    except SystemExit as exc:  # argparse usage errors
        rc = exc.code
    out = capsys.readouterr()
    return rc, out.out, out.err


def run_module(argv):
    env = dict(os.environ, PYTHONPATH=os.path.join(REPO, "src"), MPLBACKEND="Agg")
    p = subprocess.run(
        [sys.executable, "-m", "flexjoint.design.cli", *argv],
        capture_output=True,
        text=True,
        env=env,
        cwd=REPO,
        timeout=120,
    )
    return p.returncode, p.stdout, p.stderr


def test_dob_json_reproduces_eq22(capsys):
    rc, out, err = harness(
        [
            "design",
            "dob",
            *ONEWHEEL,
            "--q",
            "binomial:2,0",
            "--tau",
            "0.2",
            "--ts",
            "0.01",
            "--method",
            "zoh",
            "--json",
        ],
        capsys,
    )
    assert rc == 0 and err == ""
    data = json.loads(out)
    assert [f"{x:.4g}" for x in data["pn_inv_q_z"]["num"]] == ["263.2", "-526.1", "262.8"]
    assert [f"{x:.4g}" for x in data["pn_inv_q_z"]["den"]] == ["1", "-1.902", "0.9048"]
    assert data["q_s"]["den"][0] == 1.0 and data["pn_inv_q_z"]["den"][0] == 1.0
    assert (
        f"{data['tau_bounds']['lower']:.2f}" == "0.01"
        and f"{data['tau_bounds']['upper']:.2f}" == "1.13"
    )
    assert len(data["ss"]["pn_inv_q"]["A"]) == 2
    assert data["warnings"] == []


def test_dob_q31_table(capsys, tmp_path):
    png = tmp_path / "dob.png"
    rc, out, err = harness(
        [
            "design",
            "dob",
            *ONEWHEEL,
            "--q",
            "binomial:3,1",
            "--tau",
            "0.2",
            "--ts",
            "0.01",
            "--plot",
            str(png),
        ],
        capsys,
    )
    assert rc == 0 and png.stat().st_size > 1000
    assert "789.474 z^3 - 2353.58 z^2 + 2338.37 z - 774.272" in out
    assert "0.01 < tau < 1.128 s" in out


def test_dob_kim_3_2(capsys):
    rc, out, err = harness(
        [
            "design",
            "dob",
            "--num",
            "1",
            "--den",
            "2.3",
            "0.01",
            "0",
            "--q",
            "kim:3-2",
            "--tau",
            "0.01",
            "--ts",
            "0.002",
            "--json",
        ],
        capsys,
    )
    assert rc == 0, err
    data = json.loads(out)
    assert data["pn_inv_q_improper"] is True and data["method"] == "zoh+backward_euler"
    # C = c1 s + C0(s): c1 on the velocity error, C0 (the PI part) by --method, as MotorDOB runs it
    assert data["c_z_method"] == "zoh" and data["c1"] == pytest.approx(3 * 2.3 / 0.01 - 0.01)
    assert data["c_z"]["den"] == [1.0, -1.0]
    assert data["tau_bounds"]["upper"] is None  # integrator plant: no upper bound
    assert {"q_s", "pn_inv_q_z", "c_s", "c_z", "c1"} <= set(data)


def test_qfilter_kim_31_table(capsys, tmp_path):
    png = tmp_path / "q.png"
    rc, out, err = harness(
        [
            "design",
            "qfilter",
            "--q",
            "kim:3-1",
            "--tau",
            "0.2",
            "--bn",
            "2.3",
            "--dn",
            "0.01",
            "--ts",
            "0.01",
            "--plot",
            str(png),
        ],
        capsys,
    )
    assert rc == 0, err
    assert "(75 s + 125) / (1 s^3 + 15 s^2 + 75 s + 125)" in out
    assert "phi_max = 53.1301 deg" in out
    assert png.stat().st_size > 1000


def test_qfilter_json(capsys):
    rc, out, _ = harness(
        ["design", "qfilter", "--q", "butterworth:2", "--tau", "0.1", "--json"], capsys
    )
    data = json.loads(out)
    assert rc == 0 and data["dc_gain"] == pytest.approx(1.0) and data["relative_degree"] == 2


@pytest.mark.parametrize(
    "argv,needle",
    [
        (
            ["dob", *ONEWHEEL, "--q", "binomial:1,0", "--tau", "0.2", "--ts", "0.01"],
            "relative degree",
        ),  # improper
        (
            ["dob", *ONEWHEEL, "--q", "binomial:2,2", "--tau", "0.2", "--ts", "0.01"],
            "m: got 2",
        ),  # m <= n
        (["dob", *ONEWHEEL, "--q", "binomial:2,0", "--tau", "0", "--ts", "0.01"], "tau: got 0.0"),
        (
            ["dob", *ONEWHEEL, "--q", "binomial:2,0", "--tau", "0.2", "--ts", "-0.01"],
            "--ts: got -0.01",
        ),
        (
            [
                "dob",
                "--num",
                "-1",
                "2",
                "--den",
                "1",
                "3",
                "2",
                "--q",
                "binomial:2,1",
                "--tau",
                "0.2",
                "--ts",
                "0.01",
            ],
            "minimum-phase",
        ),
        (
            [
                "dob",
                "--num",
                "1",
                "--den",
                "1",
                "3",
                "3",
                "1",
                "--q",
                "binomial:3,0",
                "--tau",
                "0.1",
                "--ts",
                "0.01",
                "--method",
                "exact",
            ],
            "sampling zeros",
        ),
        (
            [
                "dob",
                *ONEWHEEL,
                "--q",
                "binomial:2,0",
                "--tau",
                "0.2",
                "--ts",
                "0.01",
                "--method",
                "euler",
            ],
            "method",
        ),
        (
            ["dob", "--num", "x", "--den", "1", "0", "--q", "Q20", "--tau", "0.2", "--ts", "0.01"],
            "--num",
        ),
        (["dob", *ONEWHEEL, "--q", "Q20", "--tau", "0.2"], "--ts"),
        (["dob", *ONEWHEEL, "--tau", "0.2", "--ts", "0.01"], "--q"),  # argparse error
        (["qfilter", "--q", "kim:3-1", "--tau", "0.2"], "Bn/Dn"),
        (["qfilter", "--q", "binomial:2,0", "--tau", "abc"], "invalid float"),
    ],
)
def test_bad_input_exit_2_one_line(argv, needle, capsys):
    rc, out, err = harness(["design", *argv], capsys)
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("flexjoint design: error: ") and needle in lines[0]
    assert "Traceback" not in err


def test_warning_below_sampling_bound(capsys):
    argv = ["design", "dob", *ONEWHEEL, "--q", "Q20", "--tau", "0.005", "--ts", "0.01", "--json"]
    rc, out, err = harness(argv, capsys)
    assert rc == 0
    assert err.strip().splitlines() == [
        "flexjoint design: warning: tau = 0.005 s is below the sampling bound "
        "0.01 s (Lee & Jung eq. 19)"
    ]
    assert "0.01" in json.loads(out)["warnings"][0]
    rc, out, err = harness(argv + ["--strict"], capsys)
    assert rc == 2 and "error" in err.strip().splitlines()[-1]


def test_module_entry_point_ok():
    rc, out, err = run_module(
        [
            "design",
            "dob",
            *ONEWHEEL,
            "--q",
            "binomial:3,1",
            "--tau",
            "0.2",
            "--ts",
            "0.01",
            "--json",
        ]
    )
    assert rc == 0, err
    data = json.loads(out)
    assert [f"{x:.4g}" for x in data["pn_inv_q_z"]["num"]] == ["789.5", "-2354", "2338", "-774.3"]
    assert [f"{x:.4g}" for x in data["pn_inv_q_z"]["den"]] == ["1", "-2.854", "2.715", "-0.8607"]
    rc, out, err = run_module(
        ["qfilter", "--q", "kim:3-2", "--tau", "0.01", "--bn", "2.3", "--dn", "0.01"]
    )
    assert rc == 0 and "C(s)" in out


def test_module_entry_point_errors():
    rc, out, err = run_module(
        ["dob", *ONEWHEEL, "--q", "binomial:1,0", "--tau", "0.2", "--ts", "0.01"]
    )
    assert rc == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    rc, out, err = run_module(["dob", "--q", "Q20"])
    assert rc == 2 and len(err.strip().splitlines()) == 1
