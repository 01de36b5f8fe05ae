"""The study driver: ``run_sweep`` plans the runs, skips the finished ones, hands the rest
to an engine (:mod:`flexjoint.sweep.engines`), persists each record as it arrives and
assembles the table; ``reproduce_run`` re-runs one run alone.  It runs in the process
that drives the sweep; one run is executed by :mod:`flexjoint.sweep.execute`."""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
from typing import Any

from flexjoint._util import jsonable
from flexjoint.errors import ParameterError, check_int, did_you_mean
from flexjoint.sweep.engines import (
    ENGINES,
    dask_records,
    default_workers,
    local_engine,
    local_records,
    thread_records,
)
from flexjoint.sweep.execute import RunTask
from flexjoint.sweep.interrupt import critical, signals
from flexjoint.sweep.sampler import RunDraw, apply_mode, draw
from flexjoint.sweep.schema import SweepError, SweepSpec, load_sweep
from flexjoint.sweep.store import RunStore

__all__ = [
    "SweepResult",
    "run_sweep",
    "plan",
    "scenario_nominal",
    "check_scenario_fields",
    "reproduce_run",
]


@dataclass
class SweepResult:
    """Outcome of :func:`run_sweep`.

    ``runs`` counts every run of the sweep present in the table (this call's and the ones
    resumed from ``out``), split into ``ok``, ``diverged`` and ``failed``; ``computed`` is
    how many were run by this call, ``resumed`` how many were already on disk.
    ``engine`` is the engine that ran: ``threads``, ``processes`` or ``dask`` (``local``
    resolved, see :func:`run_sweep`).
    """

    name: str
    out: str
    table: str
    runs: int
    ok: int
    diverged: int
    failed: int
    computed: int
    resumed: int
    elapsed_s: float
    engine: str
    workers: int | None
    figures: list[str] = field(default_factory=list)

    def frame(self):
        """The results table as a pandas DataFrame."""
        import pandas as pd

        return pd.read_parquet(self.table)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


# --------------------------------------------------------------------------------------
# scenario access (only for the default runner)
# --------------------------------------------------------------------------------------
def _walk(node: Any, keys: list[str]):
    for k in keys:
        if isinstance(node, list):
            if k.isdigit() and int(k) < len(node):
                node = node[int(k)]
                continue
            match = [x for x in node if isinstance(x, dict) and k in (x.get("name"), x.get("id"))]
            if not match:
                match = [x for x in node if k in (getattr(x, "name", None), getattr(x, "id", None))]
            if not match:
                raise KeyError(k)
            node = match[0]
        elif isinstance(node, dict):
            node = node[k]
        elif hasattr(node, k):
            node = getattr(node, k)
        else:
            raise KeyError(k)
    return node


def scenario_nominal(sc) -> Callable[[str], Any]:
    """``nominal(field)``: the scenario's value at a dotted path (file value or default)."""

    def nominal(path: str):
        keys = path.split(".")
        for source in (getattr(sc, "raw", None), getattr(sc, "model", None)):
            if source is None:
                continue
            try:
                v = _walk(source, keys)
            except (KeyError, IndexError, TypeError):
                continue
            if v is not None:
                return v
        raise SweepError(
            "vary",
            path,
            "a scenario field with a nominal value (needed by a relative/scale variation)",
        )

    return nominal


def _scale_base(v: Any, path: str):
    if isinstance(v, bool) or not isinstance(v, (int, float, list)):
        raise SweepError(
            "vary",
            path,
            f"a numeric scenario field for a relative/scale variation (its nominal value is {v!r})",
        )
    if isinstance(v, list):
        import numpy as np

        return np.asarray(v, dtype=float)
    return float(v)


class _Nominal:
    def __init__(self, sc) -> None:
        self._get = scenario_nominal(sc)
        self._cache: dict[str, Any] = {}

    def __call__(self, path: str):
        if path not in self._cache:
            self._cache[path] = _scale_base(self._get(path), path)
        return self._cache[path]


def _plain(v: Any):
    """A drawn value as plain Python data (numpy to Python; NaN kept)."""
    return jsonable(v, finite=False)


def check_scenario_fields(
    spec: SweepSpec, sc, nominal, runs: int, *, allow_native: bool = True
) -> None:
    """Fail fast on unknown fields or invalid values, before any run starts.

    Applies the overrides of run 0, and each grid value (with run 0's other values),
    through ``sc.with_overrides``; raises :class:`SweepError` naming the field.  Without
    ``allow_native`` a scenario so obtained with a compiled controller (in the file or
    added by an override) raises the :class:`ScenarioError` naming its library and the
    opt-in; nothing is loaded here either way.
    """
    from flexjoint.scenarios import ScenarioError, build

    d0 = draw(spec, 0, nominal)
    base = {k: _plain(v) for k, v in d0.overrides(spec).items()}
    trials = [base]
    for v in spec.grids:
        for k, g in enumerate(v.grid_points()):
            if k == 0:
                continue
            vals = dict(base)
            for f in (v.field, *v.also):
                vals[f] = _plain(apply_mode(v, g, nominal, f))
            trials.append(vals)
    from flexjoint.sweep import execute as _execute

    for overrides in trials:
        try:
            trial = sc.with_overrides(overrides)
        except ScenarioError as e:
            field_name = getattr(e, "field", "")
            raise SweepError(
                "scenario field", field_name or "?", f"a valid override ({e})"
            ) from None
        if not allow_native:
            for var in trial.model.variants:
                build.run_controllers(trial, var, False)
        _execute.keep_checked(spec.scenario_ref(), overrides, trial)  # (checked once)


# --------------------------------------------------------------------------------------
def plan(
    spec: SweepSpec, indices, nominal=None, runner=None, allow_native: bool = False
) -> Iterator[RunTask]:
    """The tasks of runs ``indices`` (draws are made here, in the calling process)."""
    ref = spec.scenario_ref()
    for i in indices:
        d: RunDraw = draw(spec, i, nominal)
        params = {k: _plain(v) for k, v in d.values.items()}
        if spec.seed_field is not None:
            params[spec.seed_field] = d.seed_value
        overrides = {k: _plain(v) for k, v in d.overrides(spec).items()}
        yield RunTask(
            index=i,
            cell=d.cell,
            scenario=ref,
            overrides=overrides,
            params=params,
            variates={k: _plain(v) for k, v in d.variates.items()},
            runner=runner,
            allow_native=allow_native,
        )


def _prepare(spec: SweepSpec, runner, nominal, runs: int, allow_native: bool = False):
    if runner is not None:
        return nominal
    try:
        from flexjoint.scenarios import ScenarioError, load
    except ImportError as e:
        raise SweepError(
            "scenario", spec.scenario, f"an importable flexjoint.scenarios ({e})"
        ) from None
    try:
        sc = load(spec.scenario_ref())
    except ScenarioError as e:
        raise SweepError("scenario", spec.scenario, f"a loadable scenario ({e})") from None
    from flexjoint.sweep import execute as _execute

    # the workers' scenario is the one just loaded and checked (a file edited since an
    # earlier sweep of this process is read anew); forked workers inherit it
    _execute._SCENARIOS[spec.scenario_ref()] = sc
    _execute._CHECKED.clear()
    check_maps(spec, sc)
    nominal = nominal or _Nominal(sc)
    check_scenario_fields(spec, sc, nominal, runs, allow_native=allow_native)
    return nominal


def map_colors(spec: SweepSpec, sc) -> list[str]:
    """What a ``[[maps]]`` ``color`` of this sweep may name: the scenario's metrics
    (``<variant>.<name>``) and claims (``<id>``), bare or as their table columns
    (``metric:...``, ``claim:...``), and the varied fields' columns (``param:``/``draw:``)."""
    names = [f"{v}.{m.name}" for m in sc.model.metrics for v in (m.variants or sc.variants)]
    names = [*names, *(f"metric:{x}" for x in names)]
    claims = [c.id for c in sc.model.claims]
    names += [*claims, *(f"claim:{x}" for x in claims)]
    names += [f"{k}:{f}" for f in spec.fields for k in ("param", "draw")]
    return names


def check_maps(spec: SweepSpec, sc) -> None:
    """Refuse, before any run, a map whose ``color`` is no metric nor claim of the
    scenario (with the default runner: another runner's outputs are known only after)."""
    allowed = map_colors(spec, sc)
    for k, m in enumerate(spec.maps):
        if m.color not in allowed:
            shown = [x for x in allowed if ":" not in x]
            raise SweepError(
                f"maps.{k}.color",
                m.color,
                "a metric or claim of the scenario ("
                + ", ".join(shown[:12])
                + (", ..." if len(shown) > 12 else "")
                + ")"
                + did_you_mean(m.color, allowed),
            )


def _metric_units(spec: SweepSpec) -> dict[str, str]:
    """``{"metric:<variant>.<name>": unit}`` of the scenario's metrics (loaded by
    :func:`_prepare`)."""
    from flexjoint.sweep import execute as _execute

    sc = _execute._SCENARIOS.get(spec.scenario_ref())
    if sc is None:
        return {}
    return {
        f"metric:{v}.{m.name}": m.unit
        for m in sc.model.metrics
        for v in (m.variants or sc.variants)
    }


def reproduce_run(
    spec: SweepSpec | str, index: int, *, runner=None, nominal=None, allow_native: bool = False
) -> dict:
    """Re-run run ``index`` of a sweep alone (same draws, same overrides); return its record
    (``allow_native`` as for :func:`run_sweep`)."""
    from flexjoint.sweep.execute import execute

    spec = spec if isinstance(spec, SweepSpec) else load_sweep(spec)
    nominal = _prepare(spec, runner, nominal, index + 1, allow_native)
    (task,) = plan(spec, [index], nominal, runner, allow_native)
    return execute(task)


def run_sweep(
    sweep: SweepSpec | str | os.PathLike,
    out: str | os.PathLike | None = None,
    *,
    engine: str = "local",
    workers: int | None = None,
    scheduler: str | None = None,
    runs: int | None = None,
    runner: Callable | None = None,
    nominal: Callable[[str], Any] | None = None,
    progress: bool = True,
    figures: bool = True,
    on_record: Callable[[dict], None] | None = None,
    max_attempts: int = 3,
    durable: bool = False,
    retry_failed: bool = False,
    force: bool = False,
    allow_native: bool = False,
) -> SweepResult:
    """Run a sweep, resuming whatever ``out`` already holds.

    Parameters
    ----------
    sweep : SweepSpec, str or path
        The sweep (see :func:`flexjoint.sweep.load_sweep`).
    out : str or path, optional
        Results folder (default ``./flexjoint-sweeps/<name>``).  Finished runs found there
        are not run again.
    engine : {"local", "threads", "processes", "dask"}
        ``threads``: ``workers`` threads of this process (default: every core), each
        running batches of runs in the batched engine with the GIL released.
        ``processes``: a pool of ``workers`` worker processes (a crash costs one run).
        ``local`` (default): ``processes`` with a custom ``runner`` or with
        ``allow_native`` (code flexjoint did not write), else ``threads``
        (:func:`flexjoint.sweep.engines.local_engine`).
        ``dask``: a Dask cluster at ``scheduler``, or a LocalCluster of ``workers``.
        :attr:`SweepResult.engine` says which engine ran.
    runs : int, optional
        Run count, overriding the sweep's (runs ``0 .. runs-1``).
    runner : callable, optional
        ``runner(scenario, overrides) -> outcome`` (picklable); default: the scenario runner.
    nominal : callable, optional
        ``nominal(field)`` for relative/scale variations with a custom runner.
    on_record : callable, optional
        Called in this process with each record as soon as it is persisted.
    max_attempts : int
        Attempts for a run whose worker process dies, before it is recorded as failed.
    durable : bool
        ``fsync`` every record file and its directory, and the table (survives an OS
        crash, not just a killed process).
    retry_failed : bool
        Run the runs recorded as failed again (their records are replaced).
    force : bool
        Write the table of runs ``0 .. runs-1`` even when ``out`` holds more runs of
        this sweep (they stay in ``OUT/runs/``); without it that is refused, so that a
        smaller ``runs`` does not silently shrink ``results.parquet``.
    allow_native : bool
        Let the scenario runner load and run the shared objects of compiled controllers
        (``kind = "compiled"``, in the scenario or added by an override: native code).
        Without it such a sweep is refused before any run starts.

    Returns
    -------
    SweepResult
    """
    t0 = time.perf_counter()
    spec = sweep if isinstance(sweep, SweepSpec) else load_sweep(sweep)
    if engine not in ENGINES:
        raise SweepError("--engine", engine, "one of " + ", ".join(ENGINES))
    try:
        workers = None if workers is None else check_int("--workers", workers, 1)
        runs = None if runs is None else check_int("--runs", runs, 1)
    except ParameterError as e:
        raise SweepError(e.name, e.value, e.expected) from None
    if scheduler is not None and engine != "dask":
        raise SweepError("--scheduler", scheduler, "no scheduler unless --engine dask")
    if engine == "local":
        engine = local_engine(custom_runner=runner is not None, allow_native=allow_native is True)
    if runs is not None:
        total = runs
    elif spec.runs is not None:  # the sweep's validation fills it in when the file has none
        total = int(spec.runs)
    else:
        raise SweepError(
            "runs", None, "a run count (given, or filled in by the sweep's validation)"
        )
    if not isinstance(allow_native, bool):
        raise SweepError("allow_native", allow_native, "true or false")
    nominal = _prepare(spec, runner, nominal, total, allow_native)
    out = os.fspath(out) if out is not None else os.path.join("flexjoint-sweeps", spec.name)
    store = RunStore(out, spec, durable=durable)
    store.open()
    store.clean_temporaries()
    beyond = sorted(i for i in store.done() if i >= total)
    if beyond and not force:
        held = len(store.done())
        raise SweepError(
            "--runs",
            total,
            f"at least {beyond[-1] + 1}: {store.out} holds {held} runs of this sweep, and "
            f"writing results.parquet for {total} would drop {len(beyond)} of them (pass "
            "--force to write the table of the first runs only, or use another --out)",
        )
    # every record file is read once; the table is assembled from these plus the new ones
    table_rows = {int(r["index"]): r for r in store.records(limit=total)}
    done = set(table_rows)
    if retry_failed:
        done -= {i for i, r in table_rows.items() if r["status"] == "failed"}
    todo = [i for i in range(total) if i not in done]
    tasks = list(plan(spec, todo, nominal, runner, allow_native))
    counts = {"ok": 0, "diverged": 0, "failed": 0}
    for i in done:
        st = table_rows[i]["status"]
        counts[st] = counts.get(st, 0) + 1

    bar = None
    if progress:
        from tqdm import tqdm

        class _Bar(tqdm):
            monitor_interval = 0  # no monitor thread: keeps the process single-threaded

        bar = _Bar(
            total=total,
            initial=len(done),
            desc=spec.name,
            unit="run",
            file=sys.stderr,
            dynamic_ncols=True,
            smoothing=0.1,
        )
        bar.set_postfix(counts, refresh=False)
    on_this_host = engine in ("threads", "processes")
    n_workers = workers if on_this_host or scheduler is None else None
    computed = 0
    # Ctrl-C / SIGTERM (see flexjoint.sweep.interrupt): never between a record file and
    # its table row; the engine stops its workers, then the table of every record on
    # disk is written, then the signal goes on (Interrupted, a KeyboardInterrupt)
    with signals():
        try:
            if tasks:
                if engine == "threads":
                    records = thread_records(tasks, workers or default_workers())
                elif engine == "processes":
                    records = local_records(
                        tasks, workers or default_workers(), max_attempts=max_attempts
                    )
                else:
                    records = dask_records(
                        tasks,
                        workers or default_workers(),
                        scheduler=scheduler,
                        key_prefix=f"flexjoint-{spec.name}-{spec.fingerprint()}",
                        max_attempts=max_attempts,
                    )
                try:
                    for rec in records:
                        with critical():
                            table_rows[int(rec["index"])] = store.write(rec)
                            computed += 1
                            counts[rec["status"]] = counts.get(rec["status"], 0) + 1
                        if bar is not None:
                            bar.set_postfix(counts, refresh=False)
                            bar.update(1)
                        if on_record is not None:
                            on_record(rec)
                finally:
                    close = getattr(records, "close", None)
                    if close is not None:
                        with critical():
                            close()
        finally:
            with critical():
                if bar is not None:
                    bar.close()
                # also on Ctrl-C: nothing finished is lost
                table = store.write_table(
                    limit=total,
                    records=[table_rows[i] for i in sorted(table_rows)],
                    units=_metric_units(spec) if runner is None else None,
                )
    figs: list[str] = []
    if figures:
        import pandas as pd

        from flexjoint.sweep.figures import summary_figures

        try:
            figs = summary_figures(pd.read_parquet(table), spec, os.path.join(store.out, "figures"))
        except Exception as e:  # the table is written; a figure problem must not hide it
            sys.stderr.write(
                f"flexjoint sweep: figures not written: {type(e).__name__}: "
                f"{str(e).splitlines()[0] if str(e) else ''}\n"
            )
    return SweepResult(
        name=spec.name,
        out=store.out,
        table=table,
        runs=sum(counts.values()),
        ok=counts["ok"],
        diverged=counts["diverged"],
        failed=counts["failed"],
        computed=computed,
        resumed=len(done),
        elapsed_s=time.perf_counter() - t0,
        engine=engine,
        workers=n_workers or (default_workers() if on_this_host else None),
        figures=figs,
    )
