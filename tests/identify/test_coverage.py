"""Confidence intervals: across 50 noise seeds they contain the truth at least 90 % of the
time (and are not uselessly wide)."""

from __future__ import annotations

import pytest
from fj_identify_helpers import kim_record

from flexjoint.identify import identify


@pytest.mark.slow
def test_kim_motor_intervals_cover_the_truth_over_50_seeds():
    truth = {"Bn": 2.3, "Dn": 0.01}
    hits = dict.fromkeys(truth, 0)
    width = dict.fromkeys(truth, 0.0)
    seeds = 50
    for seed in range(seeds):
        d = kim_record(seed=seed, periods=2, theta_noise=2e-5, tau_noise=0.05)
        # the rig's one sample of latency stated exactly (no timing bound): the
        # statistical part of the intervals by itself
        r = identify(d, "motor", oe=False, validate=0.0, latency_s=d.Ts, latency_tol_s=0.0)
        assert r.info["systematic"]["Bn"] == 0.0
        for k, v in truth.items():
            lo, hi = r.ci[k]
            hits[k] += lo <= v <= hi
            width[k] += (hi - lo) / 2 / v / seeds
    assert all(h >= 0.9 * seeds for h in hits.values()), hits
    assert width["Bn"] < 0.01 and width["Dn"] < 0.3, width
