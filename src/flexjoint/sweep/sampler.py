"""Per-run parameter draws, reproducible from (sweep seed, run index) alone.

Run ``i`` of a sweep with seed ``s``:

* grid point: the grids' Cartesian product (in file order, the last grid varying fastest)
  is cycled, ``cell = i mod n_cells``, so each point gets ``runs / n_cells`` runs;
* ``also`` fields take the same variate as their entry's ``field`` (each from its own
  nominal value in relative/scale mode);
* random field ``f``: one draw from ``numpy.random.default_rng([s, i, crc32(f)])``, so a
  field's draw depends only on (seed, index, field name) — adding, removing or reordering
  other varied fields leaves it unchanged;
* the applied value: ``x`` (mode ``absolute``), ``nominal * (1 + x)`` (``relative``) or
  ``nominal * x`` (``scale``), where ``nominal`` is the scenario's value with the sweep's
  fixed overrides applied.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexjoint.sweep.schema import SweepError, SweepSpec, Vary

__all__ = ["RunDraw", "apply_mode", "draw", "draw_value", "grid_cell", "run_rng"]

_MAX_REDRAWS = 100_000


@dataclass(frozen=True)
class RunDraw:
    """The parameters of one run: drawn variates, the values applied, the grid cell."""

    index: int
    cell: int
    variates: dict[str, Any] = field(default_factory=dict)  # x as drawn (before the mode)
    values: dict[str, Any] = field(default_factory=dict)  # value given to the scenario field
    seed_value: int | None = None

    def overrides(self, spec: SweepSpec) -> dict[str, Any]:
        """Every override for this run: the sweep's fixed ones, then the varied fields."""
        out = dict(spec.overrides)
        out.update(self.values)
        if spec.seed_field is not None:
            out[spec.seed_field] = self.seed_value
        return out


def run_rng(seed: int, index: int, name: str) -> np.random.Generator:
    """The generator for field ``name`` in run ``index`` of a sweep seeded ``seed``."""
    return np.random.default_rng([int(seed), int(index), zlib.crc32(name.encode())])


def grid_cell(spec: SweepSpec, index: int) -> tuple[int, dict[str, Any]]:
    """Grid point of run ``index``: ``(cell, {field: grid value})``."""
    cell = index % spec.n_cells
    out: dict[str, Any] = {}
    rest = cell
    for v in reversed(spec.grids):  # last grid fastest
        points = v.grid_points()
        rest, k = divmod(rest, len(points))
        out[v.field] = points[k]
    return cell, {v.field: out[v.field] for v in spec.grids}


def draw_value(v: Vary, rng: np.random.Generator) -> float:
    """One variate ``x`` of a random :class:`Vary` entry."""
    if v.dist == "uniform":
        return float(rng.uniform(_needed(v, "low", v.low), _needed(v, "high", v.high)))
    if v.dist == "loguniform":
        low, high = _needed(v, "low", v.low), _needed(v, "high", v.high)
        return float(math.exp(rng.uniform(math.log(low), math.log(high))))
    mean, std = _needed(v, "mean", v.mean), _needed(v, "std", v.std)
    lo = -math.inf if v.low is None else v.low
    hi = math.inf if v.high is None else v.high
    for _ in range(_MAX_REDRAWS):  # truncation by redrawing (the window holds >= 1e-3 mass)
        x = float(rng.normal(mean, std))
        if lo <= x <= hi:
            return x
    raise RuntimeError(f"vary {v.field!r}: no normal draw inside [{lo}, {hi}]")


def _needed(v: Vary, name: str, value: float | None) -> float:
    """A distribution parameter that :class:`Vary` validated as present for ``v.dist``."""
    if value is None:
        raise SweepError(f"vary {v.field!r}: {name}", None, f"a number (dist {v.dist!r} needs it)")
    return value


def apply_mode(
    v: Vary, x: Any, nominal: Callable[[str], Any] | None, field: str | None = None
) -> Any:
    """The value a field takes for variate ``x`` under ``v.mode``.

    ``nominal`` may be None only in mode ``absolute`` (the nominal value is not used).
    """
    if v.mode == "absolute":
        return x
    if nominal is None:
        raise SweepError(
            f"vary {v.field!r}: nominal",
            None,
            f"the scenario's nominal value (mode {v.mode!r} needs it)",
        )
    base = nominal(field or v.field)
    if v.mode == "relative":
        return base * (1.0 + x)
    return base * x


def draw(spec: SweepSpec, index: int, nominal: Callable[[str], Any] | None = None) -> RunDraw:
    """Parameters of run ``index`` of ``spec``.

    Parameters
    ----------
    spec : SweepSpec
    index : int
        Run index, ``0 <= index``.
    nominal : callable, optional
        ``nominal(field) -> value`` of the scenario (needed for ``relative``/``scale`` modes).

    Returns
    -------
    RunDraw
    """
    if index < 0:
        raise ValueError(f"run index: got {index}, expected >= 0")
    cell, grid_values = grid_cell(spec, index)
    variates: dict[str, Any] = {}
    values: dict[str, Any] = {}
    for v in spec.vary:
        x = grid_values[v.field] if v.is_grid else draw_value(v, run_rng(spec.seed, index, v.field))
        if v.mode != "absolute" and nominal is None:
            raise ValueError(
                f"vary {v.field!r}: mode {v.mode!r} needs the scenario's nominal value"
            )
        variates[v.field] = x
        for f in (v.field, *v.also):
            values[f] = apply_mode(v, x, nominal, f)
    seed_value = None
    if spec.seed_field is not None:
        seed_value = int(run_rng(spec.seed, index, "#seed").integers(0, 2**31 - 1))
    return RunDraw(index=index, cell=cell, variates=variates, values=values, seed_value=seed_value)
