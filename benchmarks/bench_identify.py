"""Time the identification of a 60-s record at 1 kHz (run on demand, not in the tests).

    .venv/bin/python benchmarks/bench_identify.py

Simulates Kim & Chung's testbed under its motor PD with a multisine (60 000 samples),
then times ``flexjoint.identify.identify(data, "motor")`` (delay search, frequency
response, filtered least squares, output error, frequency-domain fit, validation) and
the joint and friction fits; medians of 5 runs, imports and the simulation excluded.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "identify"))

from fj_identify_helpers import kim_record, letien_record  # noqa: E402

from flexjoint.identify import identify  # noqa: E402


def _time(fn, repeats=5):
    fn()
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def main() -> int:
    kim = kim_record()
    fr = letien_record(2)
    rows = [
        ("motor (Bn, Dn), 60 s at 1 kHz", len(kim), _time(lambda: identify(kim, "motor"))),
        ("joint (K, D), 60 s at 1 kHz", len(kim), _time(lambda: identify(kim, "joint"))),
        ("friction (plateaus + pre-sliding)", len(fr), _time(lambda: identify(fr, "friction"))),
    ]
    for name, n, t in rows:
        print(f"{name:<40} {n:>7} samples  {t:.3f} s")
    ok = rows[0][2] < 2.0
    print("target: motor model of a 60-s 1 kHz record < 2 s:", "PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
