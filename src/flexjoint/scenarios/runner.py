"""``run(scenario)``: simulate every variant, compute the metrics, check the claims."""

from __future__ import annotations

import html
import math
import time
import typing
from collections.abc import Iterable
from dataclasses import dataclass, field

from flexjoint.scenarios import build
from flexjoint.scenarios.claims import evaluate_all
from flexjoint.scenarios.loader import Scenario, ScenarioError, load
from flexjoint.scenarios.metrics import compute_all, series_read

__all__ = ["ScenarioRun", "run", "run_many", "run_variant", "variant_arguments"]


@dataclass
class ScenarioRun:
    """Outcome of :func:`run`.

    Attributes
    ----------
    scenario : the :class:`Scenario` that ran
    metrics : flat ``{"<variant>.<metric>": float}``
    claims : one dict a claim: scenario, claim, text, published, metric, value,
        criterion, target, holds, note
    diverged : ``{variant: {"t": float, "state": str}}`` for runs that left the state bound
    results : ``{variant: SimulationResult}`` (empty with ``keep_results=False``)
    wall_s : ``{variant: seconds}`` of simulation time
    """

    scenario: Scenario
    metrics: dict = field(default_factory=dict)
    claims: list = field(default_factory=list)
    diverged: dict = field(default_factory=dict)
    results: dict = field(default_factory=dict)
    wall_s: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        return self.scenario.name

    @property
    def all_hold(self) -> bool:
        return all(c["holds"] for c in self.claims)

    def __repr__(self) -> str:
        held = sum(c["holds"] for c in self.claims)
        div = f", diverged: {', '.join(self.diverged)}" if self.diverged else ""
        return (
            f"<ScenarioRun {self.name}: {len(self.wall_s)} variants, {len(self.metrics)} "
            f"metrics, {held}/{len(self.claims)} claims hold{div}>"
        )

    def _repr_html_(self) -> str:
        """The claims table for notebooks: claim, published statement (published claims
        only), value, criterion, verdict; then the divergences."""
        e = html.escape

        def num(x) -> str:
            if x is None:
                return "–"
            if isinstance(x, float) and not math.isfinite(x):
                return "diverged" if x > 0 else str(x)
            return f"{x:.4g}" if isinstance(x, (int, float)) else e(str(x))

        rows = "".join(
            f"<tr><td><b>{e(c['claim'])}</b><br>{e(c.get('text', ''))}</td>"
            f"<td>{e(c.get('published') or '–')}</td>"
            f"<td style='font-family:monospace'>{num(c['value'])}</td>"
            f"<td style='font-family:monospace'>{e(c['criterion'])}</td>"
            f"<td style='color:{'#146c2e' if c['holds'] else '#a4161a'};font-weight:600'>"
            f"{'holds' if c['holds'] else 'does not hold'}</td></tr>"
            for c in self.claims
        )
        held = sum(c["holds"] for c in self.claims)
        cap = f"<b>{e(self.name)}</b>: {held} of {len(self.claims)} claims hold"
        div = "".join(
            f"<p style='color:#a4161a'>{e(v)} diverged at t = {d['t']:.4g} s ({e(d['state'])})</p>"
            for v, d in self.diverged.items()
        )
        return (
            f"<table><caption style='text-align:left'>{cap}</caption><tr><th>claim</th>"
            "<th>published</th><th>value</th><th>criterion</th><th>verdict</th></tr>"
            f"{rows}</table>{div}{self._metric_table(num)}{self._svg()}"
        )

    def _metric_table(self, num) -> str:
        """Rows: the variants; columns: the metrics with their units."""
        e = html.escape
        units = {m.name: m.unit for m in self.scenario.model.metrics}
        variants: dict[str, None] = {}
        names: dict[str, None] = {}
        for key in self.metrics:
            v, _, m = key.partition(".")
            variants.setdefault(v)
            names.setdefault(m)
        if not names:
            return ""
        head = "".join(
            f"<th>{e(m)}" + (f" [{e(units[m])}]" if units.get(m) else "") + "</th>" for m in names
        )
        rows = "".join(
            f"<tr><td>{e(v)}</td>"
            + "".join(
                f"<td style='font-family:monospace'>{num(self.metrics.get(f'{v}.{m}'))}</td>"
                for m in names
            )
            + "</tr>"
            for v in variants
        )
        return (
            "<table><caption style='text-align:left'>metrics</caption>"
            f"<tr><th>variant</th>{head}</tr>{rows}</table>"
        )

    def _svg(self) -> str:
        """The small figure of the summary: the link angle ``q`` (first joint) of every
        variant kept in ``results`` (inline SVG)."""
        runs = {v: r for v, r in self.results.items() if len(r) > 1}
        if not runs:
            return ""
        from matplotlib.figure import Figure

        from flexjoint.design.plots import REPR_SIZE, inline_svg

        fig = Figure(figsize=(REPR_SIZE[0] * 1.5, REPR_SIZE[1]), layout="constrained")
        ax = fig.subplots(1, 1)
        for k, (v, r) in enumerate(runs.items()):
            step = max(1, math.ceil(len(r) / 400))
            ax.plot(r.t[::step], r.q[::step, 0], color=f"C{k % 10}", lw=1.1, label=v)
        ax.set_xlabel("t [s]", fontsize=8)
        ax.set_ylabel("q [rad] (joint 1)", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
        return f"<div>{inline_svg(fig)}</div>"


def variant_arguments(
    sc: Scenario, name: str, controllers: list | None = None, *, allow_native: bool = False
) -> dict:
    """The :func:`flexjoint.sim.simulate` arguments of variant ``name`` of ``sc`` (robot,
    controllers, allow_native and the fields of its experiment,
    :func:`flexjoint.scenarios.build.experiment`, but its divergence rule), as
    :func:`run_variant` runs them."""
    import dataclasses

    var = sc.model.variants[sc.variants.index(name)]
    blocks = build.run_controllers(sc, var, allow_native) if controllers is None else controllers
    exp = build.experiment(sc, var)
    setup = {
        f.name: getattr(exp, f.name)
        for f in dataclasses.fields(exp)
        if f.name != "raise_on_divergence"
    }
    return dict(robot=build.robot(sc), controllers=blocks, allow_native=allow_native, **setup)


def run_variant(
    sc: Scenario,
    name: str,
    controllers: list | None = None,
    *,
    allow_native: bool = False,
    metrics_only: bool = False,
):
    """Simulate one variant; returns (SimulationResult, wall seconds).  Never raises on
    divergence: the partial result has ``diverged = True``.  ``controllers`` replaces the
    variant's block descriptions (e.g. a generated controller in place of the native
    one), everything else of the scenario kept.  ``allow_native`` loads and runs the
    shared object of a compiled controller (without it such a variant is refused).
    ``metrics_only``: log only what the scenario's metrics read (:func:`series_read`)."""
    from flexjoint.sim.simulate import simulate

    var = sc.model.variants[sc.variants.index(name)]
    blocks = build.run_controllers(sc, var, allow_native) if controllers is None else controllers
    exp = build.experiment(sc, var)
    if metrics_only:
        exp = exp.replace(log_only=series_read(sc, name))
    t0 = time.perf_counter()
    res = simulate(build.robot(sc), blocks, exp, allow_native=allow_native)
    return res, time.perf_counter() - t0


def run_many(
    scenarios: Iterable[Scenario],
    keep_results: bool = True,
    *,
    allow_native: bool = False,
    batch_size: int = 16,
    threads: int | None = 1,
) -> list[ScenarioRun]:
    """:func:`run` of every scenario (all variants), their simulations together in the
    batched engine (:func:`flexjoint.sim.batch.simulate_batch`: runs of equal duration,
    step, integrator and log interval share calls).  Each outcome equals :func:`run`'s
    (the same samples, so the same metrics and claims); ``wall_s`` is a variant's share
    of its batch's wall time.  Raises what the first failing scenario raises (run the
    scenarios one by one with :func:`run` to tell each one's error)."""
    from flexjoint.sim.batch import simulate_batch

    scs = list(scenarios)
    for sc in scs:  # refuse (or load) every compiled controller before any run
        for var in sc.model.variants:
            build.run_controllers(sc, var, allow_native)
    shared = ("duration", "h", "integrator", "log_every", "allow_native")
    groups: dict[tuple, list[tuple[int, str, dict]]] = {}
    for k, sc in enumerate(scs):
        for v in sc.variants:
            args = variant_arguments(sc, v, allow_native=allow_native)
            if not keep_results:  # log what the metrics read, nothing else
                args["log_only"] = series_read(sc, v)
            key = tuple(args.pop(a) for a in shared)
            groups.setdefault(key, []).append((k, v, args))
    results: dict[tuple[int, str], typing.Any] = {}
    walls: dict[tuple[int, str], float] = {}
    for (duration, h, integrator, log_every, native), items in groups.items():
        t0 = time.perf_counter()
        batch = simulate_batch(
            [args for _, _, args in items],
            duration,
            h=h,
            integrator=integrator,
            log_every=log_every,
            allow_native=native,
            batch_size=batch_size,
            threads=threads,
        )
        share = (time.perf_counter() - t0) / len(items)
        for (k, v, _), res in zip(items, batch):
            results[(k, v)] = res
            walls[(k, v)] = share
    outs = []
    for k, sc in enumerate(scs):
        out = ScenarioRun(sc)
        for v in sc.variants:  # in run()'s order
            res = results[(k, v)]
            out.wall_s[v] = walls[(k, v)]
            if res.diverged:
                out.diverged[v] = {"t": float(res.t_diverged), "state": str(res.diverged_state)}
            out.metrics.update(compute_all(sc, v, res))
            if keep_results:
                out.results[v] = res
        out.claims = evaluate_all(sc, out.metrics, None)
        outs.append(out)
    return outs


def run(
    scenario: Scenario | str,
    variants: Iterable[str] | None = None,
    keep_results: bool = True,
    *,
    allow_native: bool = False,
) -> ScenarioRun:
    """Run a scenario: every variant (or the subset ``variants``), its metrics and claims.

    Parameters
    ----------
    scenario : a :class:`Scenario` or a name / path for :func:`load`
    variants : names of the variants to run (default all); claims whose metrics were
        not computed are skipped
    keep_results : keep the time series in ``.results`` (drop them for large sweeps)
    allow_native : load and run the shared objects of the variants' compiled controllers
        (native code); without it a run of such a variant is refused before any variant
        runs (the variants not run are not looked at)

    Returns
    -------
    ScenarioRun
    """
    sc = scenario if isinstance(scenario, Scenario) else load(scenario)
    names = sc.variants if variants is None else list(variants)
    for v in names:
        if v not in sc.variants:
            raise ScenarioError(sc.source, "variants", f"got {v!r}, expected one of {sc.variants}")
    for v in names:  # refuse (or load) every compiled controller before any run
        build.run_controllers(sc, sc.model.variants[sc.variants.index(v)], allow_native)
    out = ScenarioRun(sc)
    for v in names:
        res, wall = run_variant(sc, v, allow_native=allow_native, metrics_only=not keep_results)
        out.wall_s[v] = wall
        if res.diverged:
            out.diverged[v] = {"t": float(res.t_diverged), "state": str(res.diverged_state)}
        out.metrics.update(compute_all(sc, v, res))
        if keep_results:
            out.results[v] = res
    out.claims = evaluate_all(sc, out.metrics, None if variants is None else names)
    return out
