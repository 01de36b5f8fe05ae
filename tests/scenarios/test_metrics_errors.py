"""Metric definitions that used to give silently wrong results: a misspelled end-effector
frame, an explicit ``series = "q"`` on ``effort_noise``, a typo in a series name."""

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from flexjoint.scenarios import load, run
from flexjoint.scenarios.loader import ScenarioError, data_dir
from flexjoint.scenarios.metrics import _detrended, compute_all, series

# the console script next to this interpreter (not `from conftest import ...`: with
# several test folders collected together, `conftest` may be another folder's)
FLEXJOINT = os.path.join(os.path.dirname(sys.executable), "flexjoint")

BASE = """name = "metric-test"
title = "metric definitions"
duration = 0.6
h = 1e-4
log_every = 10
[robot]
kind = "inertia"
J = [1.0]
[drive]
B = 2.3
K = 2e4
D = 10.0
[sensors]
theta_noise = 1e-4
[[signals.reference]]
kind = "sine"
amplitude = 0.2
freq_hz = 2.0
[[variants]]
name = "pd"
[[variants.controllers]]
kind = "motor_pd"
Kc = 50.0
Kd = 5.0
rate_hz = 500.0
[[variants]]
name = "dob"
[[variants.controllers]]
kind = "motor_dob"
order = "3-2"
tau = 0.02
Bn = 2.3
[variants.controllers.inner]
kind = "motor_pd"
Kc = 50.0
Kd = 5.0
rate_hz = 500.0
[[metrics]]
name = "noise-u"
kind = "effort_noise"
detrend_s = 0.05
[[metrics]]
name = "noise-q"
kind = "effort_noise"
series = "q"
detrend_s = 0.05
[[metrics]]
name = "est"
kind = "rms"
series = "theta_n - theta"
"""


def _write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_wrong_ee_frame_is_a_scenario_error():
    sc = load("letien-7dof")
    with pytest.raises(ScenarioError) as e:
        sc.with_overrides({"robot.ee_frame": "panda_hnad"})
    msg = str(e.value)
    assert e.value.field == "robot.ee_frame", msg
    assert "'panda_hnad'" in msg and "a frame of panda" in msg and "\n" not in msg, msg


def test_wrong_ee_frame_through_the_cli(tmp_path):
    text = (data_dir() / "letien-7dof.toml").read_text()
    assert 'ee_frame = "panda_hand"' in text
    p = _write(tmp_path, text.replace('ee_frame = "panda_hand"', 'ee_frame = "panda_hnad"'))
    r = subprocess.run(
        [FLEXJOINT, "run", str(p), "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert str(p) in lines[0] and "robot.ee_frame" in lines[0] and "Traceback" not in r.stderr


def test_effort_noise_reads_an_explicit_q(tmp_path):
    sc = load(str(_write(tmp_path, BASE)))
    out = run(sc, variants=["pd"])
    res = out.results["pd"]
    on_q = out.metrics["pd.noise-q"]
    on_u = out.metrics["pd.noise-u"]
    expect = float(np.sqrt(np.mean(_detrended(res, series(res, "q")[:, [0]], 0.05) ** 2)))
    assert on_q == pytest.approx(expect, rel=1e-12)
    assert not math.isclose(on_q, on_u, rel_tol=1e-3), (on_q, on_u)
    # a signal another variant logs still gives NaN for a variant that does not log it
    assert math.isnan(out.metrics["pd.est"])


@pytest.mark.parametrize(
    "old,new,field",
    [
        ('series = "theta_n - theta"', 'series = "theta_nn - theta"', "metrics.2.series"),
        ('series = "theta_n - theta"', 'series = "theta_n - thetaa"', "metrics.2.series"),
        (
            'kind = "rms"\nseries = "theta_n - theta"',
            'kind = "stiffness"\nseries = "q"\nload = "tau_ext_lnk"',
            "metrics.2.load",
        ),
    ],
)
def test_typo_in_a_series_is_a_scenario_error(tmp_path, old, new, field):
    assert old in BASE
    p = _write(tmp_path, BASE.replace(old, new, 1))
    with pytest.raises(ScenarioError) as e:
        load(str(p))
    msg = str(e.value)
    assert e.value.field == field and "unknown name" in msg and "\n" not in msg, msg
    assert "theta_n" in msg  # lists the logged block signals


def test_typo_in_a_series_after_validation_is_not_nan(tmp_path):
    # compute_all itself refuses an unknown name (not NaN for every variant)
    sc = load(str(_write(tmp_path, BASE)))
    out = run(sc, variants=["pd"])
    bad = sc.model.metrics[2].model_copy(update={"series": "theta_nn - theta"})
    object.__setattr__(sc.model, "metrics", [sc.model.metrics[0], sc.model.metrics[1], bad])
    with pytest.raises(ScenarioError) as e:
        compute_all(sc, "pd", out.results["pd"])
    assert e.value.field == "metrics.2.series" and "theta_nn" in str(e.value)


def test_typo_in_a_series_through_the_cli(tmp_path):
    p = _write(tmp_path, BASE.replace('"theta_n - theta"', '"theta_nn - theta"'))
    r = subprocess.run(
        [FLEXJOINT, "run", str(p), "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert "metrics.2.series" in lines[0] and "theta_nn" in lines[0]
