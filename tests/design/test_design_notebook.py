"""Notebook summaries of design results (DOBFilters, DiscreteDOB): the tables and a
small inline SVG figure of the filters' magnitudes."""

import control

from flexjoint.design import binomial_q, discretize_dob, dob_filters

PN = control.tf([0.095], [1.0, 0.0, -5.57])


def test_continuous_filters_summary():
    page = dob_filters(PN, binomial_q(2, 0, 0.2))._repr_html_()
    assert "(25) / (1 s^2 + 10 s + 25)" in page  # Q20 at tau = 0.2 s
    assert "(263.158 s^2 - 1465.79) / (1 s^2 + 10 s + 25)" in page
    assert "0.3206 Hz" in page  # 2.014 rad/s (docs/design.md)
    assert 'poles of Q</th><td style="text-align:left;font-family:monospace">-5, -5<' in page


def test_discrete_filters_summary_shows_lee_jung_eq22():
    page = discretize_dob(PN, binomial_q(2, 0, 0.2), 0.01)._repr_html_()
    assert "0.01 s (100 Hz), method zoh" in page
    assert "(263.158 z^2 - 526.068 z + 262.771) / (1 z^2 - 1.90246 z + 0.904837)" in page
    assert "0.951229" in page  # e^{-Ts/tau}: stable


def test_summaries_carry_an_inline_svg_of_the_magnitudes():
    cont = dob_filters(PN, binomial_q(2, 0, 0.2))._repr_html_()
    disc = discretize_dob(PN, binomial_q(2, 0, 0.2), 0.01)._repr_html_()
    for page, title in ((cont, "|Q| and |1 - Q|"), (disc, "|Q(z)|, |1 - Q(z)| up to 50 Hz")):
        assert page.count("<svg") == 1 and "<?xml" not in page, title
        svg = page[page.index("<svg") : page.index("</svg>")]
        assert svg.count('id="line2d_') >= 2  # Q and 1 - Q
        assert len(svg) < 200_000
    # the element alone, to inline in HTML: no XML prolog, nothing after it
    from flexjoint.design import discretize
    from flexjoint.design.plots import magnitude_svg

    q = binomial_q(2, 0, 0.2)
    svg = magnitude_svg({"Q": q, "Q(z)": discretize(q, 0.01, "zoh")}, "t")
    assert svg.startswith("<svg") and svg.rstrip().endswith("</svg>")
