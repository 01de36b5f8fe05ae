"""How long one update of `flexjoint app` takes on Kim & Chung's 30-s testbed.

An update is what a moved tau slider costs in the server: read the widgets, design the
Q-filter and its discrete form, the frequency view (tau bounds, robust margin), simulate
the 30-s testbed with the new DOB (the PD-alone run is cached), and push the new data
into the Bokeh document.  It runs the app's own Designer on a Bokeh Document without a
browser (the browser's drawing is not included).  Target: every update < 300 ms.

Run on demand:  .venv/bin/python benchmarks/bench_app.py [--updates N] [--json]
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
    args = ap.parse_args(argv)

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


if __name__ == "__main__":
    sys.exit(main())
