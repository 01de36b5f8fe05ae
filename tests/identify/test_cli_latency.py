"""`flexjoint identify --latency / --latency-tol`: a stated measurement latency reaches
the fit, and bad values are one line naming the option, exit status 2."""

from __future__ import annotations

import json

import numpy as np
import pytest
from fj_motor_rig import generate

from flexjoint.cli import main


@pytest.fixture(scope="module")
def motor_csv(tmp_path_factory):
    lg = generate(0, tau_noise=0.01, duration=6.0, latency=0.3)
    path = tmp_path_factory.mktemp("lat") / "motor.csv"
    cols = np.column_stack([lg["t"], lg["u"], lg["theta"], lg["tau_s"]])
    np.savetxt(path, cols, delimiter=",", header="t,u,theta,tau_s", comments="", fmt="%.12g")
    return path


def test_a_stated_latency_reaches_the_motor_fit(motor_csv, capsys):
    rc = main(["identify", str(motor_csv), "--model", "motor", "--latency", "0.0013", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert out["info"]["delay_samples"] == 1
    assert out["info"]["latency_s"] == pytest.approx(1.3e-3)
    assert out["info"]["systematic"]["timing_s"] == pytest.approx(1e-4)  # a tenth of Ts
    rc = main(
        ["identify", str(motor_csv), "--model", "motor", "--latency", "0.0013"]
        + ["--latency-tol", "2e-4", "--json"]
    )
    out = json.loads(capsys.readouterr().out)
    assert out["info"]["systematic"]["timing_s"] == pytest.approx(2e-4)


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--latency", "-0.001"], "--latency: got -0.001, expected a time >= 0 [s]"),
        (["--latency", "nan"], "--latency: got nan, expected a time >= 0 [s]"),
        (["--latency", "100"], "--latency: got 100.0, expected a time in [0, 5.999) s"),
        (["--latency-tol", "1e-4"], "--latency-tol: got 0.0001, expected a --latency to go"),
        (
            ["--latency", "0.001", "--latency-tol", "0.01"],
            "--latency-tol: got 0.01, expected a time in [0, 0.001] s",
        ),
        (["--latency", "0.0013", "--delay", "3"], "--delay: got 3, expected 1, the whole samples"),
    ],
)
def test_bad_latency_options_are_one_line(motor_csv, capsys, extra, needle):
    rc = main(["identify", str(motor_csv), "--model", "motor", *extra])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert needle in err, err


def test_latency_is_refused_for_the_joint_model(motor_csv, capsys):
    rc = main(["identify", str(motor_csv), "--model", "joint", "--latency", "0.001"])
    err = capsys.readouterr().err
    assert rc == 2 and "--latency: got 0.001, expected --model motor, stick, tf or friction" in err
