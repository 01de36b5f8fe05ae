"""Notebook view of a scenario run: the claims table, the metric table, a small inline
figure, and a short repr."""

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
    claims = page.split("</table>")[0]
    assert claims.count("<tr>") == len(onewheel.claims) + 1
    for c in onewheel.claims:
        assert c["claim"] in page
    held = sum(c["holds"] for c in onewheel.claims)
    assert f"{held} of {len(onewheel.claims)} claims hold" in page
    assert "pd-paper diverged at t = " in page


def test_metric_table_and_inline_figure(onewheel):
    page = onewheel._repr_html_()
    metrics = page.split("<caption style='text-align:left'>metrics</caption>")[1]
    metrics = metrics.split("</table>")[0]
    # one row a variant, one column a metric with its unit
    assert metrics.count("<tr>") == 1 + 4
    for name in ("peak_q", "rms_q", "effort_noise", "diverged"):
        assert f"<th>{name}" in metrics, name
    assert "<th>peak_q [rad]</th>" in metrics
    value = onewheel.metrics["dob-q20.peak_q"]
    assert f"{value:.4g}" in metrics
    # the figure: q of every variant, inline SVG (no file, no network)
    svg = page.split("<svg", 1)[1]
    assert page.count("<svg") == 1 and "<?xml" not in page and "<!DOCTYPE" not in page
    assert 'href="http' not in svg.split("</svg>")[0].replace('xmlns="http', "")
    kept = type(onewheel)(onewheel.scenario, metrics=onewheel.metrics)  # no results kept
    assert "<svg" not in kept._repr_html_() and "peak_q" in kept._repr_html_()
