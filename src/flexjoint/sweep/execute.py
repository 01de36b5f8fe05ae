"""Execute one run of a sweep (in a worker process) and turn its outcome into a record.

A :class:`RunTask` is what the driver (:mod:`flexjoint.sweep.study`) sends to a worker;
:func:`execute` runs it and returns its record.

A *runner* is any picklable callable ``runner(scenario, overrides) -> outcome``, where
``outcome`` has ``metrics`` (flat ``{name: float}``), ``claims`` (list of dicts with
``claim`` and ``holds``, or ``{name: bool}``) and ``diverged`` (``{variant: {"t", "state"}}``),
as attributes or dict keys.  The default, :func:`scenario_runner`, loads the scenario with
:func:`flexjoint.scenarios.load`, applies the overrides and calls
:func:`flexjoint.scenarios.run`.  Any exception a runner raises is recorded as a failed run
with its message; a divergence is recorded with its time and state.
"""

from __future__ import annotations

import math
import os
import socket
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "RunTask",
    "execute",
    "execute_batch",
    "batchable",
    "scenario_runner",
    "outcome_fields",
    "claim_key",
]

# loaded scenario by reference, per process (shared by a sweep's threads: a scenario is
# not modified by its runs; one loaded by two threads at once is kept once)
_SCENARIOS: dict[str, Any] = {}


@dataclass(frozen=True)
class RunTask:
    """Everything a worker needs for one run (small and picklable)."""

    index: int
    cell: int
    scenario: str
    overrides: dict[str, Any]
    params: dict[str, Any] = field(default_factory=dict)
    variates: dict[str, Any] = field(default_factory=dict)
    runner: Callable | None = None
    attempt: int = 1
    allow_native: bool = False  # the default runner may load compiled controllers


def _load(ref: str):
    sc = _SCENARIOS.get(ref)
    if sc is None:
        from flexjoint.scenarios import load

        sc = _SCENARIOS.setdefault(ref, load(ref))
    return sc


# Scenarios with a run's overrides applied, checked by the sweep's up-front check
# (study.check_scenario_fields) in this process: each is handed to the first run with
# those overrides instead of being checked again.  Cleared when a sweep starts; bounded.
_CHECKED: dict[tuple[str, str], Any] = {}
_CHECKED_MAX = 256


def _checked_key(ref: str, overrides: dict[str, Any]) -> tuple[str, str]:
    import json

    return ref, json.dumps(overrides, sort_keys=True, allow_nan=True, default=repr)


def keep_checked(ref: str, overrides: dict[str, Any], sc: Any) -> None:
    """Keep ``sc``, the scenario ``ref`` with ``overrides`` applied and checked, for the
    run that asks for the same (:func:`scenario_of`)."""
    if len(_CHECKED) < _CHECKED_MAX:
        _CHECKED[_checked_key(ref, overrides)] = sc


def scenario_of(ref: str, overrides: dict[str, Any]) -> Any:
    """The scenario ``ref`` with ``overrides`` applied (checked): the one kept by
    :func:`keep_checked`, once, else loaded and overridden here."""
    if overrides:
        kept = _CHECKED.pop(_checked_key(ref, overrides), None)
        if kept is not None:
            return kept
    sc = _load(ref)
    return sc.with_overrides(overrides) if overrides else sc


def scenario_runner(scenario: str, overrides: dict[str, Any], *, allow_native: bool = False) -> Any:
    """Default runner: ``run(load(scenario).with_overrides(overrides), keep_results=False)``
    (``allow_native``: its compiled controllers may load their shared objects)."""
    from flexjoint.scenarios import run

    return run(scenario_of(scenario, overrides), keep_results=False, allow_native=allow_native)


def _get(o: Any, name: str, default=None):
    if isinstance(o, dict):
        return o.get(name, default)
    return getattr(o, name, default)


def claim_key(c: dict, seen: dict[str, int]) -> str:
    """Column name of a claim: its variant/scenario-qualified text, made unique."""
    name = str(c.get("id") or c.get("claim") or c.get("metric") or "claim")
    if seen.get(name):
        seen[name] += 1
        name = f"{name} #{seen[name]}"
    else:
        seen[name] = 1
    return name


def outcome_fields(outcome: Any) -> tuple[dict[str, float], dict[str, bool | None], dict]:
    """``(metrics, claims, diverged)`` of a runner outcome, normalised to plain types."""
    metrics = {}
    for k, v in dict(_get(outcome, "metrics", {}) or {}).items():
        try:
            metrics[str(k)] = float(v)
        except (TypeError, ValueError):
            metrics[str(k)] = math.nan
    raw_claims = _get(outcome, "claims", []) or []
    claims: dict[str, bool | None] = {}
    if isinstance(raw_claims, dict):
        claims = {str(k): (None if v is None else bool(v)) for k, v in raw_claims.items()}
    else:
        seen: dict[str, int] = {}
        for c in raw_claims:
            h = c.get("holds")
            claims[claim_key(c, seen)] = None if h is None else bool(h)
    diverged = {}
    for variant, d in dict(_get(outcome, "diverged", {}) or {}).items():
        diverged[str(variant)] = {
            "t": float(_get(d, "t", math.nan)),
            "state": str(_get(d, "state", "")),
        }
    return metrics, claims, diverged


def new_record(task: RunTask) -> dict[str, Any]:
    """The record of ``task`` run by this process, before its outcome is filled in."""
    return {
        "index": task.index,
        "cell": task.cell,
        "params": task.params,
        "variates": task.variates,
        "attempts": task.attempt,
        "worker": f"{socket.gethostname()}:{os.getpid()}",
        "status": "ok",
        "error": None,
        "diverged_t": None,
        "diverged_state": None,
        "metrics": {},
        "claims": {},
        "diverged": {},
    }


def _record_outcome(record: dict[str, Any], outcome: Any) -> None:
    metrics, claims, diverged = outcome_fields(outcome)
    record.update(metrics=metrics, claims=claims, diverged=diverged)
    if diverged:
        first = min(
            diverged.items(),
            key=lambda kv: kv[1]["t"] if math.isfinite(kv[1]["t"]) else math.inf,
        )
        record.update(
            status="diverged",
            diverged_t=first[1]["t"],
            diverged_state=f"{first[0]}: {first[1]['state']}"
            if len(diverged) == 1
            else "; ".join(f"{k}: {v['state']} at t = {v['t']:g} s" for k, v in diverged.items()),
        )


def _record_error(record: dict[str, Any], e: BaseException) -> None:
    msg = str(e).strip().splitlines()[0] if str(e).strip() else ""
    tb = traceback.extract_tb(e.__traceback__)
    where = f" ({os.path.basename(tb[-1].filename)}:{tb[-1].lineno})" if tb else ""
    record.update(status="failed", error=f"{type(e).__name__}: {msg}{where}")


def execute(task: RunTask) -> dict:
    """Run one task and return its record; never raises for a failing or diverging run."""
    t0 = time.perf_counter()
    record = new_record(task)
    try:
        if task.runner is None:
            outcome = scenario_runner(
                task.scenario, dict(task.overrides), allow_native=task.allow_native
            )
        else:
            outcome = task.runner(task.scenario, dict(task.overrides))
        _record_outcome(record, outcome)
    except Exception as e:  # recorded, never dropped
        _record_error(record, e)
    record["elapsed_s"] = time.perf_counter() - t0
    return record


def batchable(task: RunTask) -> bool:
    """Whether ``task`` may share a batch: the default scenario runner (a custom runner
    runs alone, as it always did)."""
    return task.runner is None


def execute_batch(tasks: list[RunTask]) -> list[dict]:
    """The records of ``tasks`` (default runner, one ``allow_native``), their simulations
    run together in the batched engine (:func:`flexjoint.scenarios.runner.run_many`).
    Every record equals :func:`execute`'s for the same task (the same samples, metrics,
    claims and status; a task whose scenario cannot be built gets its own failed record);
    ``elapsed_s`` is the batch's time shared out.  Should the batch itself raise, each
    remaining task is executed alone, so every error is its own run's."""
    if (
        len(tasks) <= 1
        or not all(batchable(t) for t in tasks)
        or len({t.allow_native for t in tasks}) > 1
    ):
        return [execute(t) for t in tasks]
    from flexjoint.scenarios.runner import run_many

    t0 = time.perf_counter()
    out: dict[int, dict] = {}
    loaded = []
    for t in tasks:  # the scenario of each run (a bad draw fails its own run here)
        try:
            loaded.append((t, scenario_of(t.scenario, dict(t.overrides))))
        except Exception:
            out[t.index] = execute(t)
    if loaded:
        try:
            outcomes = run_many(
                [sc for _, sc in loaded], keep_results=False, allow_native=tasks[0].allow_native
            )
        except Exception:
            for t, _ in loaded:
                out[t.index] = execute(t)
        else:
            share = (time.perf_counter() - t0) / len(loaded)
            for (t, _), outcome in zip(loaded, outcomes):
                record = new_record(t)
                try:
                    _record_outcome(record, outcome)
                except Exception as e:
                    _record_error(record, e)
                record["elapsed_s"] = share
                out[t.index] = record
    return [out[t.index] for t in tasks]
