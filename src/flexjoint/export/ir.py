"""What a controller block computes, as numbers: the tree of block descriptions the C
generator (:mod:`flexjoint.export.c`) walks.

Each node mirrors one native block of the core (``cpp/src/motor_controllers.cpp``,
``dob.cpp``, ``cascade.cpp``, ``friction_compensation.cpp``) and holds exactly the values
that block receives.  The disturbance observers lower themselves (``MotorDOB.lower``,
``ClassicDOB.lower``: the numbers their ``build`` hands to the core), and the values the
core derives at ``configure`` (the motor DOB's exact-ZOH coefficients) come from the
core's kernel (``_core.motor_dob_kernel``).  Every exportable block lowers itself
(``spec.lower(robot)``); what stays here is the tree, the refusals (blocks without
native arithmetic, URDF gravity), the closed-form gravity model and the friction
compensation (``_friction``, the numbers of ``LuGreCompensation.build`` and
``FrictionObserver.build``).  A kind with a template entry
(``templates/kinds/<kind>.c.j2``) whose ``lower(robot)`` is a plain
:class:`flexjoint.sim.blocks.Lowered` becomes a node without code here (``_plain``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from flexjoint.errors import ParameterError
from flexjoint.sim.blocks import (
    BlockSpec,
    Lowered,
    OpenLoop,
    PythonController,
    compiled_in,
)
from flexjoint.sim.controllers import (
    CascadeInner,
    CascadeOuter,
    ClassicDOB,
    FrictionObserver,
    GravityCompPD,
    LuGreCompensation,
    MotorDOB,
    MotorPID,
)
from flexjoint.sim.controllers.dob import SS

__all__ = ["SS", "Node", "lower", "split_outer", "EXPORTABLE_KINDS"]

#: the block kinds the generator covers
EXPORTABLE_KINDS = (
    "motor_pd",
    "gravity_comp_pd",
    "inertia_reshaping",
    "motor_dob",
    "classic_dob",
    "motor_pid",
    "cascade_inner",
    "state_feedback",
)


@dataclass
class Node:
    """One block: its ``kind``, its description's ``name``, per-joint parameter vectors
    (``params``, in the block's units), scalar options (``opts``), filters per joint,
    the wrapped block (``inner``) and the friction compensation (``friction``)."""

    kind: str
    name: str
    params: dict = field(default_factory=dict)
    opts: dict = field(default_factory=dict)
    filters: dict = field(default_factory=dict)  # name -> [SS per joint]
    inner: Node | None = None
    friction: Node | None = None
    doc: dict = field(default_factory=dict)  # design facts for the comment header


def _refuse(spec: Any, why: str) -> ParameterError:
    name = getattr(spec, "name", type(spec).__name__)
    return ParameterError(name, f"a {getattr(spec, 'kind', '') or type(spec).__name__} block", why)


def split_outer(blocks: Sequence[BlockSpec], robot) -> tuple:
    """``(outer, block)``: the one block to generate and the cascade outer loop before it
    (or None).  The outer computed-torque loop needs the robot's M, C, g, so it is never
    generated; its set-point reaches the generated inner loop through the input struct."""
    blocks = list(blocks)
    outer = None
    if blocks and isinstance(blocks[0], CascadeOuter):
        outer = blocks[0]
        blocks = blocks[1:]
        if not blocks:
            raise ParameterError(
                outer.name,
                "the outer computed-torque loop alone",
                "an inner loop to generate: the outer loop needs the robot's M, C and g "
                "and is not generated (export its inner block; the header's "
                "<prefix>_motor_setpoint() takes tau_d from your dynamics code)",
            )
    if len(blocks) != 1:
        kinds = ", ".join(getattr(b, "kind", type(b).__name__) for b in blocks) or "none"
        raise ParameterError(
            "controllers",
            f"{len(blocks)} blocks ({kinds})",
            "one controller block (wrappers count as one), optionally after a cascade_outer",
        )
    for _, c in compiled_in(blocks[0]):  # before its rate is read: unknown until loaded
        raise _refuse(
            c,
            "one of the block kinds flexjoint generates C for (a compiled controller is C "
            "already; its library is not loaded)",
        )
    return outer, blocks[0]


def lower(spec: BlockSpec, robot, Ts: float, outer: BlockSpec | None = None) -> Node:
    """The :class:`Node` tree of the block description ``spec`` built for ``robot`` at the
    period ``Ts`` [s]; ``outer``: the cascade outer loop before it (set-point source).
    Raises :class:`ParameterError` naming the block for what cannot be generated."""
    if isinstance(spec, PythonController):
        raise _refuse(
            spec,
            "a block with native arithmetic: a Python callback "
            "(PythonController) cannot be generated as C",
        )
    if isinstance(spec, CascadeOuter):
        raise _refuse(
            spec,
            "an inner loop: the outer computed-torque loop needs the "
            "robot's M, C and g and is not generated",
        )
    if isinstance(spec, OpenLoop):
        raise _refuse(
            spec,
            "a feedback controller: open_loop has no arithmetic (the "
            "motor torque is the feed-forward signal)",
        )
    nm = spec.name
    if isinstance(spec, MotorDOB):
        return _motor_dob(spec, robot, Ts, outer)
    if isinstance(spec, ClassicDOB):
        low = spec.lower(robot)
        node = Node("classic_dob", nm, opts={"link": low.link})
        node.filters["pnq"] = list(low.pnq)  # SS, or rows of sections ("sos")
        node.filters["q"] = list(low.q)
        if low.realization == "sos":
            node.opts["realization"] = "sos"
            node.params["Dq"] = tuple(float(np.prod([row[0] for row in f])) for f in low.q)
        else:
            node.params["Dq"] = tuple(f.D for f in low.q)
        pq, qz = spec.filters
        node.doc = {
            "method": spec.method,
            "output": spec.output,
            "Q": _tf_text(spec.q_filter) if spec.q_filter is not None else None,
            "pn_inv_q_z": _tf_text(pq),
            "q_z": _tf_text(qz),
        }
        node.inner = lower(_given(spec.outer, spec, "outer"), robot, Ts, outer)
        return node
    if isinstance(spec, GravityCompPD):
        return _gravity_pd(spec, robot)
    if isinstance(spec, MotorPID):
        pid = spec.lower(robot)
        node = Node(
            "motor_pid", nm, params=dict(pid.params), opts={**pid.opts, "extrapolate": True}
        )
        node.friction = _friction(spec.friction, robot, spec.rate_hz, nm)
        return node
    if isinstance(spec, CascadeInner):  # also StateFeedback
        inner = spec.lower(robot)
        node = Node(
            "cascade_inner" if inner.opts["tracking"] else "state_feedback",
            nm,
            params=dict(inner.params),
            opts=dict(inner.opts),
        )
        node.friction = _friction(spec.friction, robot, spec.rate_hz, nm)
        return node
    lower_spec = getattr(spec, "lower", None)
    if _has_entry(getattr(spec, "kind", "")) and callable(lower_spec):
        low = lower_spec(robot)
        if isinstance(low, Lowered):
            return _plain(spec, low, robot, Ts, outer)
    raise _refuse(
        spec, "one of the block kinds flexjoint generates C for: " + ", ".join(EXPORTABLE_KINDS)
    )


def _has_entry(kind: str) -> bool:
    """Whether the kind has a template entry (``templates/kinds/<kind>.c.j2``)."""
    return bool(kind) and (Path(__file__).parent / "templates" / "kinds" / f"{kind}.c.j2").is_file()


def _plain(spec: BlockSpec, low: Lowered, robot, Ts: float, outer) -> Node:
    """The node of a block whose ``lower(robot)`` is all its template entry reads (the
    kernel's parameters per joint and its options: ``motor_pd``, ``inertia_reshaping``,
    and a new kind added as docs/controllers.md describes); a wrapper's wrapped block (its
    nested field) becomes the node's ``inner``."""
    node = Node(spec.kind, spec.name, params=dict(low.params), opts=dict(low.opts))
    for name in getattr(spec, "nested_fields", ()):
        node.inner = lower(_given(getattr(spec, name), spec, name), robot, Ts, outer)
    return node


def _given(inner: BlockSpec | None, spec: Any, field_name: str) -> BlockSpec:
    """The wrapped block of a wrapper (its constructor already refused None)."""
    if inner is None:
        raise ParameterError(f"{spec.name}.{field_name}", None, "a wrapped block")
    return inner


def _tf_text(sys: Any) -> str:
    from flexjoint.design._poly import tf_repr

    return str(tf_repr(sys))


def _gravity_pd(spec: GravityCompPD, robot) -> Node:
    from flexjoint.models import InertiaLinks, InvertedStick, PlanarArm2

    nm = spec.name
    low = spec.lower(robot)
    model = low.opts["model"]
    if isinstance(model, InertiaLinks):
        grav: dict = {"kind": "none"}
    elif isinstance(model, InvertedStick):
        grav = {"kind": "inverted_stick", "mgl": float(model.mgl)}
    elif isinstance(model, PlanarArm2):
        grav = {
            "kind": "planar2",
            **{k: float(getattr(model, k)) for k in ("m1", "m2", "l1", "lc1", "lc2", "g")},
        }
    else:
        raise ParameterError(
            f"{nm}.model",
            type(model).__name__,
            "closed-form links (InertiaLinks, InvertedStick, PlanarArm2): "
            "the gravity g(q) of a URDF robot is not generated",
        )
    return Node("gravity_comp_pd", nm, params=dict(low.params), opts={"gravity": grav})


def _motor_dob(spec: MotorDOB, robot, Ts: float, outer) -> Node:
    """The kernel parameters of ``spec.lower(robot)``, with the nominal model's exact-ZOH
    coefficients at ``Ts`` as the core's kernel computes them
    (``fj_motor_dob_configure``)."""
    from flexjoint import _core

    low = spec.lower(robot)
    node = Node("motor_dob", spec.name, opts={"estimated": low.estimated})
    node.filters["C0"] = list(low.C0)
    k = [
        _core.motor_dob_kernel(b, d, c, e, Ts)
        for b, d, c, e in zip(low.Bn, low.Dn, low.c1, low.eps)
    ]
    node.params = {
        "Bn": low.Bn,
        "Dn": low.Dn,
        **{
            key: tuple(float(x[key]) for x in k) for key in ("c1", "eps", "phi", "psi", "gw", "gth")
        },
    }
    custom = "c" if spec.c is not None else ("q" if spec.q is not None else None)
    node.doc = {
        "order": None if custom else spec.order,
        "tau": None if custom else spec.tau,
        "design": custom or "order",
        "method": spec.method,
        "feedback": spec.feedback,
        "C0_z": list(low.C0_z),
    }
    node.inner = lower(_given(spec.inner, spec, "inner"), robot, Ts, outer)
    return node


def _friction(spec: Any, robot, rate_hz: float, owner: str) -> Node | None:
    """The friction compensation of a motor-level block, as it lowers itself."""
    if spec is None:
        return None
    if isinstance(spec, LuGreCompensation):
        low = spec.lower(robot)
        return Node("lugre", "lugre_compensation", params=dict(low.params), opts=dict(low.opts))
    if isinstance(spec, FrictionObserver):
        low = spec.lower(robot, rate_hz)
        return Node(
            "friction_observer",
            "friction_observer",
            params=dict(low.params),
            opts=dict(low.opts),
        )
    raise ParameterError(
        f"{owner}.friction", spec, "None, LuGreCompensation(...) or FrictionObserver(...)"
    )
