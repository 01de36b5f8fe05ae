"""``run(scenario)``: simulate every variant, compute the metrics, check the claims."""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass, field

from flexjoint.scenarios import build
from flexjoint.scenarios.claims import evaluate_all
from flexjoint.scenarios.loader import Scenario, ScenarioError, load
from flexjoint.scenarios.metrics import compute_all

__all__ = ["ScenarioRun", "run", "run_variant"]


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


def run_variant(sc: Scenario, name: str):
    """Simulate one variant; returns (SimulationResult, wall seconds).  Never raises on
    divergence: the partial result has ``diverged = True``."""
    from flexjoint.sim import simulate

    var = sc.model.variants[sc.variants.index(name)]
    m = sc.model
    sig = build.signals(sc, var)
    sens, delay = build.sensors(sc, var)
    q0, theta0 = build.initial_state(sc)
    t0 = time.perf_counter()
    res = simulate(
        build.robot(sc),
        build.controllers(sc, var),
        m.duration,
        h=m.h,
        integrator=m.integrator,
        reference=sig["reference"],
        external_torque_link=sig["external_torque_link"],
        external_torque_motor=sig["external_torque_motor"],
        feedforward=sig["feedforward"],
        sensors=sens,
        sensor_delay=delay,
        q0=q0,
        theta0=theta0,
        log_every=m.log_every,
        seed=var.seed if var.seed is not None else m.seed,
        state_bound=m.state_bound,
        raise_on_divergence=False,
    )
    return res, time.perf_counter() - t0


def run(
    scenario: Scenario | str, variants: Iterable[str] | None = None, keep_results: bool = True
) -> ScenarioRun:
    """Run a scenario: every variant (or the subset ``variants``), its metrics and claims.

    Parameters
    ----------
    scenario : a :class:`Scenario` or a name / path for :func:`load`
    variants : names of the variants to run (default all); claims whose metrics were
        not computed are skipped
    keep_results : keep the time series in ``.results`` (drop them for large sweeps)

    Returns
    -------
    ScenarioRun
    """
    sc = scenario if isinstance(scenario, Scenario) else load(scenario)
    names = sc.variants if variants is None else list(variants)
    for v in names:
        if v not in sc.variants:
            raise ScenarioError(sc.source, "variants", f"got {v!r}, expected one of {sc.variants}")
    out = ScenarioRun(sc)
    for v in names:
        res, wall = run_variant(sc, v)
        out.wall_s[v] = wall
        if res.diverged:
            out.diverged[v] = {"t": float(res.t_diverged), "state": str(res.diverged_state)}
        out.metrics.update(compute_all(sc, v, res))
        if keep_results:
            out.results[v] = res
    out.claims = evaluate_all(sc, out.metrics, None if variants is None else names)
    return out
