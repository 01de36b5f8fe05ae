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
