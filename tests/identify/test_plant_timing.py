"""The plant models' timing: the torque sensor's own timing found, the timing bound in
the intervals (half a sample of unknown latency), and a stated latency
(``latency_s=``), on the independent generator ``fj_motor_rig``."""

from __future__ import annotations

import math

import pytest
from fj_motor_rig import generate

from flexjoint.errors import ParameterError
from flexjoint.identify import identify
from flexjoint.identify.data import MeasuredData

TRUTH = {"Bn": 0.8, "Dn": 0.05}


def _data(latency: float, seed: int) -> MeasuredData:
    lg = generate(seed, tau_noise=0.01, duration=20.0, latency=latency)
    return MeasuredData(lg["t"], lg["u"], lg["theta"], tau_s=lg["tau_s"])


def _covers(r, k: str) -> bool:
    lo, hi = r.ci[k]
    return lo <= TRUTH[k] <= hi


def test_the_torque_sensor_timing_is_found_and_dn_is_not_biased():
    """The generator logs tau_s without the angle's one-tick delay, and its load is held
    over each tick: 1.5 samples ahead of the angle.  Taken as the angle's timing it
    biased Dn by -11 % and Bn by +0.1 % (outside its interval); the search finds -1.5."""
    r = identify(_data(0.0, 0), "motor", delay=1, validate=0.0, oe=False)
    assert r.info["tau_s_lag_samples"] == -1.5
    assert r.estimates["Bn"] == pytest.approx(TRUTH["Bn"], rel=2e-4)
    assert r.estimates["Dn"] == pytest.approx(TRUTH["Dn"], rel=0.03)


@pytest.mark.parametrize("latency", [0.0, 0.5])
def test_intervals_carry_the_timing_bound_and_cover_the_truth(latency):
    """One tick of delay, and one tick plus half a tick (an encoder latching half a tick
    early, which a whole-sample delay cannot say): over three seeds the intervals with
    the timing bound (the fit repeated with the command moved by half a sample either
    way) cover Bn and Dn (before: Bn +0.1 % outside its interval of +-0.07 %)."""
    for seed in range(3):
        r = identify(_data(latency, seed), "motor", validate=0.0, oe=False)
        sys = r.info["systematic"]
        assert sys["timing_s"] == pytest.approx(0.5e-3)
        assert sys["Bn"] > 0 and sys["Dn"] > 0
        assert _covers(r, "Bn") and _covers(r, "Dn"), (r.estimates, r.ci, sys)
        if not latency:  # Dn's interval is mostly the bound, and the warning says so
            assert any("mostly the timing bound" in w and "Dn +-" in w for w in r.warnings)


def test_a_stated_latency_shifts_the_fit_and_narrows_the_intervals():
    """A 0.3-tick latency on top of the one-tick delay, stated (latency_s = 1.3 ms): the
    fit shifts by it exactly, the timing bound is the stated tolerance (a tenth of a
    sample), so the Bn interval shrinks to under a third of the unstated one and both
    intervals still cover the truth."""
    for seed in range(2):
        d = _data(0.3, seed)
        free = identify(d, "motor", validate=0.0, oe=False)
        known = identify(d, "motor", validate=0.0, oe=False, latency_s=1.3e-3)
        assert known.info["delay_samples"] == 1
        assert known.info["latency_s"] == pytest.approx(1.3e-3)
        assert known.info["systematic"]["timing_s"] == pytest.approx(1e-4)
        w_free = free.ci["Bn"][1] - free.ci["Bn"][0]
        w_known = known.ci["Bn"][1] - known.ci["Bn"][0]
        assert w_known < 0.3 * w_free, (w_known, w_free)
        assert _covers(known, "Bn") and _covers(known, "Dn"), (known.estimates, known.ci)
        assert known.estimates["Bn"] == pytest.approx(TRUTH["Bn"], rel=1e-4)
        assert known.estimates["Dn"] == pytest.approx(TRUTH["Dn"], rel=0.05)


@pytest.mark.parametrize(
    "kw, text",
    [
        ({"latency_s": -1e-3}, "latency_s: got -0.001, expected a time in [0, "),
        ({"latency_s": math.nan}, "latency_s: got nan, expected a time in [0, "),
        ({"latency_s": 50.0}, "(shorter than the log)"),
        ({"latency_s": 1e-3, "latency_tol_s": -1.0}, "latency_tol_s: got -1.0, expected"),
        ({"latency_s": 1e-3, "latency_tol_s": 0.5}, "(at most one sample)"),
        ({"latency_tol_s": 1e-4}, "latency_tol_s: got 0.0001, expected a latency_s"),
        ({"latency_s": 1.3e-3, "delay": 2}, "delay: got 2, expected 1, the whole samples"),
    ],
)
def test_bad_latencies_are_one_line_errors(kw, text):
    d = _data(0.0, 0)
    with pytest.raises(ParameterError) as e:
        identify(d, "motor", validate=0.0, oe=False, **kw)
    assert text in str(e.value) and "\n" not in str(e.value)
