"""identify_friction on a log without plateaus (a real robot's trajectory): the motion
fit takes over, reports the bias, keeps physics and writes a fragment that loads."""

import math
import tomllib

import numpy as np
import pytest
from fj_motion_rig import Truth, generate

from flexjoint.identify.data import MeasuredData
from flexjoint.identify.friction import identify_friction
from flexjoint.identify.report import figures
from flexjoint.models import Friction

TRUTH = Truth()


@pytest.fixture(scope="module")
def two_logs():
    return [
        MeasuredData(t=g["t"], u=g["u"], theta=g["theta"], source=f"log{i}.csv")
        for i, g in enumerate(generate([101, 102], duration=20.0))
    ]


def test_trajectory_log_is_fitted_from_motion(two_logs):
    r = identify_friction(two_logs[0], delay=1)
    assert r.info["method"] == "motion"
    assert r.estimates["f_c"] == pytest.approx(TRUTH.f_c, rel=0.05)
    assert r.estimates["f_v"] == pytest.approx(TRUTH.f_v, rel=0.05)
    assert abs(r.estimates["bias"] - TRUTH.bias) < 0.01
    assert any("friction fitted over the log's own motion" in w for w in r.warnings)
    assert r.info["stamps"]["uneven"]
    assert r.info["choice"].startswith("smallest BIC")


def test_reversals_at_low_speed_determine_lugre():
    """The generator's PD reverses about 36 times in 20 s: the bristle state integrated
    over the log at its stamps determines sigma0 within 20 % and sigma1 within 10 %
    (truth 2000, 20) on each of 12 seeds, and the fragment is a LuGre model.  The
    generator's timing is exact (one row of delay), so the statistical part of the
    intervals alone must cover the truth on at least 11 of 12 seeds (before: 9 and 8,
    the curvature of the cost with the linear coefficients profiled out, too narrow
    where the fit trades the Stribeck hump against the bristles; now the widest of it,
    the sandwich on the joint Jacobian and a block jackknife, and the search started
    from three v_s).  With the timing bound (the log's 5 ms ticks: half a tick of
    unknown sensor latency plus the jitter) they cover on at least 11 of 12; the bound
    is wide (sigma1 about +-45 %) but not unbounded: its median stays below 60 %."""
    covered = [0, 0]
    stat = [0, 0]
    half = []
    for g in generate(range(12), duration=20.0):
        r = identify_friction(MeasuredData(t=g["t"], u=g["u"], theta=g["theta"]), delay=1)
        s0, s1 = r.estimates["sigma0"], r.estimates["sigma1"]
        assert s0 == pytest.approx(TRUTH.sigma0, rel=0.2), s0
        assert s1 == pytest.approx(TRUTH.sigma1, rel=0.1), s1
        covered[0] += r.ci["sigma0"][0] <= TRUTH.sigma0 <= r.ci["sigma0"][1]
        covered[1] += r.ci["sigma1"][0] <= TRUTH.sigma1 <= r.ci["sigma1"][1]
        lg = r.info["lugre"]
        stat[0] += abs(s0 - TRUTH.sigma0) <= 1.959963984540054 * lg["sigma0_std"]
        stat[1] += abs(s1 - TRUTH.sigma1) <= 1.959963984540054 * lg["sigma1_std"]
        half.append((r.ci["sigma1"][1] - r.ci["sigma1"][0]) / 2 / TRUTH.sigma1)
        sys = r.info["systematic"]
        assert sys["sigma0"] > 0 and sys["sigma1"] > 0 and sys["timing_s"] > 2.5e-3
        assert r.info["kind"] == "lugre" and r.info["lugre"]["reversals"] >= 30
        f = Friction(**tomllib.loads(r.to_toml())["friction"])
        assert f.kind == "lugre" and f.sigma0 == pytest.approx(s0, rel=1e-5)
    assert covered[0] >= 11 and covered[1] >= 11, covered
    assert stat[0] >= 11 and stat[1] >= 11, stat
    assert float(np.median(half)) < 0.6, half


def test_fragment_loads_as_friction_and_keeps_the_bias_as_a_comment(two_logs):
    r = identify_friction(two_logs[0], delay=1)
    text = r.to_toml()
    table = tomllib.loads(text)["friction"]
    assert "bias" not in table and "B" not in table
    assert f"# bias = {r.estimates['bias']:.6g}" in text
    f = Friction(**table)
    assert f.f_c >= 0 and f.f_v >= 0
    assert r.as_dict()["estimates"]["bias"] == pytest.approx(r.estimates["bias"])


def test_held_out_logs_choose_the_model_and_are_reported(two_logs):
    r = identify_friction(two_logs[0], delay=1, held_out=[two_logs[1]])
    assert r.info["choice"].startswith("smallest held-out RMS")
    rows = r.info["models"]
    assert {row["model"] for row in rows} == {"coulomb", "stribeck"}
    assert all("rms_log1.csv" in row and "rms_in_sample" in row for row in rows)
    assert r.info["rms_held_out[log1.csv]"] < 0.1


def test_report_shows_prediction_over_time_and_velocity(two_logs):
    r = identify_friction(two_logs[0], delay=1)
    caps = [c for c, _f in figures(r)]
    assert "Friction from motion: predicted and measured over time" in caps
    assert "Friction from motion: predicted and measured over velocity" in caps


def test_one_sided_plateaus_do_not_give_a_negative_coulomb_level():
    """The field report: a log whose 'plateaus' all have one sign gave f_c = -1.83 Nm.
    Here a motion that runs one way at three speeds, with a torque offset."""
    t = np.arange(0, 24.0, 0.004)
    v = np.select([t < 8, t < 16], [0.5, 1.0], 1.5)
    theta = np.cumsum(v) * 0.004
    u = -0.8 + 0.5 + 0.3 * v  # an offset of -0.8 Nm larger than the Coulomb level
    r = identify_friction(MeasuredData(t=t, u=u, theta=theta), delay=0)
    assert r.info["method"] == "motion"
    # not a confident negative number: not determined, and said why
    assert math.isnan(r.estimates["f_c"]) and math.isnan(r.estimates["bias"])
    assert "f_c" not in r.ci
    assert any("one sign only" in w for w in r.warnings)
    assert any("one direction only" in w for w in r.warnings)
    assert r.estimates["f_v"] == pytest.approx(0.3, rel=1e-3)
    f = Friction(**tomllib.loads(r.to_toml())["friction"])
    assert f.kind == "viscous" and f.f_v == pytest.approx(0.3, rel=1e-3)
    assert math.isnan(r.estimates["sigma0"])
    assert any("fewer than 4 velocity reversals" in w for w in r.warnings)


def test_one_direction_report_figures_have_no_nan():
    t = np.arange(0, 24.0, 0.004)
    v = np.select([t < 8, t < 16], [0.5, 1.0], 1.5)
    d = MeasuredData(t=t, u=-0.3 + 0.3 * v, theta=np.cumsum(v) * 0.004)
    r = identify_friction(d, delay=0)
    assert np.all(np.isfinite(r.plots["motion"]["measured"]))
    assert len(figures(r)) == 2


def test_a_gap_is_not_smoothed_across():
    """1.2 s of rows lost in the middle of a trajectory log: the rows whose smoothing
    window spans the gap are left out (and said), the estimates hold."""
    g = generate([5], duration=20.0)[0]
    t = g["t"]
    keep = ~((t >= 8.0) & (t < 9.2))
    d = MeasuredData(t=t[keep], u=g["u"][keep], theta=g["theta"][keep])
    r = identify_friction(d, delay=1)
    note = [w for w in r.warnings if "spans one of the log's 1 gaps" in w]
    assert note and "(largest 1.2" in note[0] and "nothing is smoothed across a gap" in note[0]
    assert r.estimates["f_c"] == pytest.approx(TRUTH.f_c, rel=0.05)
    assert r.estimates["f_v"] == pytest.approx(TRUTH.f_v, rel=0.05)
    assert abs(r.estimates["bias"] - TRUTH.bias) < 0.01


def test_a_stated_latency_reaches_the_motion_fit(two_logs):
    """latency_s = 1.2 steps: one row of delay and 0.2 of a step by which the command is
    integrated later, exactly; the timing bound is the tolerance (a tenth of a step)
    instead of half a step plus the jitter, and the sliding estimates move by less than
    their intervals."""
    d = two_logs[0]
    free = identify_friction(d, delay=1)
    known = identify_friction(d, latency_s=1.2 * d.Ts)
    assert known.info["delay_samples"] == 1
    assert known.info["systematic"]["timing_s"] == pytest.approx(0.1 * d.Ts)
    assert free.info["systematic"]["timing_s"] > 0.5 * d.Ts
    for k in ("f_c", "f_v", "bias"):
        lo, hi = free.ci[k]
        assert lo <= known.estimates[k] <= hi, (k, known.estimates[k], lo, hi)
        assert known.estimates[k] != free.estimates[k]  # the shift reached the fit
    assert known.info["systematic"]["f_c"] < free.info["systematic"]["f_c"]
