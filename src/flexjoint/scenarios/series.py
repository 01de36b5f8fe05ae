"""Series expressions of metrics and plots: a logged quantity or block signal, or the
difference / sum of two (``"q"``, ``"q_d - q"``, ``"theta_n - theta"``)."""

from __future__ import annotations

import re

import numpy as np

from flexjoint.sim.result import SERIES, known_series

__all__ = ["check_series", "series_names", "known_series", "series"]

_NAME = r"[A-Za-z_][A-Za-z0-9_.]*"
_EXPR = re.compile(rf"^\s*({_NAME})\s*(?:([-+])\s*({_NAME})\s*)?$")


def _parse(expr: str) -> re.Match:
    m = _EXPR.match(expr) if isinstance(expr, str) else None
    if m is None:
        raise ValueError(
            f'got {expr!r}, expected a series like "q", "q_d - q" or "theta_n - theta"'
        )
    return m


def check_series(expr: str) -> None:
    """Raise ValueError unless ``expr`` is ``name`` or ``name -/+ name``."""
    _parse(expr)


def series_names(expr: str) -> list[str]:
    """The one or two names of a series expression ``name`` / ``name -/+ name``."""
    mt = _parse(expr)
    return [g for g in (mt.group(1), mt.group(3)) if g]


def _one(res, name: str) -> np.ndarray:
    if name in SERIES:
        return getattr(res, name)
    return res.signal(name)


def series(res, expr: str) -> np.ndarray:
    """The (samples, n) array of a series expression on a SimulationResult."""
    m = _parse(expr)
    a = _one(res, m.group(1))
    if m.group(2):
        b = _one(res, m.group(3))
        a = a - b if m.group(2) == "-" else a + b
    return np.asarray(a, dtype=float)
