"""Every shipped scenario runs, is deterministic for its seed, has finite values; each
published claim is a test with the verdict documented in docs/reproduction.md."""

import math

import numpy as np
import pytest

from flexjoint.scenarios import list_scenarios, load, run

NAMES = [n for n, _ in list_scenarios()]
SHIPPED = {
    "kim2014-testbed",
    "kim2014-feedback",
    "kim2014-planar",
    "leejung-onewheel",
    "letien-step",
    "letien-ptp",
    "letien-7dof",
}

# Claims that do not hold in the model's physics, with the reason in the scenario file
# (claim note) and docs/reproduction.md.
DOES_NOT_HOLD = {
    ("leejung-onewheel", "pd-destabilised"),
    ("letien-step", "c2-best-transient"),
    ("letien-7dof", "c4-less-oscillation"),
}


def test_all_seven_shipped():
    assert SHIPPED <= set(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_runs_with_finite_values(name, shipped_runs):
    r = shipped_runs[name]
    assert not r.diverged
    assert r.metrics and all(math.isfinite(v) for v in r.metrics.values()), r.metrics
    for v, res in r.results.items():
        for key in ("q", "theta", "tau_s", "u"):
            assert np.all(np.isfinite(getattr(res, key))), (v, key)
        assert res.t[-1] == pytest.approx(
            r.scenario.model.duration, abs=2 * r.scenario.model.h * r.scenario.model.log_every
        )


@pytest.mark.parametrize("name", NAMES)
def test_deterministic(name, shipped_runs):
    again = run(name, keep_results=False)
    first = shipped_runs[name].metrics
    assert again.metrics.keys() == first.keys()
    for k, v in first.items():
        assert (v == again.metrics[k]) or (math.isnan(v) and math.isnan(again.metrics[k])), k
    assert again.results == {}


def _claims():
    out = []
    for name in NAMES:
        for c in load(name).model.claims:
            out.append((name, c.id))
    return out


@pytest.mark.parametrize("name,claim", _claims())
def test_claim(name, claim, shipped_runs):
    c = next(c for c in shipped_runs[name].claims if c["claim"] == claim)
    expected = (name, claim) not in DOES_NOT_HOLD
    assert c["holds"] is expected, c


def test_no_shipped_scenario_diverges(shipped_runs):
    assert {n: r.diverged for n, r in shipped_runs.items() if r.diverged} == {}


def test_diverged_run_is_recorded_not_raised():
    # a state bound of 1 mrad-ish units: the PD run "diverges" as soon as the load moves it
    sc = load("kim2014-testbed").with_overrides({"state_bound": 1e-3})
    r = run(sc, variants=["pd"], keep_results=False)
    d = r.diverged["pd"]
    assert 0 < d["t"] < sc.model.duration and isinstance(d["state"], str) and d["state"]
    assert r.metrics["pd.deflection"] == math.inf  # error-like metrics of a diverged run
    assert r.claims and all(not c["holds"] for c in r.claims)


def test_variant_subset_and_claim_subset():
    r = run("kim2014-testbed", variants=["dob"], keep_results=False)
    assert set(k.split(".")[0] for k in r.metrics) == {"dob"}
    assert {c["claim"] for c in r.claims} == {"dob-stiffness", "dob-returns", "dob-follows-nominal"}


def test_overrides_change_physics():
    sc = load("kim2014-testbed")
    sc2 = sc.with_overrides(
        {"friction.f_c": 6.0, "friction.f_s": 7.0, "variants.dob.controllers.0.tau": 0.02}
    )
    assert sc2.model.friction.f_c == 6.0 and sc.model.friction.f_c == 12.0
    from flexjoint.scenarios import build

    assert build.controller_specs(sc2, sc2.model.variants[2])[0].tau == 0.02
    r = run(sc2, variants=["pd"], keep_results=False)
    base = run(sc, variants=["pd"], keep_results=False)
    # less friction: the PD moves further under the same load
    assert r.metrics["pd.deflection"] > base.metrics["pd.deflection"]


def test_override_errors_name_the_field():
    from flexjoint.scenarios import ScenarioError

    sc = load("kim2014-testbed")
    with pytest.raises(ScenarioError, match=r"drive\.Bx: unknown key"):
        sc.with_overrides({"drive.Bx": 1.0})
    with pytest.raises(ScenarioError, match=r"variants\.9"):
        sc.with_overrides({"variants.9.controllers.0.tau": 0.1})
    with pytest.raises(ScenarioError, match=r"drive\.B: got -1"):
        sc.with_overrides({"drive.B": -1.0})


def test_cartesian_metric_uses_forward_kinematics():
    from flexjoint.models.robots import panda_urdf_path
    from flexjoint.scenarios.kinematics import _FK

    fk = _FK.get(
        str(panda_urdf_path()), tuple(f"panda_joint{i}" for i in range(1, 8)), "panda_hand"
    )
    p0 = fk.positions(np.zeros((1, 7)))[0]
    # at q = 0 the Panda's hand is straight above the base: x ~ 0.088 m, z ~ 0.93 m
    assert p0[0] == pytest.approx(0.088, abs=0.01) and p0[2] > 0.8
    p1 = fk.positions(np.array([[np.pi / 2, 0, 0, 0, 0, 0, 0]]))[0]
    assert p1[1] == pytest.approx(p0[0], abs=1e-6)  # rotating joint 1 by 90 deg swings x to y
