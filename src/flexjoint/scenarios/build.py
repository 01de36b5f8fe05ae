"""Turn a validated scenario model into flexjoint objects: robot, signals, sensors and
controller block specs.

The controller kinds of the TOML format map onto block specs in one place,
:data:`CONTROLLERS` (kind -> (spec class path, converter)).  Converters receive the
validated controller table and a :class:`Ctx` and return a list of block specs (outer
loop first).
"""

from __future__ import annotations

import importlib
import math
import os
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from flexjoint.errors import ParameterError
from flexjoint.scenarios import schema as S

__all__ = ["CONTROLLERS", "robot", "initial_state", "signals", "sensors", "controllers", "check",
           "robot_dof"]


def _err(file: str, field_: str, message: str):
    from flexjoint.scenarios.loader import ScenarioError

    return ScenarioError(file, field_, message)


def _perr(file: str, prefix: str, e: ParameterError):
    from flexjoint.scenarios.loader import from_parameter_error

    return from_parameter_error(file, prefix, e)


# ---------------------------------------------------------------------------------------
# Robot
# ---------------------------------------------------------------------------------------
def robot_dof(model: S.ScenarioModel, file: str, base_dir: str) -> int:
    """Number of joints of the scenario's robot (checks URDF paths)."""
    r = model.robot
    if r.kind == "inertia":
        return len(r.J) if isinstance(r.J, list) else 1
    if r.kind == "inverted_stick":
        return 1
    if r.kind == "planar2":
        return 2
    if r.kind == "panda":
        return 7
    path = urdf_path(r, base_dir)
    if not os.path.isfile(path):
        raise _err(file, "robot.urdf", f"got {r.urdf!r}, expected an existing URDF file "
                                       f"(relative to {base_dir})")
    return len(r.joints)


def urdf_path(r, base_dir: str) -> str:
    return r.urdf if os.path.isabs(r.urdf) else os.path.join(base_dir, r.urdf)


def _vec(name: str, v, n: int, file: str) -> np.ndarray:
    if isinstance(v, list):
        if len(v) != n:
            raise _err(file, name, f"got {len(v)} values, expected {n} (one per joint) or a "
                                   "single number")
        return np.asarray(v, dtype=float)
    return np.full(n, float(v))


def link_model(sc):
    """The scenario's :class:`~flexjoint.models.LinkModel`."""
    from flexjoint.models import InertiaLinks, InvertedStick, PlanarArm2, UrdfRobot
    from flexjoint.models.robots import PANDA_JOINTS, panda_urdf_path

    r, file = sc.model.robot, sc.source
    try:
        if r.kind == "inertia":
            return InertiaLinks(tuple(_vec("robot.J", r.J, sc.n, file)))
        if r.kind == "inverted_stick":
            return InvertedStick(r.inertia, r.mgl)
        if r.kind == "planar2":
            return PlanarArm2(r.m1, r.m2, r.l1, r.l2, r.lc1, r.lc2, r.I1, r.I2, r.g)
        if r.kind == "panda":
            return UrdfRobot(str(panda_urdf_path()), PANDA_JOINTS, r.gravity, r.dynamics)
        return UrdfRobot(urdf_path(r, sc.base_dir), tuple(r.joints), r.gravity, r.dynamics)
    except ParameterError as e:
        raise _perr(file, "robot", e) from None


def ee_frame(sc) -> str | None:
    r = sc.model.robot
    return getattr(r, "ee_frame", None)


def urdf_file(sc) -> str | None:
    """URDF path of the robot (for forward kinematics), or None for closed-form robots."""
    from flexjoint.models.robots import panda_urdf_path

    r = sc.model.robot
    if r.kind == "panda":
        return str(panda_urdf_path())
    if r.kind == "urdf":
        return urdf_path(r, sc.base_dir)
    return None


def _preset(sc):
    """The preset robot named by ``robot.preset`` (drives and friction), or None."""
    r = sc.model.robot
    if getattr(r, "preset", None) is None:
        return None
    from flexjoint.models.presets import panda_fjr

    try:
        return panda_fjr(friction="letien", damping_ratio=r.damping_ratio,
                         torque_limits=r.torque_limits)
    except ParameterError as e:
        raise _perr(sc.source, "robot", e) from None


def initial_state(sc) -> tuple:
    """``(q0, theta0)`` for :func:`flexjoint.sim.simulate` (None = the default 0 / q0).

    ``theta0 = "static"`` puts every motor at the static deflection that holds the links
    at ``q0`` against gravity: ``theta0 = q0 + K^-1 g(q0)`` (from
    ``K (theta - q) = g(q)`` at rest), so the run starts without a gravity transient.
    """
    m = sc.model
    q0 = None if m.q0 is None else _vec("q0", m.q0, sc.n, sc.source)
    if m.theta0 is None:
        return q0, None
    if m.theta0 == "static":
        rb = robot(sc)
        q = np.zeros(sc.n) if q0 is None else q0
        K = np.array([dr.K for dr in rb.drives], dtype=float)
        return q0, q + np.asarray(rb.links.gravity(q), dtype=float) / K
    return q0, _vec("theta0", m.theta0, sc.n, sc.source)


def robot(sc):
    """The scenario's :class:`~flexjoint.models.FlexibleJointRobot` (cached per scenario)."""
    if "robot" in sc.derived:
        return sc.derived["robot"]
    from flexjoint.models import Drive, FlexibleJointRobot, Friction

    m, n, file = sc.model, sc.n, sc.source
    links = link_model(sc)
    preset = _preset(sc)
    if preset is not None:
        drives = list(preset.drives)
    else:
        d = m.drive
        B, K, D, tm = (_vec(f"drive.{k}", getattr(d, k), n, file)
                       for k in ("B", "K", "D", "tau_max"))
        drives = []
        for j in range(n):
            try:
                drives.append(Drive(B[j], K[j], D[j], float(tm[j])))
            except ParameterError as e:
                raise _perr(file, "drive", e) from None
    f = m.friction
    fr = []
    if preset is not None and "friction" not in m.model_fields_set:
        fr = list(preset.friction)
    elif f.kind == "letien":
        rows = f.joints if f.joints is not None else list(range(1, n + 1))
        if len(rows) != n:
            raise _err(file, "friction.joints", f"got {len(rows)} rows, expected {n} (one per joint)")
        vs = _vec("friction.v_s", f.v_s, n, file)
        for j, row in enumerate(rows):
            try:
                fj = Friction.letien(int(row), v_s=float(vs[j]), f_s_over_f_c=f.f_s_over_f_c)
                fr.append(fj.scaled(f.scale) if f.scale != 1.0 else fj)
            except ParameterError as e:
                raise _perr(file, "friction", e) from None
    else:
        keys = ("f_c", "v_s", "f_v", "f_l", "sigma0", "sigma1", "v_eps")
        vals = {k: _vec(f"friction.{k}", getattr(f, k), n, file) for k in keys}
        fs = _vec("friction.f_s", f.f_s, n, file) if f.f_s is not None else None
        for j in range(n):
            kw = {k: float(vals[k][j]) for k in keys}
            kw["f_s"] = None if fs is None else float(fs[j])
            try:
                fj = Friction(f.kind, **kw)
                fr.append(fj.scaled(f.scale) if f.scale != 1.0 else fj)
            except ParameterError as e:
                raise _perr(file, "friction", e) from None
    try:
        rb = FlexibleJointRobot(links, tuple(drives), tuple(fr))
    except ParameterError as e:
        raise _perr(file, "robot", e) from None
    sc.derived["robot"] = rb
    return rb


# ---------------------------------------------------------------------------------------
# Sensors and signals
# ---------------------------------------------------------------------------------------
def sensors(sc, variant=None):
    """(Sensors, delay) of a variant (the variant's table replaces the scenario's)."""
    from flexjoint.models import Sensors

    s = variant.sensors if variant is not None and variant.sensors is not None else sc.model.sensors
    prefix = "sensors"
    try:
        obj = Sensors(s.theta_resolution, s.q_resolution, s.theta_noise, s.q_noise,
                      s.tau_noise, s.tau_bias, s.exact_velocity)
    except ParameterError as e:
        raise _perr(sc.source, prefix, e) from None
    return obj, s.delay


_TERM_FIELDS = {
    "constant": ("value",), "step": ("amplitude",), "pulse": ("amplitude",),
    "sine": ("amplitude", "offset"), "quintic": ("y0", "y1"), "ramp": ("slope",), "table": (),
}


def _term_signal(t, j_pos: int, nj: int, file: str, where: str):
    from flexjoint.models import Constant, Pulse, Quintic, Ramp, Sine, Step, Table

    vals = {}
    for k in _TERM_FIELDS[t.kind]:
        v = getattr(t, k)
        if isinstance(v, list):
            if len(v) != nj:
                raise _err(file, f"{where}.{k}", f"got {len(v)} values, expected {nj} "
                                                 "(one per joint listed in 'joint')")
            vals[k] = float(v[j_pos])
        else:
            vals[k] = float(v)
    try:
        if t.kind == "constant":
            return Constant(vals["value"])
        if t.kind == "step":
            return Step(vals["amplitude"], t.t0)
        if t.kind == "pulse":
            return Pulse(vals["amplitude"], t.t_on, t.t_off, t.ramp)
        if t.kind == "sine":
            return Sine(vals["amplitude"], t.freq_hz, t.phase, vals["offset"], t.t0)
        if t.kind == "quintic":
            return Quintic(t.t0, t.t1, vals["y0"], vals["y1"])
        if t.kind == "ramp":
            return Ramp(vals["slope"], t.t0)
        return Table(t.t, t.y)
    except ParameterError as e:
        raise _perr(file, where, e) from None


def signals(sc, variant=None) -> dict[str, list]:
    """Per channel, one :class:`~flexjoint.models.Signal` per joint (sum of its terms)."""
    from flexjoint.models import Signal

    base = sc.model.signals
    over = variant.signals if variant is not None else None
    n, file = sc.n, sc.source
    out = {}
    for ch in S.SignalsModel.model_fields:
        use_over = over is not None and ch in over.model_fields_set
        terms = getattr(over, ch) if use_over else getattr(base, ch)
        prefix = (f"variants.{sc.variants.index(variant.name)}.signals.{ch}" if use_over
                  else f"signals.{ch}")
        per = [Signal() for _ in range(n)]
        for i, t in enumerate(terms):
            where = f"{prefix}.{i}"
            joints = list(range(n)) if t.joint == "all" else (
                [t.joint] if isinstance(t.joint, int) else list(t.joint))
            for j in joints:
                if j >= n:
                    raise _err(file, f"{where}.joint", f"got {j}, expected a joint index 0..{n - 1}")
            nj = len(joints)
            for pos, j in enumerate(joints):
                per[j] = per[j] + _term_signal(t, pos, nj, file, where)
        out[ch] = per
    return out


# ---------------------------------------------------------------------------------------
# Controllers: kind -> (spec class, converter)
# ---------------------------------------------------------------------------------------
@dataclass
class Ctx:
    """What a converter needs: the scenario, its robot, the error prefix and the rate
    inherited from an enclosing block."""

    sc: Any
    where: str
    rate_hz: float | None = None
    extra: dict = field(default_factory=dict)

    @property
    def file(self) -> str:
        return self.sc.source

    @property
    def n(self) -> int:
        return self.sc.n

    def sub(self, key: str, rate_hz: float | None = None) -> "Ctx":
        return Ctx(self.sc, f"{self.where}.{key}", rate_hz if rate_hz is not None else self.rate_hz)

    def vec(self, key: str, v) -> np.ndarray:
        return _vec(f"{self.where}.{key}", v, self.n, self.file)

    def err(self, key: str, message: str):
        return _err(self.file, f"{self.where}.{key}" if key else self.where, message)


def _cls(path: str):
    mod, _, name = path.partition(":")
    try:
        return getattr(importlib.import_module(mod), name)
    except (ImportError, AttributeError):
        return None


def _need(ctx: Ctx, path: str, kind: str):
    c = _cls(path)
    if c is None:
        raise ctx.err("kind", f"got {kind!r}, expected a controller available in this build "
                              f"({path} is not importable)")
    return c


def _scalar_or_vec(v, n):
    return float(v) if not isinstance(v, list) else tuple(float(x) for x in v)


def _conv_motor_pd(m, ctx: Ctx):
    MotorPD = _need(ctx, CONTROLLERS["motor_pd"][0], "motor_pd")
    return [MotorPD(tuple(ctx.vec("Kc", m.Kc)), tuple(ctx.vec("Kd", m.Kd)), float(m.rate_hz),
                    bool(m.track_velocity))]


def _conv_open_loop(m, ctx: Ctx):
    OpenLoop = _need(ctx, CONTROLLERS["open_loop"][0], "open_loop")
    return [OpenLoop(float(m.rate_hz))]


def _conv_gravity_pd(m, ctx: Ctx):
    G = _need(ctx, CONTROLLERS["gravity_comp_pd"][0], "gravity_comp_pd")
    rb = robot(ctx.sc)
    return [G(Kc=tuple(ctx.vec("Kc", m.Kc)), Kd=tuple(ctx.vec("Kd", m.Kd)),
              rate_hz=float(m.rate_hz), model=rb.links)]


def _single(specs, ctx: Ctx, key: str):
    if len(specs) != 1:
        raise ctx.err(key, "expected a single motor-level controller (one block)")
    return specs[0]


def _conv_reshaping(m, ctx: Ctx):
    R = _need(ctx, CONTROLLERS["inertia_reshaping"][0], "inertia_reshaping")
    inner_rate = m.rate_hz if m.rate_hz is not None else None
    inner = _single(convert(m.inner, ctx.sub("inner", inner_rate)), ctx, "inner")
    rate = float(m.rate_hz) if m.rate_hz is not None else float(inner.rate_hz)
    if inner.rate_hz != rate:
        raise ctx.err("inner.rate_hz", f"got {inner.rate_hz}, expected the reshaping's rate {rate} Hz")
    return [R(inner=inner, B_theta=_scalar_or_vec(m.B_theta, ctx.n), rate_hz=rate)]


def dob_q(m, ctx_n: int = 1):
    """Continuous Q-filter of a motor-DOB table (Kim & Chung Remarks 1-3), for plots."""
    from flexjoint.design import kim_q

    Bn = m.Bn[0] if isinstance(m.Bn, list) else m.Bn
    Dn = m.Dn[0] if isinstance(m.Dn, list) else m.Dn
    return kim_q(m.order, m.tau, Bn, Dn)


def classic_q(m):
    """Continuous Q-filter of a classic-DOB table."""
    from flexjoint.design import q_from_spec

    return q_from_spec(m.q, m.tau)


def _conv_motor_dob(m, ctx: Ctx):
    DOB = _need(ctx, CONTROLLERS["motor_dob"][0], "motor_dob")
    inner = _single(convert(m.inner, ctx.sub("inner", m.rate_hz)), ctx, "inner")
    rate = float(m.rate_hz) if m.rate_hz is not None else float(inner.rate_hz)
    if inner.rate_hz != rate:
        raise ctx.err("inner.rate_hz", f"got {inner.rate_hz}, expected the DOB's rate {rate} Hz")
    Ts = 1.0 / rate
    if m.tau <= Ts:
        raise ctx.err("tau", f"got {m.tau}, expected a time constant above the sampling "
                             f"period {Ts:g} s (Lee & Jung's lower bound)")
    kw = dict(inner=inner, Bn=_scalar_or_vec(m.Bn, ctx.n), Dn=_scalar_or_vec(m.Dn, ctx.n),
              order=m.order, tau=float(m.tau), feedback=m.feedback)
    return [_call(DOB, kw, {"method": m.method, "passivity_epsilon": m.passivity_epsilon}, ctx)]


def _conv_classic_dob(m, ctx: Ctx):
    DOB = _need(ctx, CONTROLLERS["classic_dob"][0], "classic_dob")
    import control

    outer = _single(convert(m.outer, ctx.sub("outer", m.rate_hz)), ctx, "outer")
    rate = float(m.rate_hz) if m.rate_hz is not None else float(outer.rate_hz)
    if outer.rate_hz != rate:
        raise ctx.err("outer.rate_hz", f"got {outer.rate_hz}, expected the DOB's rate {rate} Hz")
    if 1.0 / rate >= m.tau:
        raise ctx.err("tau", f"got {m.tau}, expected a time constant above the sampling "
                             f"period {1.0 / rate:g} s (Lee & Jung's lower bound)")
    Pn = control.tf(list(m.Pn_num), list(m.Pn_den))
    return [_call(DOB, dict(outer=outer, Pn=Pn, Q=classic_q(m), rate_hz=rate, output=m.output),
                  {"method": m.method}, ctx)]


def _call(cls, kw: dict, optional: dict, ctx: Ctx):
    """Instantiate a spec, passing ``optional`` keywords only if the class takes them."""
    import inspect

    try:
        params = inspect.signature(cls).parameters
    except (TypeError, ValueError):
        params = {}
    for k, v in optional.items():
        if k in params:
            kw[k] = v
    try:
        return cls(**kw)
    except ParameterError as e:
        raise _perr(ctx.file, ctx.where, e) from None


def _conv_letien(m, ctx: Ctx):
    fn = _need(ctx, CONTROLLERS["letien"][0], "letien")
    if m.inner_rate_hz < m.outer_rate_hz:
        raise ctx.err("inner_rate_hz", f"got {m.inner_rate_hz}, expected an inner-loop rate >= "
                                       f"the outer-loop rate {m.outer_rate_hz} Hz")
    ratio = m.inner_rate_hz / m.outer_rate_hz
    if abs(ratio - round(ratio)) > 1e-9:
        raise ctx.err("outer_rate_hz", f"got {m.outer_rate_hz}, expected a rate dividing the "
                                       f"inner-loop rate {m.inner_rate_hz} Hz")
    rb = robot(ctx.sc)
    kw: dict[str, Any] = dict(
        inner_rate_hz=float(m.inner_rate_hz), outer_rate_hz=float(m.outer_rate_hz),
        friction_compensation=bool(m.friction_compensation),
        observer_bandwidth_hz=float(m.observer_bandwidth_hz),
        Kq="auto" if m.Kq == "auto" else ctx.vec("Kq", m.Kq), Kq_margin=float(m.Kq_margin),
        Lambda=ctx.vec("Lambda", m.Lambda),
        diff_cutoff_hz=float(m.diff_cutoff_hz), checked=bool(m.checked))
    if m.poles is not None:
        kw["poles"] = m.poles.model_dump()
    if m.lugre_scale_params is not None and "lugre_scale" not in m.model_fields_set:
        raise ctx.err("lugre_scale_params", "expected 'lugre_scale' as well (the factor applied "
                                            "to these parameters)")
    if m.lugre_scale != 1.0:
        kw["friction_model"] = tuple(_scaled(f, m.lugre_scale, m.lugre_scale_params)
                                     for f in rb.friction)
    try:
        return list(fn(m.number, rb, **kw))
    except ParameterError as e:
        raise _perr(ctx.file, ctx.where, e) from None


def _scaled(f, factor: float, params):
    """Friction ``f`` with ``params`` (None = every level, :meth:`Friction.scaled`)
    multiplied by ``factor``: a coarse model for the LuGre compensation."""
    if params is None:
        return f.scaled(factor)
    from dataclasses import replace

    return replace(f, **{p: getattr(f, p) * factor for p in params})


CONTROLLERS: dict[str, tuple[str, Callable]] = {
    "motor_pd": ("flexjoint.sim.blocks:MotorPD", _conv_motor_pd),
    "open_loop": ("flexjoint.sim.blocks:OpenLoop", _conv_open_loop),
    "gravity_comp_pd": ("flexjoint.sim.controllers.motor:GravityCompPD", _conv_gravity_pd),
    "inertia_reshaping": ("flexjoint.sim.controllers.motor:InertiaReshaping", _conv_reshaping),
    "motor_dob": ("flexjoint.sim.controllers.dob:MotorDOB", _conv_motor_dob),
    "classic_dob": ("flexjoint.sim.controllers.dob:ClassicDOB", _conv_classic_dob),
    "letien": ("flexjoint.sim.controllers.cascade:letien_controller", _conv_letien),
}
"""TOML controller ``kind`` -> (spec class or factory ``module:name``, converter)."""


def convert(m, ctx: Ctx) -> list:
    """Block specs of one controller table."""
    entry = CONTROLLERS.get(m.kind)
    if entry is None:  # the schema admits the kind but no converter is registered
        raise ctx.err("kind", f"got {m.kind!r}, expected one of {', '.join(CONTROLLERS)}")
    try:
        return entry[1](m, ctx)
    except ParameterError as e:
        raise _perr(ctx.file, ctx.where, e) from None


def controllers(sc, variant) -> list:
    """Block specs of a variant, outer loop first (cached per scenario)."""
    cache = sc.derived.setdefault("controllers", {})
    if variant.name in cache:
        return cache[variant.name]
    vi = sc.variants.index(variant.name)
    specs = []
    for i, c in enumerate(variant.controllers):
        specs.extend(convert(c, Ctx(sc, f"variants.{vi}.controllers.{i}")))
    cache[variant.name] = specs
    return specs


# ---------------------------------------------------------------------------------------
# Whole-scenario consistency checks (after the schema)
# ---------------------------------------------------------------------------------------
def _rate_ok(rate: float, h: float) -> bool:
    k = 1.0 / (rate * h)
    return round(k) >= 1 and abs(k - round(k)) <= 1e-6 * max(1.0, k)


def check(sc) -> None:
    """Cross-field checks: lengths per joint, rates vs the physics step, windows vs the
    duration, names referenced by metrics, claims and plots; then build everything once."""
    m, file, n = sc.model, sc.source, sc.n
    if m.h >= m.duration:
        raise _err(file, "h", f"got {m.h}, expected a physics step below the duration {m.duration} s")
    r = m.robot
    if getattr(r, "preset", None) is None:
        if m.drive is None:
            raise _err(file, "drive", "missing, expected a [drive] table (required unless "
                                      "robot.preset supplies the drives)")
        for key in ("damping_ratio", "torque_limits"):
            if key in r.model_fields_set:
                raise _err(file, f"robot.{key}", f"got {getattr(r, key)!r}, expected it only "
                                                 "with robot.preset")
    elif m.drive is not None:
        raise _err(file, "drive", f"got a [drive] table, expected none with robot.preset = "
                                  f"{r.preset!r} (the preset supplies the drives)")
    for key in ("q0", "theta0"):
        v = getattr(m, key)
        if v is not None and not (key == "theta0" and v == "static"):
            _vec(key, v, n, file)
    names = [v.name for v in m.variants]
    for i, v in enumerate(names):
        if names.index(v) != i:
            raise _err(file, f"variants.{i}.name", f"got {v!r}, expected a name not used by another variant")
    rb = robot(sc)
    initial_state(sc)
    logged = {}
    for vi, var in enumerate(m.variants):
        signals(sc, var)
        sensors(sc, var)
        _check_rates(var, vi, m.h, file)
        specs = controllers(sc, var)
        for s in specs:
            if not _rate_ok(float(s.rate_hz), m.h):
                raise _err(file, f"variants.{vi}.controllers",
                           f"got a block at {s.rate_hz} Hz, expected rates whose period is an "
                           f"integer multiple of h = {m.h:g} s")
        logged[var.name] = _logged_names(sc, vi, specs, rb)
    sc.derived["logged"] = logged
    metric_names = set()
    for i, mt in enumerate(m.metrics):
        for vn in mt.variants or []:
            if vn not in names:
                raise _err(file, f"metrics.{i}.variants", f"got {vn!r}, expected one of {names}")
        if mt.window is not None and mt.window[1] > m.duration + 1e-12:
            raise _err(file, f"metrics.{i}.window", f"got {list(mt.window)}, expected a window "
                                                     f"inside the duration {m.duration} s")
        if mt.joint != "all":
            for j in ([mt.joint] if isinstance(mt.joint, int) else mt.joint):
                if j >= n:
                    raise _err(file, f"metrics.{i}.joint", f"got {j}, expected a joint index 0..{n - 1}")
        if mt.kind.startswith("cartesian") and urdf_file(sc) is None:
            raise _err(file, f"metrics.{i}.kind", f"got {mt.kind!r}, expected a robot with a URDF "
                                                   "(forward kinematics) for Cartesian metrics")
        if mt.kind.startswith("cartesian"):
            from flexjoint.scenarios.metrics import end_effector

            try:
                end_effector(sc)
            except ParameterError as e:
                raise _perr(file, "", e) from None
        elif mt.kind != "diverged":
            from flexjoint.scenarios.metrics import default_series

            keys = [("series", default_series(mt))] + (
                [("load", mt.load)] if mt.kind == "stiffness" else [])
            for key, expr in keys:
                _check_metric_series(sc, f"metrics.{i}.{key}", expr,
                                     mt.variants or names, logged)
        for vn in mt.variants or names:
            full = f"{vn}.{mt.name}"
            if full in metric_names:
                raise _err(file, f"metrics.{i}.name", f"got {mt.name!r}, expected a metric name "
                                                       "not used twice")
            metric_names.add(full)
    for i, c in enumerate(m.claims):
        if c.metric not in metric_names:
            raise _err(file, f"claims.{i}.metric", f"got {c.metric!r}, expected a metric "
                                                    f"'<variant>.<name>' defined in [[metrics]]")
        if c.ref is not None and c.ref not in metric_names:
            raise _err(file, f"claims.{i}.ref", f"got {c.ref!r}, expected a metric defined in [[metrics]]")
        if c.op in ("<", "<=", ">", ">=") and (c.value is None) == (c.ref is None):
            raise _err(file, f"claims.{i}.value", "expected exactly one of 'value' or 'ref'")
        if c.op == "within" and (c.value is None and c.ref is None
                                 or (c.rel_tol is None and c.abs_tol is None)):
            raise _err(file, f"claims.{i}.rel_tol", "expected 'value' (or 'ref') and 'rel_tol' or "
                                                    "'abs_tol' for op = \"within\"")
        if c.op == "between" and (c.lo is None or c.hi is None or not c.lo < c.hi):
            raise _err(file, f"claims.{i}.lo", "expected 'lo' < 'hi' for op = \"between\"")
    for i, p in enumerate(m.plots):
        for vn in p.variants or []:
            if vn not in names:
                raise _err(file, f"plots.{i}.variants", f"got {vn!r}, expected one of {names}")
        from flexjoint.scenarios.metrics import check_series

        for s in p.series:
            try:
                check_series(s)
            except ValueError as e:
                raise _err(file, f"plots.{i}.series", str(e)) from None


def _logged_names(sc, vi: int, specs, rb) -> tuple[str, ...]:
    """Full names ``<block>.<kind>.<signal>`` of the block signals a variant logs (as the
    simulator names them), from the native blocks."""
    out = []
    for b, s in enumerate(specs):
        try:
            blk = s.build(rb)
        except ParameterError as e:
            raise _perr(sc.source, f"variants.{vi}.controllers", e) from None
        out.extend(f"{b}.{blk.kind}.{x}" for x in blk.log_names())
    return tuple(out)


def series_names(expr: str) -> list[str]:
    """The one or two names of a series expression ``name`` / ``name -/+ name``."""
    from flexjoint.scenarios.metrics import _EXPR, check_series

    mt = _EXPR.match(expr) if isinstance(expr, str) else None
    if mt is None:
        check_series(expr)
    return [g for g in (mt.group(1), mt.group(3)) if g]


def known_series(name: str, logged_names) -> bool:
    """Is ``name`` a result series, or a full name or suffix of a logged block signal?"""
    from flexjoint.sim.result import SERIES

    return name in SERIES or any(k == name or k.endswith("." + name) for k in logged_names)


def _check_metric_series(sc, where: str, expr, variants, logged: dict) -> None:
    """A metric's series must parse and name a result series or a signal logged by at
    least one of its variants (variants without it get NaN)."""
    file = sc.source
    try:
        parts = series_names(expr)
    except ValueError as e:
        raise _err(file, where, str(e)) from None
    pool = [k for v in variants for k in logged.get(v, ())]
    for nm in parts:
        if not known_series(nm, pool):
            from flexjoint.sim.result import SERIES

            sig = sorted({k.split(".")[-1] for k in pool})
            raise _err(file, where, f"got {expr!r}: unknown name {nm!r}, expected a series "
                                    f"from {list(SERIES)} or a logged block signal "
                                    f"{sig} (or 'a - b')")


def _check_rates(var, vi: int, h: float, file: str) -> None:
    for ci, c in enumerate(var.controllers):
        for key, rate in _rates(c):
            if not _rate_ok(rate, h):
                k = 1.0 / (rate * h)
                raise _err(file, f"variants.{vi}.controllers.{ci}.{key}",
                           f"got {rate:g}, expected a rate whose period is an integer multiple "
                           f"of h = {h:g} s (e.g. {1.0 / (h * max(1, round(k))):g} Hz)")


def _rates(c, prefix: str = ""):
    for key in ("rate_hz", "inner_rate_hz", "outer_rate_hz"):
        v = getattr(c, key, None)
        if v is not None:
            yield prefix + key, float(v)
    for key in ("inner", "outer"):
        sub = getattr(c, key, None)
        if sub is not None and hasattr(sub, "kind"):
            yield from _rates(sub, prefix + key + ".")
