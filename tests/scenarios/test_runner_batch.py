"""run_many: scenario runs through the batched engine give run()'s outcomes exactly."""

from __future__ import annotations

import math

from flexjoint.scenarios import load
from flexjoint.scenarios.runner import run, run_many


def _same_numbers(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(
        (math.isnan(a[k]) and math.isnan(b[k]))
        if isinstance(a[k], float) and math.isnan(a[k])
        else a[k] == b[k]
        for k in a
    )


def test_run_many_equals_run_for_the_shipped_testbed():
    base = load("kim2014-testbed")
    scs = [base, base.with_overrides({"friction.f_c": 8.0, "friction.f_s": 9.0, "seed": 3})]
    many = run_many(scs, keep_results=True, batch_size=4)
    assert len(many) == 2
    for sc, got in zip(scs, many):
        want = run(sc)
        assert _same_numbers(got.metrics, want.metrics)
        assert got.claims == want.claims
        assert got.diverged == want.diverged
        assert list(got.results) == list(want.results) == sc.variants
        for v in sc.variants:  # the samples themselves, bit for bit
            assert (got.results[v].theta == want.results[v].theta).all()
    # the two scenarios did differ
    assert many[0].metrics != many[1].metrics


def test_without_results_the_runs_log_only_what_the_metrics_read_and_give_the_same_metrics():
    from flexjoint.scenarios.metrics import series_read

    sc = load("kim2014-testbed")
    assert series_read(sc, "dob") == ("q", "q_d", "tau_ext_link", "theta_n", "theta")
    assert series_read(sc, "pd") == ("q", "q_d", "tau_ext_link")  # (no theta_n metric)
    for name in ("kim2014-testbed", "kim2014-feedback"):
        sc = load(name)
        kept, lean = run_many([sc], keep_results=True)[0], run_many([sc], keep_results=False)[0]
        alone = run(sc, keep_results=False)
        for got in (lean, alone):
            assert _same_numbers(kept.metrics, got.metrics)
            assert kept.claims == got.claims and kept.diverged == got.diverged
            assert not got.results
