"""The report's figures without a browser: each signal drawn once under a true title, a
hover read-out on every figure, legends grouped by variant that fit in their figure,
Q(z) drawn as each variant discretises it, and a claims table whose columns are fixed."""

import numpy as np
import pytest

from flexjoint.report import interactive as I
from flexjoint.report.figures import dob_filters_of
from flexjoint.scenarios import load, run


@pytest.fixture(scope="module")
def testbed():
    return run("kim2014-testbed")


@pytest.fixture(scope="module")
def stick():
    return run("leejung-onewheel")


def _labels(sc):
    return {v.name: (v.label or v.name) for v in sc.model.variants}


def _lines(fig):
    """The drawn lines of a figure (not the legend's samples), by name."""
    return [r for r in fig.renderers if r.name]


def _legend(fig):
    return [item.label["value"] for item in fig.legend[0].items]


def test_the_shared_load_is_drawn_once_beside_u(testbed):
    ran = list(testbed.results)
    fig = I._torque_figure(testbed, ran, _labels(testbed.scenario))
    names = [r.name for r in _lines(fig)]
    assert names.count("load: tau_ext_link") == 1  # one load, not one a variant
    assert not [n for n in names if n.endswith(": tau_ext_link") and not n.startswith("load")]
    assert sorted(n for n in names if n.endswith(": u")) == sorted(
        f"{_labels(testbed.scenario)[v]}: u" for v in ran
    )
    assert fig.title.text == "Motor command u and the load (external torques) [Nm]"
    assert _legend(fig) == [
        *(_labels(testbed.scenario)[v] for v in ran),
        "load (all variants)",
        "u",
        "tau_ext_link",
    ]


def test_u_drawn_by_a_plot_is_not_drawn_again_and_no_load_means_no_load_title(stick):
    sc = stick.scenario
    labels = _labels(sc)
    fig = I._torque_figure(stick, list(stick.results), labels)
    names = [r.name for r in _lines(fig)]
    # the file's own "Motor torque u" plot shows u of pd, dob-q20, dob-q31: only the
    # fourth variant's u is left for this figure, with the disturbance drawn once
    assert [n for n in names if n.endswith(": u")] == [f"{labels['pd-paper']}: u"]
    assert names.count("load: tau_ext_link") == 1
    # a run without any load: the title says u only
    quiet = type(stick)(sc, results={"pd": _unloaded(stick.results["pd"])})
    fig = I._torque_figure(quiet, ["pd"], labels)
    assert fig is None  # u of pd is drawn by the file's plot and there is no load
    quiet = type(stick)(sc, results={"pd-paper": _unloaded(stick.results["pd-paper"])})
    fig = I._torque_figure(quiet, ["pd-paper"], labels)
    assert fig.title.text == "Motor command u [Nm]" and "load" not in fig.title.text


def _unloaded(res):
    import dataclasses

    return dataclasses.replace(res, tau_ext_link=np.zeros_like(res.tau_ext_link))


def test_every_figure_has_a_hover_read_out_of_series_t_and_value(testbed, stick):
    from bokeh.models import HoverTool

    for r in (testbed, stick):
        sc = r.scenario
        figs = [I._torque_figure(r, list(r.results), _labels(sc))]
        figs += [
            I._time_figure(p, r, list(r.results), _labels(sc))
            for p in sc.model.plots
            if p.kind == "time"
        ]
        for fig in figs:
            hover = [t for t in fig.tools if isinstance(t, HoverTool)]
            assert len(hover) == 1, fig.title.text
            assert [k for k, _ in hover[0].tooltips] == ["series", "t", "value"]
            assert all(r.name and ": " in r.name for r in _lines(fig))  # "<variant>: <series>"


def test_legends_are_grouped_by_variant_and_fit_in_the_figure():
    """Seven joints of three variants (Le-Tien's arm): 21 lines, 3 + 7 legend entries."""
    r = run("letien-7dof")
    sc = r.scenario
    p = next(p for p in sc.model.plots if p.kind == "time" and p.joint == "all")
    fig = I._time_figure(p, r, list(r.results), _labels(sc))
    assert len(_lines(fig)) == 21
    entries = _legend(fig)
    assert entries[:3] == [_labels(sc)[v] for v in r.results]
    assert entries[3:] == [f"q_d - q, joint {j}" for j in range(1, 8)]
    assert fig.height >= I.legend_height(len(entries)) + 60
    # each joint its own dash: the lines of one variant are told apart
    dashes = {str(ln.glyph.line_dash) for ln in _lines(fig)[:7]}
    assert len(dashes) == 7
    # a click on a variant's entry hides its 7 lines (passed on by the entry's sample)
    item = fig.legend[0].items[0]
    cb = item.renderers[0].js_property_callbacks["change:visible"][0]
    assert len(cb.args["lines"]) == 7


def test_q_z_is_drawn_as_the_variant_discretises_it(testbed, stick):
    from flexjoint.design import discretize

    (d,) = dob_filters_of(testbed.scenario, ["dob"])
    assert d.method == "tustin" and d.Ts == pytest.approx(0.002)  # the testbed's DOB
    ref = discretize(d.q, d.Ts, "tustin")
    np.testing.assert_allclose(d.qz.num[0][0], ref.num[0][0], rtol=1e-12)
    zoh = discretize(d.q, d.Ts, "zoh")
    assert not np.allclose(
        d.qz.num[0][0], np.pad(zoh.num[0][0], (len(ref.num[0][0]) - len(zoh.num[0][0]), 0))
    )
    # the classic DOB: the very Q(z) the block runs
    views = dob_filters_of(stick.scenario, ["dob-q20", "dob-q31"])
    sc = stick.scenario
    from flexjoint.scenarios import build

    for v, view in zip(["dob-q20", "dob-q31"], views):
        var = sc.model.variants[sc.variants.index(v)]
        (block,) = [c for c in build.controllers(sc, var) if hasattr(c, "filters")]
        assert view.qz is block.filters[1] and view.method == block.method
    mag, _ = I._bode_figures(
        next(p for p in testbed.scenario.model.plots if p.kind == "bode"), testbed.scenario, ["dob"]
    )
    names = [r.name for r in _lines(mag)]
    assert any("Q(z) tustin, Ts = 0.002 s" in n for n in names)
    assert not any("zoh" in n for n in names)
    # Q is drawn wide and pale under Q(z), thin and dashed: neither hides the other
    q = next(r for r in _lines(mag) if r.name.endswith(")") and ": Q (" in r.name)
    qz = next(r for r in _lines(mag) if "Q(z)" in r.name)
    assert q.glyph.line_width >= qz.glyph.line_width + 2 and q.glyph.line_alpha < 1
    assert qz.glyph.line_dash != q.glyph.line_dash


def test_claims_table_columns_are_fixed_and_the_criterion_wraps():
    from flexjoint.report.html import CLAIM_COLUMNS, render_report

    claim = {
        "scenario": "s",
        "claim": "c",
        "text": "t",
        "value": 1.0,
        "criterion": "c4-cascade-int.tau_s_osc_hold < 0.5 * c1-pid.tau_s_osc_hold (= 0.0002234)",
        "holds": True,
        "note": "",
        "published": "",
    }
    sec = {
        "name": "s",
        "title": "T",
        "claims": [claim],
        "metrics": {},
        "units": {},
        "variants": [],
        "diverged": {},
        "wall_s": {},
        "figures": [],
        "interactive": "",
    }
    page = render_report([sec])
    assert "<table class=claims><colgroup>" in page
    widths = dict(CLAIM_COLUMNS)
    assert sum(widths.values()) == 100 and widths["claim"] >= 25
    assert widths["ours"] <= widths["claim"]
    assert "table.claims{table-layout:fixed}" in page
    # the criterion wraps (the column is fixed): it is not in a no-wrap cell
    assert "<span class='note crit'>c4-cascade-int.tau_s_osc_hold" in page


def test_a_scenario_without_a_dob_has_no_bode_figure():
    sc = load("letien-step")
    assert dob_filters_of(sc, sc.variants) == []
