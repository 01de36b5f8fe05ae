"""Sweeps: Monte Carlo robustness and design studies over scenario parameters.

A sweep is a scenario (:mod:`flexjoint.scenarios`) plus variations of any of its fields —
grids and random draws (uniform, normal, log-uniform; absolute, relative or scaling) —
a run count and a seed.  Run ``i`` is reproducible alone from (seed, i).  Runs execute on
a local process pool or a Dask cluster; each finished run is persisted at once, so a
killed sweep resumes where it stopped.  The result is one Parquet table (a row per run)
and summary figures.

>>> from flexjoint.sweep import list_sweeps
>>> "kim2014-friction" in dict(list_sweeps())
True
"""

from flexjoint.sweep.sampler import RunDraw, draw
from flexjoint.sweep.schema import (
    MapSpec,
    SweepError,
    SweepSpec,
    Vary,
    list_sweeps,
    load_sweep,
    sweep_path,
)
from flexjoint.sweep.study import SweepResult, reproduce_run, run_sweep

__all__ = [
    "SweepSpec",
    "Vary",
    "MapSpec",
    "SweepError",
    "SweepResult",
    "RunDraw",
    "load_sweep",
    "list_sweeps",
    "sweep_path",
    "draw",
    "run_sweep",
    "reproduce_run",
]
