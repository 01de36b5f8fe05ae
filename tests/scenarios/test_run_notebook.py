"""Notebook view of a scenario run: the claims table, and a short repr."""

import pytest

from flexjoint.scenarios import load, run


@pytest.fixture(scope="module")
def onewheel():
    # a state bound of 2 (rad, rad/s): the stick with the paper's PD gains falls past it
    sc = load("leejung-onewheel").with_overrides({"state_bound": 2.0})
    return run(sc, variants=["pd", "dob-q20", "dob-q31", "pd-paper"])


def test_short_repr(onewheel):
    text = repr(onewheel)
    assert text.startswith("<ScenarioRun leejung-onewheel: 4 variants, ") and len(text) < 200
    assert "claims hold" in text and "diverged: pd-paper" in text


def test_claims_table(onewheel):
    page = onewheel._repr_html_()
    assert page.count("<tr>") == len(onewheel.claims) + 1
    for c in onewheel.claims:
        assert c["claim"] in page
    held = sum(c["holds"] for c in onewheel.claims)
    assert f"{held} of {len(onewheel.claims)} claims hold" in page
    assert "pd-paper diverged at t = " in page
