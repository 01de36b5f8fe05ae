"""How long one update of `flexjoint app` takes on Kim & Chung's 30-s testbed.

Server side (default): an update is what a moved tau slider costs in the server: read
the widgets, design the Q-filter and its discrete form, the frequency view (tau bounds,
robust margin), simulate the 30-s testbed with the new DOB (the PD-alone run is cached),
and push the new data into the Bokeh document.  It runs the app's own Designer on a
Bokeh Document without a browser (the browser's drawing is not included).

In the browser (``--browser``): ``flexjoint app`` on a free loopback port, the page in a
headless Chromium (Selenium, Debian's chromium and chromium-driver).  Each sample drags
the tau handle with the mouse and releases it; the latency runs from the release (the
page's ``pointerup``, ``performance.now()``) to the paint after the new data: the page
title, which the app sets after it has pushed the data, changes, and the time is taken
in a ``setTimeout`` queued from the next animation frame, i.e. once that frame (with the
redrawn plots) is painted.  Also reported: the bytes and frames the page received a
sample over its websocket (Chromium's performance log).

Target of both: median < 300 ms.

Run on demand:  .venv/bin/python benchmarks/bench_app.py [--updates N] [--browser] [--json]
Exit status 1 if the median misses the target.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

TARGET_S = 0.300


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--updates", type=int, default=20, help="tau values to try (default 20)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument(
        "--browser",
        action="store_true",
        help="measure in headless Chromium, from slider release to repaint",
    )
    args = ap.parse_args(argv)
    if args.browser:
        return browser_main(args.updates, args.json)

    from bokeh.document import Document

    from flexjoint.app.server import Designer

    t0 = time.perf_counter()
    designer = Designer(Document(), Path(tempfile.mkdtemp(prefix="bench-app-")))
    first = time.perf_counter() - t0  # imports, caches, the PD run and the first design
    times, sims = [], []
    for k in range(args.updates):
        designer.tau.value = 0.004 + 0.0015 * k  # a new design every time: no cached run
        t = time.perf_counter()
        designer.refresh()
        times.append(time.perf_counter() - t)
        sims.append(float(designer.status.text.split("simulation ")[1].split(" ms")[0]) / 1e3)
        assert "error" not in designer.status.text, designer.status.text
    out = {
        "updates": len(times),
        "median_s": statistics.median(times),
        "max_s": max(times),
        "simulation_median_s": statistics.median(sims),
        "first_document_s": first,
        "target_s": TARGET_S,
        "ok": statistics.median(times) < TARGET_S,
    }
    if args.json:
        print(json.dumps(out))
    else:
        print(
            f"flexjoint app update, 30-s testbed: median {out['median_s'] * 1e3:.0f} ms, "
            f"max {out['max_s'] * 1e3:.0f} ms over {len(times)} tau values (simulation "
            f"{out['simulation_median_s'] * 1e3:.0f} ms); first document "
            f"{first:.2f} s; target < {TARGET_S * 1e3:.0f} ms: " + ("PASS" if out["ok"] else "FAIL")
        )
    return 0 if out["ok"] else 1


#: in the page: the release time of the pointer and, per title change, the time after
#: the next paint (a setTimeout queued from requestAnimationFrame runs once it is painted)
_PROBE = """
window.__fj = {release: null, painted: []};
document.addEventListener('pointerup', () => { window.__fj.release = performance.now(); }, true);
new MutationObserver(() => {
  const title = document.title;
  requestAnimationFrame(() => setTimeout(() => {
    window.__fj.painted.push([title, performance.now()]);
  }, 0));
}).observe(document.querySelector('title'), {childList: true, characterData: true, subtree: true});
"""

_FIND_HANDLE = """
const m = Bokeh.documents[0].get_model_by_name('tau');
function find(v) {
  if (v.model === m) return v;
  for (const c of (v.children ? v.children() : [])) { const r = find(c); if (r) return r; }
  return null;
}
for (const r of Bokeh.index.roots) {
  const v = find(r); if (v) return v.shadow_el.querySelector('.noUi-handle');
}
return null;
"""


#: the status line's text ("update N: X ms (design ..., simulation ...)")
_STATUS = "return Bokeh.documents[0].get_model_by_name('status').text.replace(/<[^>]*>/g, '')"


def _start_app(tmp: Path):
    """``flexjoint app --port 0 --no-browser``: (process, url)."""
    import os
    import select
    import subprocess

    exe = Path(sys.executable).with_name("flexjoint")
    proc = subprocess.Popen(
        [str(exe), "app", "--port", "0", "--no-browser", "--out", str(tmp / "saved")],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        start_new_session=True,
    )
    deadline = time.monotonic() + 60
    line = ""
    while time.monotonic() < deadline and "http://" not in line and proc.poll() is None:
        if select.select([proc.stdout], [], [], 0.5)[0]:
            line = proc.stdout.readline()
    if "http://" not in line:
        os.killpg(proc.pid, 15)
        raise SystemExit("bench_app: flexjoint app did not start")
    return proc, line.split("serving ", 1)[1].split()[0]


def _wait(pred, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        r = pred()
        if r:
            return r
        time.sleep(0.02)
    raise SystemExit(f"bench_app: timed out waiting for {what}")


def _ws_received(driver) -> tuple[int, int]:
    """(bytes, frames) received over websockets since the last call (performance log)."""
    total = frames = 0
    for entry in driver.get_log("performance"):
        msg = json.loads(entry["message"])["message"]
        if msg.get("method") == "Network.webSocketFrameReceived":
            r = msg["params"]["response"]
            data = r.get("payloadData", "")
            frames += 1
            total += len(data) * 3 // 4 if r.get("opcode") == 2 else len(data.encode())  # base64
    return total, frames


def browser_main(updates: int, as_json: bool) -> int:
    import os
    import shutil

    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.action_chains import ActionChains

    tmp = Path(tempfile.mkdtemp(prefix="bench-app-browser-"))
    proc, url = _start_app(tmp)
    opts = Options()
    opts.binary_location = shutil.which("chromium") or "/usr/bin/chromium"
    for a in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--window-size=1280,1400",
        f"--user-data-dir={tmp / 'profile'}",
    ):
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"performance": "ALL"})
    driver = webdriver.Chrome(
        service=Service(shutil.which("chromedriver") or "/usr/bin/chromedriver"), options=opts
    )
    try:
        driver.get(url)
        _wait(lambda: "update 1" in driver.title, 60, "the first update")
        driver.execute_script(_PROBE)
        handle = driver.execute_script(_FIND_HANDLE)
        lat, sizes, frames, server = [], [], [], []
        _ws_received(driver)
        for k in range(updates):
            n = len(driver.execute_script("return window.__fj.painted"))
            want = f"update {k + 2}"
            # a new tau each time (no cached run): 10 px to the right, 20 times, then left
            dx = 10 if (k // 20) % 2 == 0 else -10
            ActionChains(driver).click_and_hold(handle).move_by_offset(dx, 0).release().perform()
            painted = _wait(
                lambda n=n, want=want: [
                    p
                    for p in driver.execute_script("return window.__fj.painted")[n:]
                    if p[0].endswith(want)
                ],
                30,
                want,
            )
            release = driver.execute_script("return window.__fj.release")
            lat.append((painted[0][1] - release) / 1e3)
            status = driver.execute_script(_STATUS)
            server.append(float(status.split(": ", 1)[1].split(" ms")[0]) / 1e3)
            b, f = _ws_received(driver)
            sizes.append(b)
            frames.append(f)
    finally:
        driver.quit()
        os.killpg(proc.pid, 15)
        proc.wait(timeout=20)
        shutil.rmtree(tmp, ignore_errors=True)
    out = {
        "updates": len(lat),
        "median_s": statistics.median(lat),
        "max_s": max(lat),
        "server_median_s": statistics.median(server),
        "bytes_median": statistics.median(sizes),
        "frames_median": statistics.median(frames),
        "target_s": TARGET_S,
        "ok": statistics.median(lat) < TARGET_S,
    }
    if as_json:
        print(json.dumps(out))
    else:
        print(
            f"flexjoint app in Chromium, slider release to repaint: median "
            f"{out['median_s'] * 1e3:.0f} ms, max {out['max_s'] * 1e3:.0f} ms over {len(lat)} "
            f"moves (design and simulation in the server {out['server_median_s'] * 1e3:.0f} ms); "
            f"received a move {out['bytes_median'] / 1e3:.0f} kB in "
            f"{out['frames_median']:.0f} frames; target < {TARGET_S * 1e3:.0f} ms: "
            + ("PASS" if out["ok"] else "FAIL")
        )
    return 0 if out["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
