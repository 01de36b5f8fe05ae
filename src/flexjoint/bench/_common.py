"""Small helpers shared by the benchmarks: repeated timing, progress on stderr."""

from __future__ import annotations

import math
import statistics
import sys
import time
from collections.abc import Callable
from importlib import resources
from pathlib import Path


def write_c_sources(out_dir: Path, sources: dict[str, str]) -> None:
    """Write a benchmark's C ``sources`` ({file name: text}) into ``out_dir``, with the
    timing header they include (``fj_timing.h``: the clock reading and the order of
    the sorted times, one text for every benchmark program)."""
    timing = resources.files("flexjoint.bench").joinpath("fj_timing.h").read_text()
    for name, text in {"fj_timing.h": timing, **sources}.items():
        (out_dir / name).write_text(text)


def progress(message: str) -> None:
    """One progress line on stderr (stdout is kept for the JSON report)."""
    sys.stderr.write(f"[bench] {message}\n")
    sys.stderr.flush()


def median_time(
    fn: Callable[[], object], repeats: int, clock: Callable[[], float] = time.perf_counter
) -> float:
    """Median time [s] of ``repeats`` calls of ``fn`` (after one warm-up call), on
    ``clock``: wall time by default, :func:`time.thread_time` for the CPU time of the
    calling thread (what a shared, loaded machine does not inflate)."""
    fn()
    samples = []
    for _ in range(max(1, repeats)):
        t0 = clock()
        fn()
        samples.append(clock() - t0)
    return statistics.median(samples)


def median(values) -> float:
    values = [float(v) for v in values]
    return statistics.median(values) if values else math.nan


def finite_or_none(x):
    """``x`` as a float, or ``None`` when it is not a finite number (JSON has no NaN)."""
    try:
        x = float(x)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None
