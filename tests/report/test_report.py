"""The reproduce report: self-contained HTML whose interactive figures render offline in
a real headless browser (Chromium), its tables, and atomic output (an interrupted
reproduce leaves no corrupt directory)."""

import json
import os
import re
import signal
import subprocess
import sys
import time

import pytest

FLEXJOINT = os.path.join(os.path.dirname(sys.executable), "flexjoint")
#: Le-Tien's 7-joint arm: legends of 3 variants x 7 joints
IDS = ["kim2014-testbed", "leejung-onewheel", "letien-7dof"]


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("rep") / "results"
    r = subprocess.run(
        [FLEXJOINT, "reproduce", *IDS, "--out", str(out), "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    return out, r


def test_json_claims(reproduced):
    out, r = reproduced
    claims = json.loads(r.stdout)
    assert isinstance(claims, list) and claims
    for c in claims:
        assert {"scenario", "claim", "metric", "value", "criterion", "holds"} <= c.keys()
        assert c["scenario"] in IDS and isinstance(c["holds"], bool)
    assert json.loads((out / "claims.json").read_text()) == json.loads(r.stdout) or len(
        json.loads((out / "claims.json").read_text())
    ) == len(claims)


def test_run_directory_layout(reproduced):
    out, _ = reproduced
    assert (out / "report.html").is_file()
    for name in IDS:
        d = out / name
        assert (d / "metrics.json").is_file() and (d / "report.html").is_file()
        assert list((d / "timeseries").glob("*.parquet")) and list((d / "figures").glob("*.png"))
    import pandas as pd

    df = pd.read_parquet(out / "kim2014-testbed" / "timeseries" / "dob.parquet")
    assert {"t", "q[0]", "theta[0]", "tau_s[0]"} <= set(df.columns)
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".results.")]


def _markup(html: str) -> str:
    """The page without the content of its <script> elements (the inlined library)."""
    return re.sub(r"<script[^>]*>.*?</script>", "<script></script>", html, flags=re.S)


def test_report_is_self_contained(reproduced):
    html = (reproduced[0] / "report.html").read_text()
    assert "Bokeh" in html  # the library is inlined ...
    markup = _markup(html)
    for bad in ("<script src", "<link ", 'src="http', "src='http", 'href="http', 'src="//'):
        assert bad not in markup, bad  # ... and nothing is fetched
    assert "does not hold" in html or "holds" in html


def test_report_tables(reproduced):
    html = (reproduced[0] / "report.html").read_text()
    # a variant x metric table with units per scenario
    assert html.count("<table class=vm>") == len(IDS)
    assert "<code>realised_stiffness</code> [Nm/rad]" in html
    assert "<td>PD + 3-2 order DOB</td>" in html
    assert "published claims hold in simulation" in html


def test_published_column_only_for_published_claims():
    from flexjoint.report.html import render_report

    claim = {
        "scenario": "s",
        "claim": "c",
        "text": "t",
        "value": 1.0,
        "criterion": "x < 2",
        "holds": True,
        "note": "",
    }
    sec = {
        "name": "s",
        "title": "T",
        "claims": [
            dict(claim, published="the paper says so"),
            dict(claim, claim="own", published=""),
        ],
        "metrics": {"a.m": 1.0},
        "units": {"a.m": "rad"},
        "variants": [("a", "A")],
        "diverged": {},
        "wall_s": {},
        "figures": [("png figure", b"\x89PNG fake")],
        "interactive": "",
    }
    page = render_report([sec])
    assert "<td>the paper says so</td>" in page
    assert page.count("own check, not a published claim") == 1
    assert "1 of 1 published claims hold" in page and "(2 of 2 claims" in page
    assert "<img" in page and "Bokeh" not in page  # no interactive figures: the PNGs
    assert "<code>m</code> [rad]" in page


#: the views of the report's Bokeh figures (the roots also hold a notification view each)
FIGS = "[...Bokeh.index.roots].filter(v => v.model.type === 'Figure')"


def test_report_renders_offline_in_headless_chromium(reproduced, browser, tmp_path):
    from fj_browser import pixel_stats, wait_for

    page = reproduced[0] / "report.html"
    browser.execute_cdp_cmd("Network.enable", {})
    browser.execute_cdp_cmd(
        "Network.emulateNetworkConditions",
        {
            "offline": True,
            "latency": 0,
            "downloadThroughput": 0,
            "uploadThroughput": 0,
        },
    )
    browser.get(page.as_uri())
    n_figs = page.read_text().count('<div class="bkfig">')
    assert n_figs >= 6
    wait_for(
        lambda: browser.execute_script(
            "return !!window.Bokeh && Bokeh.documents.length === arguments[0] && "
            + FIGS
            + ".length === arguments[1]",
            len(IDS),
            n_figs,
        ),
        30,
        "every interactive figure to render",
    )
    assert browser.execute_script("return document.body.dataset.imagesOk") == "true"
    # the figures can be zoomed and panned: each has its tools
    tools = browser.execute_script(
        "return " + FIGS + ".map(v => v.model.toolbar.tools.map(t => t.type))"
    )
    assert all({"PanTool", "WheelZoomTool"} <= set(t) for t in tools), tools
    # every figure is drawn: a screenshot of each shows coloured lines
    for k in range(n_figs):

        def rect(k=k):
            browser.execute_script(FIGS + "[arguments[0]].el.scrollIntoView()", k)
            r = browser.execute_script(
                "const b = " + FIGS + "[arguments[0]].el.getBoundingClientRect();"
                "return [b.left, b.top, b.right, b.bottom, window.devicePixelRatio,"
                " window.innerHeight]",
                k,
            )
            return r if r[3] - r[1] > 100 and -2 <= r[1] and r[3] <= r[5] + 2 else None

        r = wait_for(rect, 10, f"figure {k} laid out in the viewport")
        png = browser.get_screenshot_as_png()
        stats = pixel_stats(png, [x * r[4] for x in r[:4]])
        assert stats["coloured"] > 0.003 and stats["colours"] > 10, (k, stats)
    (tmp_path / "report.png").write_bytes(browser.get_screenshot_as_png())
    errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert not errors, errors


def _load_report(browser, page, n_figs):
    browser.get(page.as_uri())
    wait_for_figures = (
        "return !!window.Bokeh && "
        + FIGS
        + ".length === arguments[0] && "
        + FIGS
        + ".every(v => v.bbox && v.bbox.height > 100)"
    )
    from fj_browser import wait_for

    wait_for(lambda: browser.execute_script(wait_for_figures, n_figs), 30, "the figures")


def test_report_hover_legends_and_claims_column_in_chromium(reproduced, browser):
    """At 1280 px: every figure has a hover tool, every legend lies inside its figure,
    and the claims column is a readable share of the claims table."""
    page = reproduced[0] / "report.html"
    n_figs = page.read_text().count('<div class="bkfig">')
    _load_report(browser, page, n_figs)
    assert browser.execute_script("return window.innerWidth") == 1280
    tools = browser.execute_script(
        "return " + FIGS + ".map(v => [v.model.title.text, v.model.toolbar.tools.map(t => t.type)])"
    )
    assert len(tools) == n_figs
    for title, types in tools:
        assert "HoverTool" in types, title
    boxes = browser.execute_script(
        "return " + FIGS + ".map(v => {"
        " const L = [...v.renderer_views.values()].find(r => r.model.type === 'Legend');"
        " const b = L.bbox;"
        " return [v.model.title.text, L.model.items.length, b.left, b.top, b.right, b.bottom,"
        " v.bbox.width, v.bbox.height]; })"
    )
    assert max(b[1] for b in boxes) >= 10  # the arm's joint errors: 3 variants + 7 joints
    for title, n, left, top, right, bottom, width, height in boxes:
        assert 0 <= left and right <= width and 0 <= top and bottom <= height, (
            title,
            n,
            (left, top, right, bottom),
            (width, height),
        )
    # the claims table: the claim column at least a quarter of the table, "ours" less
    widths = browser.execute_script(
        "const t = document.querySelector('table.claims');"
        "return [t.getBoundingClientRect().width,"
        " ...[...t.rows[0].cells].map(c => c.getBoundingClientRect().width)]"
    )
    table, scenario, claim, published, ours, verdict = widths
    assert claim >= 0.25 * table and claim > ours, widths
    assert ours >= 0.12 * table, widths  # the value and its criterion stay readable
    # the criterion wraps in its cell: no cell is wider than its column
    overflow = browser.execute_script(
        "return [...document.querySelectorAll('table.claims td')]"
        ".filter(c => c.scrollWidth > c.clientWidth + 1).length"
    )
    assert overflow == 0


def test_interrupted_reproduce_leaves_no_corrupt_directory(tmp_path):
    out = tmp_path / "results"
    proc = subprocess.Popen(
        [FLEXJOINT, "reproduce", "--out", str(out), "--jobs", "1"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    # wait until the run has started writing into its temporary directory
    deadline = time.time() + 60
    while time.time() < deadline and not any(
        p.name.startswith(".results.flexjoint-new-") for p in tmp_path.iterdir()
    ):
        time.sleep(0.05)
    time.sleep(0.5)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode != 0
    assert not out.exists()  # never half-written in place
    r = subprocess.run(
        [FLEXJOINT, "reproduce", "kim2014-planar", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    assert (out / "report.html").is_file() and (out / "kim2014-planar" / "metrics.json").is_file()
    assert [p.name for p in tmp_path.iterdir()] == ["results"]  # stale temp dir cleaned
