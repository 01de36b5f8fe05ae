"""The reproduce report: self-contained HTML that renders in a real headless browser
(Chromium), and atomic output (an interrupted reproduce leaves no corrupt directory)."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

FLEXJOINT = os.path.join(os.path.dirname(sys.executable), "flexjoint")
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
IDS = ["kim2014-testbed", "leejung-onewheel"]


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


def test_report_is_self_contained(reproduced):
    html = (reproduced[0] / "report.html").read_text()
    assert "<img" in html and "data:image/png;base64," in html
    for bad in ("http://", "https://", "<link ", 'src="//'):
        assert bad not in html, bad
    assert "does not hold" in html or "holds" in html


@pytest.mark.skipif(not os.path.exists(CHROMIUM), reason="chromium not installed")
def test_report_renders_in_headless_chromium(reproduced, tmp_path):
    page = reproduced[0] / "report.html"
    r = subprocess.run(
        [
            CHROMIUM,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--enable-logging=stderr",
            "--v=0",
            f"--user-data-dir={tmp_path / 'prof'}",
            "--virtual-time-budget=5000",
            "--dump-dom",
            page.as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    dom = r.stdout
    assert 'data-images-ok="true"' in dom, dom[:500]
    n = int(dom.split('data-images="')[1].split('"')[0])
    assert n >= 5
    console = [ln for ln in r.stderr.splitlines() if "CONSOLE" in ln or "Uncaught" in ln]
    assert not console, console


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
        p.name.startswith(".results.tmp-") for p in tmp_path.iterdir()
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
