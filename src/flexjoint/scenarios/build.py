"""Turn a validated scenario model into flexjoint objects: robot, signals, sensors and
controller block specs.

A controller table is the keyword arguments of a block description of
:mod:`flexjoint.sim` (its ``kind`` names the class, see
:func:`flexjoint.sim.blocks.from_table`): the descriptions own the keys and their rules.
"""

from __future__ import annotations

import dataclasses
import os
from typing import Any

import numpy as np

from flexjoint.errors import ParameterError
from flexjoint.models import (
    Constant,
    Drive,
    FlexibleJointRobot,
    Friction,
    InertiaLinks,
    InvertedStick,
    PlanarArm2,
    Pulse,
    Quintic,
    Ramp,
    Sensors,
    Signal,
    Sine,
    Step,
    Table,
    UrdfRobot,
)
from flexjoint.models.presets import panda_fjr
from flexjoint.models.robots import PANDA_JOINTS, panda_urdf_path
from flexjoint.scenarios import schema as S
from flexjoint.scenarios.errors import ScenarioError, from_parameter_error
from flexjoint.scenarios.kinematics import urdf_path
from flexjoint.sim.blocks import NATIVE_OPT_IN, compiled_in, from_table, with_native
from flexjoint.sim.experiment import Experiment
from flexjoint.sim.simulate import expand_controllers

__all__ = [
    "robot",
    "link_model",
    "initial_state",
    "signals",
    "sensors",
    "controllers",
    "controller_specs",
    "run_controllers",
    "robot_dof",
    "per_joint",
]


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
        raise ScenarioError(
            file,
            "robot.urdf",
            f"got {r.urdf!r}, expected an existing URDF file (relative to {base_dir})",
        )
    return len(r.joints)


def per_joint(name: str, v, n: int, file: str) -> np.ndarray:
    """A scenario value given as one number or one per joint, as n floats."""
    if isinstance(v, list):
        if len(v) != n:
            raise ScenarioError(
                file, name, f"got {len(v)} values, expected {n} (one per joint) or a single number"
            )
        return np.asarray(v, dtype=float)
    return np.full(n, float(v))


def of_table(model: type, table: Any) -> Any:
    """The frozen ``model`` of its table (:func:`flexjoint.scenarios.schema.declared`)."""
    return model(**{f.name: getattr(table, f.name) for f in dataclasses.fields(model)})


def link_model(sc):
    """The scenario's :class:`~flexjoint.models.LinkModel`."""
    r, file = sc.model.robot, sc.source
    try:
        if r.kind == "inertia":
            return InertiaLinks(tuple(per_joint("robot.J", r.J, sc.n, file)))
        if r.kind == "inverted_stick":
            return of_table(InvertedStick, r)
        if r.kind == "planar2":
            return of_table(PlanarArm2, r)
        if r.kind == "panda":
            return UrdfRobot(str(panda_urdf_path()), PANDA_JOINTS, r.gravity, r.dynamics)
        return UrdfRobot(urdf_path(r, sc.base_dir), tuple(r.joints), r.gravity, r.dynamics)
    except ParameterError as e:
        raise from_parameter_error(file, "robot", e) from None


def _preset(sc):
    """The preset robot named by ``robot.preset`` (drives and friction), or None."""
    r = sc.model.robot
    if getattr(r, "preset", None) is None:
        return None
    try:
        return panda_fjr(
            friction="letien", damping_ratio=r.damping_ratio, torque_limits=r.torque_limits
        )
    except ParameterError as e:
        raise from_parameter_error(sc.source, "robot", e) from None


def initial_state(sc) -> tuple:
    """``(q0, theta0)`` for :func:`flexjoint.sim.simulate` (None = the default 0 / q0).

    ``theta0 = "static"`` puts every motor at the static deflection that holds the links
    at ``q0`` against gravity: ``theta0 = q0 + K^-1 g(q0)`` (from
    ``K (theta - q) = g(q)`` at rest), so the run starts without a gravity transient.
    """
    m = sc.model
    q0 = None if m.q0 is None else per_joint("q0", m.q0, sc.n, sc.source)
    if m.theta0 is None:
        return q0, None
    if m.theta0 == "static":
        rb = robot(sc)
        q = np.zeros(sc.n) if q0 is None else q0
        K = np.array([dr.K for dr in rb.drives], dtype=float)
        return q0, q + np.asarray(rb.links.gravity(q), dtype=float) / K
    return q0, per_joint("theta0", m.theta0, sc.n, sc.source)


def robot(sc):
    """The scenario's :class:`~flexjoint.models.FlexibleJointRobot` (cached per scenario)."""
    if "robot" in sc.derived:
        return sc.derived["robot"]
    m, n, file = sc.model, sc.n, sc.source
    links = link_model(sc)
    preset = _preset(sc)
    if preset is not None:
        drives = list(preset.drives)
    else:
        d = m.drive
        B, K, D, tm = (
            per_joint(f"drive.{k}", getattr(d, k), n, file) for k in ("B", "K", "D", "tau_max")
        )
        drives = []
        for j in range(n):
            try:
                drives.append(Drive(B[j], K[j], D[j], float(tm[j])))
            except ParameterError as e:
                raise from_parameter_error(file, "drive", e) from None
    f = m.friction
    fr = []
    if preset is not None and "friction" not in m.model_fields_set:
        fr = list(preset.friction)
    elif f.kind == "letien":
        rows = f.joints if f.joints is not None else list(range(1, n + 1))
        if len(rows) != n:
            raise ScenarioError(
                file, "friction.joints", f"got {len(rows)} rows, expected {n} (one per joint)"
            )
        vs = per_joint("friction.v_s", f.v_s, n, file)
        for j, row in enumerate(rows):
            try:
                fj = Friction.letien(int(row), v_s=float(vs[j]), f_s_over_f_c=f.f_s_over_f_c)
                fr.append(fj.scaled(f.scale) if f.scale != 1.0 else fj)
            except ParameterError as e:
                raise from_parameter_error(file, "friction", e) from None
    else:
        keys = ("f_c", "v_s", "f_v", "f_l", "sigma0", "sigma1", "v_eps")
        vals = {k: per_joint(f"friction.{k}", getattr(f, k), n, file) for k in keys}
        fs = per_joint("friction.f_s", f.f_s, n, file) if f.f_s is not None else None
        for j in range(n):
            kw = {k: float(vals[k][j]) for k in keys}
            f_s = None if fs is None else float(fs[j])
            try:
                fj = Friction(f.kind, **kw, f_s=f_s)
                fr.append(fj.scaled(f.scale) if f.scale != 1.0 else fj)
            except ParameterError as e:
                raise from_parameter_error(file, "friction", e) from None
    try:
        rb = FlexibleJointRobot(links, tuple(drives), tuple(fr))
    except ParameterError as e:
        raise from_parameter_error(file, "robot", e) from None
    sc.derived["robot"] = rb
    return rb


# ---------------------------------------------------------------------------------------
# Sensors and signals
# ---------------------------------------------------------------------------------------
def sensors(sc, variant=None):
    """(Sensors, delay) of a variant (the variant's table replaces the scenario's)."""
    s = variant.sensors if variant is not None and variant.sensors is not None else sc.model.sensors
    prefix = "sensors"
    try:
        obj = of_table(Sensors, s)
    except ParameterError as e:
        raise from_parameter_error(sc.source, prefix, e) from None
    return obj, s.delay


#: the model of each kind of term: the class of that name (``"step"``: Step, ...)
_TERMS = {cls.__name__.lower(): cls for cls in (Constant, Step, Pulse, Sine, Quintic, Ramp, Table)}


def _term_signal(t, j_pos: int, nj: int, file: str, where: str):
    """The term ``t`` for the joint at position ``j_pos`` of the ``nj`` it names: a
    per-joint field (:func:`flexjoint.scenarios.schema.per_joint_fields`) takes that
    joint's value; the others are the model's keywords as they stand (a constant's
    ``value`` is its ``value_``)."""
    per_joint = S.per_joint_fields(type(t))
    kw = {}
    for k in type(t).model_fields:
        if k in ("kind", "joint"):
            continue
        v = getattr(t, k)
        if k in per_joint:
            if isinstance(v, list):
                if len(v) != nj:
                    raise ScenarioError(
                        file,
                        f"{where}.{k}",
                        f"got {len(v)} values, expected {nj} (one per joint listed in 'joint')",
                    )
                v = v[j_pos]
            v = float(v)
        kw["value_" if k == "value" else k] = v
    try:
        return _TERMS[t.kind](**kw)
    except ParameterError as e:
        raise from_parameter_error(file, where, e) from None


def signals(sc, variant=None) -> dict[str, list]:
    """Per channel, one :class:`~flexjoint.models.Signal` per joint (sum of its terms)."""
    base = sc.model.signals
    over = variant.signals if variant is not None else None
    n, file = sc.n, sc.source
    out = {}
    for ch in S.SignalsModel.model_fields:
        use_over = over is not None and ch in over.model_fields_set
        terms = getattr(over, ch) if use_over else getattr(base, ch)
        prefix = (
            f"variants.{sc.variants.index(variant.name)}.signals.{ch}"
            if use_over
            else f"signals.{ch}"
        )
        per = [Signal() for _ in range(n)]
        for i, t in enumerate(terms):
            where = f"{prefix}.{i}"
            joints = (
                list(range(n))
                if t.joint == "all"
                else ([t.joint] if isinstance(t.joint, int) else list(t.joint))
            )
            for j in joints:
                if j >= n:
                    raise ScenarioError(
                        file, f"{where}.joint", f"got {j}, expected a joint index 0..{n - 1}"
                    )
            nj = len(joints)
            for pos, j in enumerate(joints):
                per[j] = per[j] + _term_signal(t, pos, nj, file, where)
        out[ch] = per
    return out


def experiment(sc, variant) -> Experiment:
    """The set-up of one variant's run, everything but the robot and its controllers:
    duration, step, integrator, signals, sensors and delay, initial state, seed, logging
    and the divergence bound (a divergence is reported in the result, not raised).
    Cached per scenario."""
    cache = sc.derived.setdefault("experiment", {})
    if variant.name in cache:
        return cache[variant.name]
    m = sc.model
    sig = signals(sc, variant)
    sens, delay = sensors(sc, variant)
    q0, theta0 = initial_state(sc)
    exp = Experiment(
        duration=m.duration,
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
        seed=variant.seed if variant.seed is not None else m.seed,
        state_bound=m.state_bound,
        raise_on_divergence=False,
    )
    cache[variant.name] = exp
    return exp


# ---------------------------------------------------------------------------------------
# Controllers: each table is a block description's keyword arguments (from_table)
# ---------------------------------------------------------------------------------------
def controller_specs(sc, variant) -> list:
    """The controller descriptions of a variant as written (one per table, a factory
    such as ``letien`` unexpanded), cached per scenario."""
    cache = sc.derived.setdefault("controller_specs", {})
    if variant.name in cache:
        return cache[variant.name]
    vi = sc.variants.index(variant.name)
    out = []
    for i, table in enumerate(variant.controllers):
        where = f"variants.{vi}.controllers.{i}"
        try:
            out.append(from_table(_file_paths(table, sc.base_dir), where))
        except ParameterError as e:
            raise from_parameter_error(sc.source, where, e, keep_path=True) from None
    cache[variant.name] = out
    return out


def _file_paths(table, base_dir: str):
    """A controller table with the file paths it names (a ``compiled`` controller's
    ``library``) taken relative to the scenario file, as ``robot.urdf`` is."""
    if not isinstance(table, dict):
        return table
    out = {k: _file_paths(v, base_dir) if isinstance(v, dict) else v for k, v in table.items()}
    lib = out.get("library")
    if out.get("kind") == "compiled" and isinstance(lib, str) and not os.path.isabs(lib):
        out["library"] = os.path.join(base_dir, lib)
    return out


def controllers(sc, variant) -> list:
    """Block descriptions of a variant, outer loop first (cached per scenario)."""
    cache = sc.derived.setdefault("controllers", {})
    if variant.name in cache:
        return cache[variant.name]
    vi = sc.variants.index(variant.name)
    rb = robot(sc)
    specs = []
    for i, c in enumerate(controller_specs(sc, variant)):
        try:
            specs.extend(expand_controllers(c, rb))
        except ParameterError as e:
            raise from_parameter_error(sc.source, f"variants.{vi}.controllers.{i}", e) from None
    cache[variant.name] = specs
    return specs


def run_controllers(sc, variant, allow_native: bool = False) -> list:
    """The block descriptions to run a variant with: :func:`controllers`, its compiled
    controllers opted in and their libraries loaded (``allow_native``; each library runs
    native code), or refused by the first one without it (cached per scenario)."""
    specs = controller_specs(sc, variant)
    vi = sc.variants.index(variant.name)
    found = [(i, p, c) for i, s in enumerate(specs) for p, c in compiled_in(s)]
    if not found:
        return controllers(sc, variant)
    if not allow_native:
        i, p, c = found[0]
        raise ScenarioError(
            sc.source,
            f"variants.{vi}.controllers.{i}{p}.library",
            f"got {c.library!r}, expected {NATIVE_OPT_IN}",
        )
    cache = sc.derived.setdefault("run_controllers", {})
    if variant.name in cache:
        return cache[variant.name]
    rb = robot(sc)
    out = []
    for i, s in enumerate(specs):
        where = f"variants.{vi}.controllers.{i}"
        try:
            s = with_native(s)
        except ParameterError as e:
            # a compiled controller's error (its library's functions, its own rate)
            paths = [p for j, p, _ in found if j == i]
            raise from_parameter_error(sc.source, where + paths[0], e) from None
        try:
            out.extend(expand_controllers(s, rb))
        except ParameterError as e:
            raise from_parameter_error(sc.source, where, e) from None
    cache[variant.name] = out
    return out
