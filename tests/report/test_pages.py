"""The HTML pages come from templates (flexjoint.report.pages): one autoescaped, strict
Jinja2 environment whose templates ship in the package; no page is assembled in Python.
A hostile text in any field of the reproduction report shows as text, never as markup."""

import re
from pathlib import Path

import pytest

import flexjoint
from flexjoint.report.html import render_report
from flexjoint.report.pages import Markup, html_env, render_page

PKG = Path(flexjoint.__file__).parent

#: texts that would run a script or open an element if they reached the page as markup
HOSTILE = ("<script>alert(1)</script>", "\"'><img src=x onerror=1>")
#: each as the template engine writes it
ESCAPED = (
    "&lt;script&gt;alert(1)&lt;/script&gt;",
    "&#34;&#39;&gt;&lt;img src=x onerror=1&gt;",
)


def _section(**over):
    claim = {
        "scenario": "s",
        "claim": "c",
        "text": "t",
        "published": "p",
        "value": 1.0,
        "criterion": "x < 2",
        "holds": True,
        "note": "n",
    }
    sec = {
        "name": "s",
        "title": "T",
        "paper": "P",
        "description": "D",
        "claims": [claim],
        "metrics": {"a.m": 1.0},
        "units": {"a.m": "rad"},
        "variants": [("a", "A")],
        "diverged": {"a": {"t": 0.5, "state": "q[0] = nan"}},
        "wall_s": {"a": 0.25},
        "figures": [("cap", b"\x89PNG fake")],
        "interactive": "",
    }
    for k, v in over.items():
        if k.startswith("claim."):
            claim[k[6:]] = v
        else:
            sec[k] = v
    return sec


def _fields(text):
    """(what, section keywords, render keywords) with ``text`` in one field each."""
    return [
        ("scenario name", {"name": text}, {}),
        ("scenario title", {"title": text}, {}),
        ("paper", {"paper": text}, {}),
        ("description", {"description": text}, {}),
        ("claim scenario", {"claim.scenario": text}, {}),
        ("claim name", {"claim.claim": text}, {}),
        ("claim text", {"claim.text": text}, {}),
        ("published", {"claim.published": text}, {}),
        ("criterion", {"claim.criterion": text}, {}),
        ("note", {"claim.note": text}, {}),
        ("a text value", {"claim.value": text}, {}),
        ("variant label (column)", {"variants": [("a", text)]}, {}),
        ("metric name (column)", {"metrics": {f"a.{text}": 1.0}, "units": {}}, {}),
        ("unit", {"units": {"a.m": text}}, {}),
        ("diverged variant", {"diverged": {text: {"t": 0.5, "state": "x"}}}, {}),
        ("diverged state", {"diverged": {"a": {"t": 0.5, "state": text}}}, {}),
        ("wall-time variant", {"wall_s": {text: 0.5}}, {}),
        ("figure caption", {"figures": [(text, b"png")]}, {}),
        ("page title", {}, {"title": text}),
        ("command", {}, {"command": text}),
    ]


CASES = [(what, sec, kw, i) for i, h in enumerate(HOSTILE) for what, sec, kw in _fields(h)]


@pytest.mark.parametrize("what, sec, kw, i", CASES, ids=[f"{c[0]}-{c[3]}" for c in CASES])
def test_a_hostile_text_in_every_field_of_the_report_is_escaped(what, sec, kw, i):
    page = render_report([_section(**sec)], **kw)
    assert HOSTILE[i] not in page, what
    assert "<img src=x" not in page and "alert(1)</script>" not in page, what
    assert ESCAPED[i] in page, what


def test_the_report_shows_its_content():
    page = render_report([_section()], title="Kim's report", command="flexjoint reproduce s")
    assert page.startswith("<!DOCTYPE html><html lang=en><head><meta charset=utf-8>")
    assert page.count("<h1>Kim&#39;s report</h1>") == 1
    assert "<title>Kim&#39;s report</title>" in page
    assert "by <code>flexjoint reproduce s</code>" in page
    assert '<h2 id="s">s: T</h2>' in page
    assert "<p class=note>P</p>" in page and "<p>D</p>" in page
    assert "<p class=no>Diverged: a at t = 0.5 s (q[0] = nan)</p>" in page
    assert "<td>p</td>" in page and '<div class="note">n</div>' in page
    assert "<span class='note crit'>x &lt; 2</span>" in page
    assert "<tr><td>A</td><td class=num>1</td></tr>" in page
    assert "<tr><td><code>a.m</code></td><td class=num>1</td><td>rad</td></tr>" in page
    assert "simulation wall time: a 0.25 s" in page
    assert 'src="data:image/png;base64,iVBORyBmYWtl"' in page
    assert "<figcaption>cap</figcaption>" in page
    assert "1 of 1 published claims hold" in page
    assert page.rstrip().endswith("</body></html>")


def test_our_own_figure_markup_is_kept_as_markup():
    """Bokeh's fragment of the report's figures is our markup: inserted as it is (and
    then no PNG fallback)."""
    div = '<div class="bk-root" id="x"></div><script type="text/javascript">var a = 1 < 2;</script>'
    page = render_report([_section(interactive=div)])
    assert div in page and "<figure>" not in page


def test_the_environment_is_autoescaped_strict_and_from_the_package():
    import jinja2

    env = html_env()
    assert env is html_env()  # one environment
    assert env.autoescape is True and env.undefined is jinja2.StrictUndefined
    assert isinstance(env.loader, jinja2.PackageLoader)
    names = set(env.list_templates())
    assert {"page.html.j2", "report.html.j2", "fit_report.html.j2"} <= names
    for name in names:  # the package data is where the loader reads it
        assert (PKG / "report" / "templates" / name).is_file()
    # a value the template needs but the data lacks is an error, not an empty cell
    with pytest.raises(jinja2.UndefinedError):
        render_page("report.html.j2", title="t")
    assert str(Markup("<b>") + "<b>") == "<b>&lt;b&gt;"


def test_no_page_is_assembled_in_python():
    """The page skeletons are templates: no module writes a document head, and the page
    modules escape nothing by hand."""
    heads = [
        p.relative_to(PKG).as_posix()
        for p in PKG.rglob("*.py")
        if re.search(r"<!DOCTYPE|<html[ >]", p.read_text(), re.I)
    ]
    assert not heads, heads
    for mod in ("report/html.py", "identify/report.py"):
        text = (PKG / mod).read_text()
        assert not re.search(r"^import html$|html\.escape", text, re.M), mod


def test_a_hostile_scenario_file_shows_as_text_with_its_interactive_figures(tmp_path):
    """The whole route: a scenario file whose title and a variant's label hold markup,
    run, drawn by Bokeh (inserted as our markup: Bokeh's JSON escapes the label) and
    written as the page; nothing of it reaches the page as an element."""
    from flexjoint.report.rundir import section
    from flexjoint.scenarios import load, run

    src = (PKG / "scenarios" / "data" / "leejung-onewheel.toml").read_text()
    label = "</script><script>alert(1)</script>\\\"'><img src=x onerror=1>"
    assert 'label = "PD only (Kp = 70, Kd = 10)"' in src
    src = src.replace("PD only (Kp = 70, Kd = 10)", label, 1)
    src = re.sub(r'(?m)^title = ".*"$', 'title = "</script><b>T</b>"', src, count=1)
    path = tmp_path / "hostile.toml"
    path.write_text(src)
    sc = load(str(path))
    assert sc.title == "</script><b>T</b>"
    page = render_report([section(run(sc), [])])
    assert "data-root-id" in page and "<figure>" not in page  # the Bokeh figures
    assert "<script>alert(1)" not in page and "<img src=x" not in page and "<b>T</b>" not in page
    assert "&lt;/script&gt;&lt;b&gt;T&lt;/b&gt;" in page  # the heading
    assert "<td>&lt;/script&gt;&lt;script&gt;alert(1)&lt;/script&gt;&#34;&#39;&gt;" in page
