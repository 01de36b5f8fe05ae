"""Published claims as numeric criteria on the metrics.

A claim table reads ``metric op value`` or ``metric op factor * ref`` with ``op`` in
``<, <=, >, >=``; ``within`` (``|metric - target| <= rel_tol |target|`` or ``<= abs_tol``,
target = ``value`` or ``factor * ref``); ``between`` (``lo <= metric <= hi``).  A claim
whose metric or reference is not finite (``inf``: a run that diverged; ``nan``: a
missing signal) does not hold.
"""

from __future__ import annotations

import math

__all__ = ["evaluate", "evaluate_all"]


def _fmt(x: float) -> str:
    if x is None:
        return "?"
    if not math.isfinite(x):
        return str(x)
    return f"{x:.4g}"


def evaluate(scenario: str, c, metrics: dict[str, float]) -> dict:
    """One claim -> ``{scenario, claim, text, published, metric, value, criterion,
    target, holds, note}``."""
    value = metrics.get(c.metric, math.nan)
    target = None
    if c.ref is not None:
        rv = metrics.get(c.ref, math.nan)
        target = c.factor * rv
        rhs = (
            f"{c.ref}" if c.factor == 1.0 else f"{c.factor:g} * {c.ref}"
        ) + f" (= {_fmt(target)})"
    elif c.value is not None:
        target = c.value
        rhs = _fmt(target)
    else:
        rhs = ""
    op = c.op
    if op in ("<", "<=", ">", ">="):
        crit = f"{c.metric} {op} {rhs}"
        if target is None or not (math.isfinite(value) and math.isfinite(target)):
            holds = False  # a diverged run (inf) or a missing metric (nan) supports nothing
        else:
            holds = {
                "<": value < target,
                "<=": value <= target,
                ">": value > target,
                ">=": value >= target,
            }[op]
    elif op == "within":
        tol_txt = f"{c.rel_tol * 100:g}% of |target|" if c.rel_tol is not None else f"{c.abs_tol:g}"
        crit = f"|{c.metric} - {rhs}| <= {tol_txt}"
        if (
            math.isnan(value)
            or target is None
            or not math.isfinite(target)
            or not math.isfinite(value)
        ):
            holds = False
        else:
            tol = c.rel_tol * abs(target) if c.rel_tol is not None else c.abs_tol
            holds = abs(value - target) <= tol
    else:  # between
        crit = f"{c.lo:g} <= {c.metric} <= {c.hi:g}"
        holds = math.isfinite(value) and c.lo <= value <= c.hi
    return {
        "scenario": scenario,
        "claim": c.id,
        "text": c.text,
        "published": c.published,
        "metric": c.metric,
        "value": value,
        "criterion": crit,
        "target": target,
        "holds": bool(holds),
        "note": c.note,
    }


def evaluate_all(sc, metrics: dict[str, float], variants=None) -> list[dict]:
    """Every claim of the scenario whose metrics were computed (all, unless a variant
    subset was run)."""
    out = []
    for c in sc.model.claims:
        needed = [c.metric] + ([c.ref] if c.ref else [])
        if variants is not None and not all(m in metrics for m in needed):
            continue
        out.append(evaluate(sc.name, c, metrics))
    return out
