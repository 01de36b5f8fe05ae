"""Whole-scenario consistency checks, after the schema: lengths per joint, rates
against the physics step, windows against the duration, the names that metrics, claims
and plots refer to; then every block is built once, so a scenario that loads runs
(a compiled controller excepted: its library is not loaded before a run asks for it, so
its own rate and functions are checked then)."""

from __future__ import annotations

from flexjoint.errors import ParameterError
from flexjoint.scenarios import build
from flexjoint.scenarios.errors import ScenarioError, from_parameter_error
from flexjoint.scenarios.kinematics import end_effector, urdf_file
from flexjoint.scenarios.metrics import series_fields
from flexjoint.scenarios.series import check_series, known_series, series_names
from flexjoint.sim.blocks import (
    BlockSpec,
    OpenLoop,
    compiled_in,
    period_steps,
    replace_compiled,
)
from flexjoint.sim.result import SERIES
from flexjoint.sim.simulate import check_run_size, expand_controllers

__all__ = ["check"]


def check(sc) -> None:
    """Cross-field checks: lengths per joint, rates vs the physics step, windows vs the
    duration, names referenced by metrics, claims and plots; then build everything once."""
    m, file, n = sc.model, sc.source, sc.n
    if m.h >= m.duration:
        raise ScenarioError(
            file, "h", f"got {m.h}, expected a physics step below the duration {m.duration} s"
        )
    r = m.robot
    if getattr(r, "preset", None) is None:
        if m.drive is None:
            raise ScenarioError(
                file,
                "drive",
                "missing, expected a [drive] table (required unless "
                "robot.preset supplies the drives)",
            )
        for key in ("damping_ratio", "torque_limits"):
            if key in r.model_fields_set:
                raise ScenarioError(
                    file,
                    f"robot.{key}",
                    f"got {getattr(r, key)!r}, expected it only with robot.preset",
                )
    elif m.drive is not None:
        raise ScenarioError(
            file,
            "drive",
            f"got a [drive] table, expected none with robot.preset = "
            f"{r.preset!r} (the preset supplies the drives)",
        )
    for key in ("q0", "theta0"):
        v = getattr(m, key)
        if v is not None and not (key == "theta0" and v == "static"):
            build.per_joint(key, v, n, file)
    names = [v.name for v in m.variants]
    for i, v in enumerate(names):
        if names.index(v) != i:
            raise ScenarioError(
                file,
                f"variants.{i}.name",
                f"got {v!r}, expected a name not used by another variant",
            )
    try:  # the run and its log fit the engine (the rule of simulate())
        steps = check_run_size(m.duration, m.h, m.log_every, n)
    except ParameterError as e:
        raise from_parameter_error(file, "", e, keep_path=True) from None
    rb = build.robot(sc)
    build.initial_state(sc)
    logged = {}
    for vi, var in enumerate(m.variants):
        build.signals(sc, var)
        _, delay = build.sensors(sc, var)
        logged[var.name], sensor_period = _check_blocks(sc, vi, var, rb)
        if delay > steps // sensor_period:
            where = f"variants.{vi}.sensors" if var.sensors is not None else "sensors"
            raise ScenarioError(
                file,
                f"{where}.delay",
                f"got {delay}, expected a delay of at most the run's "
                f"{steps // sensor_period} sensor samples (variant {var.name!r})",
            )
    sc.derived["logged"] = logged
    metric_names = set()
    for i, mt in enumerate(m.metrics):
        for vn in mt.variants or []:
            if vn not in names:
                raise ScenarioError(
                    file, f"metrics.{i}.variants", f"got {vn!r}, expected one of {names}"
                )
        if mt.window is not None and mt.window[1] > m.duration + 1e-12:
            raise ScenarioError(
                file,
                f"metrics.{i}.window",
                f"got {list(mt.window)}, expected a window inside the duration {m.duration} s",
            )
        if mt.joint != "all":
            for j in [mt.joint] if isinstance(mt.joint, int) else mt.joint:
                if j >= n:
                    raise ScenarioError(
                        file, f"metrics.{i}.joint", f"got {j}, expected a joint index 0..{n - 1}"
                    )
        if mt.kind.startswith("cartesian") and urdf_file(sc) is None:
            raise ScenarioError(
                file,
                f"metrics.{i}.kind",
                f"got {mt.kind!r}, expected a robot with a URDF "
                "(forward kinematics) for Cartesian metrics",
            )
        if mt.kind.startswith("cartesian"):
            try:
                end_effector(sc)
            except ParameterError as e:
                raise from_parameter_error(file, "", e) from None
        elif mt.kind != "diverged":
            for key, expr in series_fields(mt):
                _check_metric_series(sc, f"metrics.{i}.{key}", expr, mt.variants or names, logged)
        for vn in mt.variants or names:
            full = f"{vn}.{mt.name}"
            if full in metric_names:
                raise ScenarioError(
                    file,
                    f"metrics.{i}.name",
                    f"got {mt.name!r}, expected a metric name not used twice",
                )
            metric_names.add(full)
    for i, c in enumerate(m.claims):
        if c.metric not in metric_names:
            raise ScenarioError(
                file,
                f"claims.{i}.metric",
                f"got {c.metric!r}, expected a metric '<variant>.<name>' defined in [[metrics]]",
            )
        if c.ref is not None and c.ref not in metric_names:
            raise ScenarioError(
                file, f"claims.{i}.ref", f"got {c.ref!r}, expected a metric defined in [[metrics]]"
            )
        if c.op in ("<", "<=", ">", ">=") and (c.value is None) == (c.ref is None):
            raise ScenarioError(
                file, f"claims.{i}.value", "expected exactly one of 'value' or 'ref'"
            )
        if c.op == "within" and (
            c.value is None and c.ref is None or (c.rel_tol is None and c.abs_tol is None)
        ):
            raise ScenarioError(
                file,
                f"claims.{i}.rel_tol",
                "expected 'value' (or 'ref') and 'rel_tol' or 'abs_tol' for op = \"within\"",
            )
        if c.op == "between" and (c.lo is None or c.hi is None or not c.lo < c.hi):
            raise ScenarioError(file, f"claims.{i}.lo", "expected 'lo' < 'hi' for op = \"between\"")
    for i, p in enumerate(m.plots):
        for vn in p.variants or []:
            if vn not in names:
                raise ScenarioError(
                    file, f"plots.{i}.variants", f"got {vn!r}, expected one of {names}"
                )
        for k, s in enumerate(p.series):
            try:
                check_series(s)
            except ValueError as e:
                raise ScenarioError(file, f"plots.{i}.series", str(e)) from None
            # like a metric's: a logged quantity or a signal one of the plot's variants logs
            _check_metric_series(sc, f"plots.{i}.series.{k}", s, p.variants or names, logged)


def _check_blocks(sc, vi: int, var, rb) -> tuple[tuple[str, ...], int]:
    """Expand and build every controller of a variant; check each block's rate against
    the physics step (:func:`flexjoint.sim.blocks.period_steps`, the engine's rule).
    Returns the full names ``<block>.<kind>.<signal>`` of the block signals it logs and
    the sensor period (the fastest block's, in physics steps)."""
    h, file = sc.model.h, sc.source
    names: list[str] = []
    periods: list[int] = []
    specs = build.controller_specs(sc, var)
    b = 0
    for i, spec in enumerate(specs):
        where = f"variants.{vi}.controllers.{i}"
        try:
            blocks = expand_controllers(spec, rb)
        except ParameterError as e:
            raise from_parameter_error(file, where, e) from None
        for blk in blocks:
            # a compiled controller's own rate is in its library, read only for a run
            if blk.rate_hz is not None:
                try:
                    periods.append(period_steps(float(blk.rate_hz), h, "block"))
                except ParameterError as e:
                    key = _rate_key(spec, var.controllers[i], blk.rate_hz)
                    raise ScenarioError(
                        file, f"{where}.{key}", f"got {blk.rate_hz:g}, expected {e.expected}"
                    ) from None
            try:
                native = _stand_in(blk).build(rb)
            except ParameterError as e:
                raise from_parameter_error(file, where, e) from None
            names.extend(f"{b}.{native.kind}.{x}" for x in native.log_names())
            b += 1
    return tuple(names), min(periods, default=1)


def _stand_in(blk):
    """``blk`` for the names of its logged signals, never run: each compiled controller in
    it (whose library is loaded only for a run, with the opt-in) replaced by an open loop
    of its rate, which like it logs nothing."""
    if not compiled_in(blk):
        return blk
    return replace_compiled(
        blk, lambda c: OpenLoop(rate_hz=c.rate_hz if c.rate_hz is not None else 1.0, name=c.name)
    )


def _rate_key(spec, table: dict, rate: float) -> str:
    """The table key that set a block's rate (``rate_hz``, or e.g. ``inner_rate_hz`` of a
    factory such as ``letien``)."""
    if isinstance(spec, BlockSpec):
        return "rate_hz"
    for k, v in table.items():
        if k.endswith("rate_hz") and isinstance(v, (int, float)) and float(v) == float(rate):
            return k
    return "rate_hz"


def _check_metric_series(sc, where: str, expr, variants, logged: dict) -> None:
    """A metric's (or a plot's) series must parse and name a result series or a signal
    logged by at least one of its variants (variants without it get NaN, or no line)."""
    file = sc.source
    try:
        parts = series_names(expr)
    except ValueError as e:
        raise ScenarioError(file, where, str(e)) from None
    pool = [k for v in variants for k in logged.get(v, ())]
    for nm in parts:
        if not known_series(nm, pool):
            sig = sorted({k.split(".")[-1] for k in pool})
            raise ScenarioError(
                file,
                where,
                f"got {expr!r}: unknown name {nm!r}, expected a series "
                f"from {list(SERIES)} or a logged block signal "
                f"{sig} (or 'a - b')",
            )
