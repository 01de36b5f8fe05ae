"""Metrics of a simulated variant: realised stiffness, residuals, RMS / peak / final
errors, oscillation amplitude, control-effort noise, Cartesian end-effector error.

A metric reads a *series*: a logged quantity (``q``, ``dq``, ``theta``, ``dtheta``, ``z``,
``tau_s``, ``tau_f``, ``u``, ``tau_ext_link``, ``tau_ext_motor``, ``q_d``) or a block signal
(by its unique suffix, e.g. ``theta_n``), or the difference / sum of two of them
(``"q_d - q"``, ``"theta_n - theta"``).  Each is evaluated over a time window and a
joint (or all joints).
"""

from __future__ import annotations

import math
import typing
from typing import Any, Literal

import numpy as np

from flexjoint.errors import ParameterError
from flexjoint.scenarios.errors import ScenarioError, from_parameter_error
from flexjoint.scenarios.kinematics import cartesian_error
from flexjoint.scenarios.series import check_series, known_series, series, series_names
from flexjoint.sim.result import SERIES

__all__ = [
    "check_series",
    "series",
    "compute",
    "compute_all",
    "default_series",
    "series_read",
    "series_fields",
    "KINDS",
]


def _window_mask(t: np.ndarray, window) -> np.ndarray:
    if window is None:
        return np.ones_like(t, dtype=bool)
    return (t >= window[0] - 1e-12) & (t <= window[1] + 1e-12)


def _joints(x: np.ndarray, joint) -> np.ndarray:
    if joint == "all":
        return x
    if isinstance(joint, int):
        return x[:, [joint]]
    return x[:, list(joint)]


def _moving_average(x: np.ndarray, width: int) -> np.ndarray:
    """Centred moving average along axis 0 (edges use shorter windows)."""
    if width <= 1:
        return x.copy()
    c = np.cumsum(np.vstack([np.zeros((1, x.shape[1])), x]), axis=0)
    n = x.shape[0]
    half = width // 2
    lo = np.clip(np.arange(n) - half, 0, n)
    hi = np.clip(np.arange(n) + half + 1, 0, n)
    return (c[hi] - c[lo]) / (hi - lo)[:, None]


def _detrended(res, x: np.ndarray, detrend_s: float) -> np.ndarray:
    dt = float(np.median(np.diff(res.t))) if len(res.t) > 1 else 1.0
    return x - _moving_average(x, max(1, int(round(detrend_s / dt))))


def default_series(spec) -> str:
    """The series a metric reads: ``spec.series``, else ``u`` for ``effort_noise`` and
    ``q`` for the other kinds."""
    return spec.series or ("u" if spec.kind == "effort_noise" else "q")


#: the metric kinds (the scenario schema's ``metrics.kind`` takes these)
MetricKind = Literal[
    "stiffness",
    "residual",
    "mean",
    "rms",
    "peak",
    "final",
    "osc_amplitude",
    "osc_rms",
    "effort_noise",
    "cartesian_rms",
    "cartesian_peak",
    "cartesian_final",
    "diverged",
]
KINDS: tuple[str, ...] = typing.get_args(MetricKind)


def compute(spec, res, sc, cache: dict | None = None) -> float:
    """Value of one metric table (:class:`~flexjoint.scenarios.schema.MetricModel`) on a
    variant's result.

    Definitions (x = the series over the window, joint-selected):

    - ``stiffness``: mean(load) / mean(x) [Nm/rad] -- the impedance a static load sees,
      e.g. load = external link torque, x = q - q_d (Kim & Chung Fig. 4: 50 Nm/rad).
    - ``residual``: |mean(x)|;  ``mean``: mean(x);  ``final``: mean(|x|).
    - ``rms``: sqrt(mean(x^2));  ``peak``: max |x|.
    - ``osc_amplitude``: half the peak-to-peak of x after removing a centred moving
      average of ``detrend_s`` seconds (the oscillation about the slow motion).
    - ``osc_rms``: the largest per-joint RMS of x minus its centred moving average of
      ``detrend_s`` seconds (the oscillatory part, e.g. of the link torque tau_s).
    - ``effort_noise``: standard deviation of x (default the command u) about its moving
      average of ``detrend_s`` seconds (high-frequency control effort).
    - ``cartesian_*``: RMS / peak / final (mean over window) of the end-effector position
      error ||p(q_d) - p(q)|| [m], forward kinematics by Pinocchio.
    - ``diverged``: 1 if the simulation left its state bound, else 0.

    A variant that diverged yields ``inf`` for error-like metrics (unbounded) and ``nan``
    for ``stiffness`` and ``mean``.
    """
    kind = spec.kind
    if kind == "diverged":
        return 1.0 if res.diverged else 0.0
    if res.diverged:
        return math.nan if kind in ("stiffness", "mean") else math.inf
    t = res.t
    mask = _window_mask(t, spec.window)
    if not mask.any():
        return math.nan
    if kind.startswith("cartesian"):
        key = "cartesian"
        if cache is not None and key in cache:
            e = cache[key]
        else:
            e = cartesian_error(res, sc)
            if cache is not None:
                cache[key] = e
        e = e[mask]
        if kind == "cartesian_rms":
            return float(np.sqrt(np.mean(e**2)))
        if kind == "cartesian_peak":
            return float(np.max(e))
        return float(np.mean(e))
    expr = default_series(spec)
    x = _joints(series(res, expr), spec.joint)
    if kind in ("osc_amplitude", "osc_rms", "effort_noise"):
        xd = _detrended(res, x, spec.detrend_s)[mask]
        if kind == "effort_noise":
            return float(np.sqrt(np.mean(xd**2)))
        if kind == "osc_rms":
            return float(np.max(np.sqrt(np.mean(xd**2, axis=0))))
        return float(np.max(np.max(xd, axis=0) - np.min(xd, axis=0)) / 2.0)
    x = x[mask]
    if kind == "stiffness":
        load = _joints(series(res, spec.load), spec.joint)[mask]
        den = float(np.mean(x))
        return float(np.mean(load)) / den if den != 0.0 else math.inf
    if kind == "residual":
        return float(abs(np.mean(x)))
    if kind == "mean":
        return float(np.mean(x))
    if kind == "final":
        return float(np.mean(np.abs(x)))
    if kind == "rms":
        return float(np.sqrt(np.mean(x**2)))
    if kind == "peak":
        return float(np.max(np.abs(x)))
    raise ValueError(f"metric kind {kind!r}")  # unreachable: the schema restricts kinds


def series_fields(spec) -> list[tuple[str, str]]:
    """(field, series expression) of each series a metric table reads through
    :func:`series`: its ``series`` and, for a stiffness, its ``load``."""
    return [("series", default_series(spec))] + (
        [("load", spec.load)] if spec.kind == "stiffness" else []
    )


def series_read(sc, variant: str) -> tuple[str, ...]:
    """The series and block signals :func:`compute_all` reads of ``variant``'s result
    (each once; a block signal only when the variant logs it, else its metric is NaN
    either way): all that a run must log whose result feeds only its metrics
    (:attr:`flexjoint.sim.experiment.Experiment.log_only`)."""
    logged = sc.derived.get("logged", {}).get(variant, ())
    names: dict[str, None] = {}
    for spec in sc.model.metrics:
        if spec.kind == "diverged" or (spec.variants is not None and variant not in spec.variants):
            continue
        if spec.kind.startswith("cartesian"):
            exprs = ["q_d - q"]  # (kinematics.cartesian_error)
        else:
            exprs = [expr for _, expr in series_fields(spec)]
        for expr in exprs:
            for nm in series_names(expr):
                if known_series(nm, logged):
                    names.setdefault(nm)
    return tuple(names)


def compute_all(sc, variant: str, res) -> dict[str, float]:
    """Every metric of the scenario that applies to ``variant``, named ``variant.metric``."""
    out: dict[str, float] = {}
    cache: dict[str, Any] = {}
    logged = sc.derived.get("logged", {})
    for i, spec in enumerate(sc.model.metrics):
        if spec.variants is not None and variant not in spec.variants:
            continue
        try:
            out[f"{variant}.{spec.name}"] = compute(spec, res, sc, cache)
        except ParameterError as e:
            if e.name == "robot.ee_frame":
                raise from_parameter_error(sc.source, "", e) from None
            # NaN only for a block signal that another variant logs but this one does not
            pool = [k for v in (spec.variants or sc.variants) for k in logged.get(v, ())]
            pool += list(res.signals)
            for key, expr in series_fields(spec):
                for nm in series_names(expr):
                    if not known_series(nm, pool):
                        raise ScenarioError(
                            sc.source,
                            f"metrics.{i}.{key}",
                            f"got {expr!r}: unknown name {nm!r}, expected a "
                            f"series from {list(SERIES)} or a logged block "
                            f"signal {sorted(res.signals)}",
                        ) from None
            out[f"{variant}.{spec.name}"] = math.nan
    return out
