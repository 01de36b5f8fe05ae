"""Pre-sliding (LuGre's sigma0, sigma1) on an independent bench generator
(fj_presliding_rig: plain Python, plateaus under a PD, then an open-loop torque
oscillation at a fraction of the break-away torque, a 2^17-count encoder, one tick of
delay): the window is found from the data or a plan's segments, and sigma1 is not
biased by the held command's half-sample."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from functools import lru_cache

import numpy as np
import pytest
from fj_presliding_rig import Bench, generate

from flexjoint.cli import main
from flexjoint.identify.data import MeasuredData
from flexjoint.identify.friction import identify_friction
from flexjoint.identify.plan import read_plan_segments, write_plan

COUNT = 2 * math.pi / 2**17


@lru_cache(maxsize=4)
def _log(seed: int = 0, fraction: float = 0.5, sigma0: float = 1500.0):
    return generate(seed, bench=replace(Bench(), sigma0=sigma0), fraction=fraction)


def _data(lg) -> MeasuredData:
    return MeasuredData(lg["t"], lg["u"], lg["theta"])


def _found(windows, span) -> bool:
    """The windows cover the pre-sliding span (joined) and none reaches back into the
    plateaus (the bench rests under its PD for a second before the oscillation)."""
    ws = sorted(windows)
    joined = all(b[0] - a[1] < 0.01 for a, b in zip(ws, ws[1:]))
    return joined and ws[0][0] <= span[0] and span[1] <= ws[-1][1] and ws[0][0] > span[0] - 2.5


def test_a_pre_sliding_test_at_half_the_break_away_torque_is_found():
    lg = _log()
    k = lg["t"] >= lg["presliding"][0]
    assert np.ptp(lg["theta"][k]) / COUNT > 100  # far beyond a tenth of a degree
    r = identify_friction(_data(lg), delay=1, motion=False)
    windows = r.plots["presliding"]["windows"]
    assert _found(windows, lg["presliding"]), windows
    assert r.info["presliding_counts"] > 100
    assert r.info["kind"] == "lugre", r.warnings


def test_a_few_counts_of_pre_sliding_are_found_and_said_unresolved():
    lg = _log(fraction=0.3, sigma0=1e5)
    r = identify_friction(_data(lg), delay=1, motion=False)
    windows = r.plots["presliding"]["windows"]
    assert _found(windows, lg["presliding"]), windows
    assert 1 <= r.info["presliding_counts"] < 10
    assert any("does not resolve the bristles" in w for w in r.warnings)
    assert math.isnan(r.estimates["sigma0"])


def test_the_plateaus_alone_hold_no_pre_sliding_window():
    lg = _log()
    d = _data(lg).window(0.0, lg["presliding"][0] - 2.0)
    r = identify_friction(d, delay=1, motion=False)
    assert "presliding" not in r.plots
    assert any("no pre-sliding window" in w for w in r.warnings)


@pytest.mark.parametrize("seed", [0, 1])
def test_sigma1_within_3_percent_with_a_one_tick_delay_and_covered(seed):
    lg = _log(seed)
    truth = lg["truth"]
    r = identify_friction(_data(lg), delay=1, motion=False)
    s1, s0 = r.estimates["sigma1"], r.estimates["sigma0"]
    assert abs(s1 - truth.sigma1) < 0.03 * truth.sigma1, s1
    lo, hi = r.ci["sigma1"]
    assert lo <= truth.sigma1 <= hi, (lo, hi)
    assert abs(s0 - truth.sigma0) < 0.15 * truth.sigma0, s0
    lo, hi = r.ci["sigma0"]
    assert lo <= truth.sigma0 <= hi, (lo, hi)


def test_read_plan_segments_of_a_written_plan(tmp_path):
    write_plan("presliding", tmp_path / "p", amplitude=2.0, duration=8.0)
    segs = read_plan_segments(tmp_path / "p" / "plan.json")
    assert segs[0][0] == "presliding" and segs[0][1] == 0.0 and segs[0][2] > 7.9


def test_cli_plan_gives_the_windows(tmp_path, capsys):
    lg = _log()
    _data(lg).to_csv(tmp_path / "bench.csv")
    t0, t1 = lg["presliding"]
    plan = {"kind": "presliding", "segments": [["presliding", t0 + 0.5, t1 - 0.5]]}
    (tmp_path / "plan.json").write_text(json.dumps(plan))
    argv = ["identify", str(tmp_path / "bench.csv"), "--model", "friction", "--delay", "1"]
    assert main(argv + ["--plan", str(tmp_path / "plan.json"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["info"]["kind"] == "lugre"
    assert abs(out["estimates"]["sigma1"] - lg["truth"].sigma1) < 0.03 * lg["truth"].sigma1


@pytest.mark.parametrize(
    "text, needle",
    [
        ("{", "plan.json: got 'a file that is not UTF-8 JSON'"),
        ('{"segments": []}', "plan.json: segments: got 'list', expected a non-empty list"),
        ('{"segments": [["presliding", 5, 2]]}', "plan.json: segments[0]: got"),
        ('{"segments": [["presliding", 0, NaN]]}', "plan.json: segments[0]: got"),
    ],
)
def test_a_bad_plan_is_one_line_before_the_fit(tmp_path, capsys, text, needle):
    (tmp_path / "plan.json").write_text(text)
    argv = ["identify", str(tmp_path / "none.csv"), "--model", "friction"]
    assert main(argv + ["--plan", str(tmp_path / "plan.json")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err, err


def test_plan_needs_the_friction_model(tmp_path, capsys):
    argv = ["identify", str(tmp_path / "x.csv"), "--model", "motor", "--plan", "p.json"]
    assert main(argv) == 2
    assert "--plan: got --model motor, expected --model friction" in capsys.readouterr().err


@pytest.mark.parametrize("seed", [0, 1])
def test_a_sensor_latency_of_half_a_tick_is_inside_the_timing_bound(seed):
    """The encoder latches half a tick before each tick, on top of the one-tick delay
    (``--delay 1`` cannot say a half): sigma1 moves by about 0.5 %, outside its
    statistical interval; the interval with the timing bound (half a tick plus the
    stamps' jitter, the fit repeated on the shifted target) covers the truth."""
    lg = generate(seed, latency=0.5, h=1e-4)
    truth = lg["truth"].sigma1
    r = identify_friction(_data(lg), delay=1, motion=False)
    sys = r.info["systematic"]
    assert sys["timing_s"] == pytest.approx(0.5e-3, rel=1e-6)
    lo, hi = r.ci["sigma1"]
    s1 = r.estimates["sigma1"]
    assert 0.002 * truth < sys["sigma1"] < 0.01 * truth, sys
    assert not (lo + sys["sigma1"] <= truth <= hi - sys["sigma1"]), (s1, lo, hi, sys)
    assert lo <= truth <= hi, (s1, lo, hi, sys)


@pytest.mark.parametrize("seed", [0, 1])
def test_a_stated_sub_tick_latency_narrows_sigma1_and_still_covers(seed):
    """The encoder latches 0.3 of a tick early on top of the one-tick delay; stated
    (latency_s = 1.3 ms) the command is integrated as acting 0.3 ms after each stamp,
    exactly, and the timing bound is the tolerance (a tenth of a tick) instead of half
    a tick: the sigma1 bound shrinks five-fold, the interval by a third, and covers."""
    lg = generate(seed, latency=0.3, h=1e-4)
    truth = lg["truth"].sigma1
    free = identify_friction(_data(lg), delay=1, motion=False)
    known = identify_friction(_data(lg), latency_s=1.3e-3, motion=False)
    assert known.info["delay_samples"] == 1
    assert known.info["systematic"]["timing_s"] == pytest.approx(1e-4)
    assert known.info["systematic"]["sigma1"] < 0.3 * free.info["systematic"]["sigma1"]
    w_free = free.ci["sigma1"][1] - free.ci["sigma1"][0]
    w_known = known.ci["sigma1"][1] - known.ci["sigma1"][0]
    assert w_known < 0.7 * w_free, (w_known, w_free)
    lo, hi = known.ci["sigma1"]
    assert lo <= truth <= hi, (known.estimates["sigma1"], lo, hi)
