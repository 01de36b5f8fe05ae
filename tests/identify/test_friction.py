"""Friction of the Le-Tien & Albu-Schaeffer Table II joints from simulated plateaus and
pre-sliding (LuGre truth, f_s = 1.4 f_c, v_s = 0.02 rad/s)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from fj_identify_helpers import letien_record, letien_robot

from flexjoint.identify import identify
from flexjoint.identify.data import MeasuredData


def _errors(r, row):
    f = letien_robot(row).friction[0]
    return {
        k: abs(r.estimates[k] - getattr(f, k)) / getattr(f, k)
        for k in ("f_c", "f_s", "f_v", "v_s", "sigma0")
    }


@pytest.mark.parametrize("row", [2, 6])
def test_letien_rows_within_tolerance(row):
    r = identify(letien_record(row), "friction")
    err = _errors(r, row)
    assert err["f_c"] < 0.05 and err["f_s"] < 0.05 and err["f_v"] < 0.05, err
    assert err["v_s"] < 0.25 and err["sigma0"] < 0.30, err
    assert r.info["kind"] == "lugre"
    assert r.objects["friction"].kind == "lugre"
    # sigma1 is off by 0.05 % (row 2) and 0.4 % (row 6), outside its statistical
    # interval; the timing bound (half a tick of unknown latency) is part of it
    f = letien_robot(row).friction[0]
    for k in ("sigma0", "sigma1"):
        lo, hi = r.ci[k]
        assert lo <= getattr(f, k) <= hi, (k, r.estimates[k], lo, hi)
    assert r.info["systematic"]["timing_s"] == pytest.approx(0.5e-3, rel=1e-3)
    assert math.isnan(r.estimates["f_l"])  # the plateaus carry no load: said, not guessed
    assert any("f_l not determined" in w for w in r.warnings)


@pytest.mark.slow
@pytest.mark.parametrize("row", [1, 3, 4, 5, 7])
def test_letien_other_rows_within_tolerance(row):
    err = _errors(identify(letien_record(row), "friction"), row)
    assert err["f_c"] < 0.05 and err["f_s"] < 0.05 and err["f_v"] < 0.05, err
    assert err["v_s"] < 0.25 and err["sigma0"] < 0.30, err


def test_without_plateaus_nothing_is_determined():
    rng = np.random.default_rng(0)
    n = 5000
    d = MeasuredData(np.arange(n) * 1e-3, rng.standard_normal(n), np.zeros(n), tau_s=np.zeros(n))
    r = identify(d, "friction")
    assert all(math.isnan(v) for v in r.estimates.values())
    assert "plateaus found" in r.warnings[0]
    assert r.as_dict()["estimates"]["f_c"] is None


def test_without_presliding_falls_back_to_stribeck():
    d = letien_record(2)
    segs = [s for s in d.meta["segments"] if s[0] != "presliding"]
    plateaus_only = replace(d.window(0.0, segs[-1][2] + 1.0), meta={"segments": segs})
    r = identify(plateaus_only, "friction")
    assert r.info["kind"] == "stribeck"
    assert math.isnan(r.estimates["sigma0"])
    assert any("pre-sliding" in w for w in r.warnings)
