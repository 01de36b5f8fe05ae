"""``flexjoint identify plan KIND --out DIR``: an experiment for the rig, tried in
simulation first.

Writes ``DIR/signal.csv`` (``t [s]`` and ``u [Nm]`` or ``theta_d [rad]``, one row per
controller tick: what the drive plays), ``DIR/scenario.toml`` (docs/scenarios.md
format: a model of the rig running the same signal, ``flexjoint run
DIR/scenario.toml``) and ``DIR/plan.json`` (the parameters and the segments).  Torque
signals run open loop (``open_loop``, the signal as feed-forward), or added to a
stabilising motor PD (``kc``, ``kd``; needed for an unstable plant); plateaus run under
a stiff motor PD tracking the position profile.
"""

from __future__ import annotations

import json
import os
from typing import Any

from flexjoint.errors import ParameterError, check_choice, check_nonnegative, check_positive

from . import signals as S

__all__ = ["write_plan", "make_excitation", "read_plan_segments", "PLAN_KINDS", "RIGS"]

#: the largest plan.json read [bytes] (a plan of the largest signal is a few kB)
MAX_PLAN_BYTES = 1 << 20

PLAN_KINDS = S.KINDS
#: simulated rigs a plan's scenario can use
RIGS: dict[str, dict[str, dict[str, Any]]] = {
    "kim": {
        "robot": {"kind": "inertia", "J": [1.0]},
        "drive": {"B": 2.3, "K": 2.0e4, "D": 18.9},
        "friction": {"kind": "viscous", "f_v": 0.01},
    },
    "stick": {
        "robot": {"kind": "inverted_stick", "inertia": 10.5, "mgl": 58.5},
        "drive": {"B": 0.01, "K": 1.0e5, "D": 44.0},
        "friction": {"kind": "none"},
    },
    "letien": {
        "robot": {"kind": "inertia", "J": [0.3405]},
        "drive": {"B": 0.6322, "K": 7743.0, "D": 20.0},
        "friction": {"kind": "letien", "joints": [1], "v_s": 0.02, "f_s_over_f_c": 1.4},
    },
}


def make_excitation(kind: str, Ts: float = 1e-3, **p: Any) -> S.Excitation:
    """The excitation of ``kind`` with the generator's parameters (defaults for a
    Kim & Chung-sized joint)."""
    check_choice("kind", kind, PLAN_KINDS)
    if kind == "chirp":
        return S.chirp(
            p.get("f_min", 0.1), p.get("f_max", 20.0), p.get("amplitude", 10.0),
            p.get("duration", 60.0), Ts,
        )  # fmt: skip
    if kind == "multisine":
        return S.multisine(
            p.get("f_min", 0.1), p.get("f_max", 10.0), p.get("amplitude", 10.0),
            p.get("period", 20.0), int(p.get("periods", 3)), Ts,
        )  # fmt: skip
    if kind == "prbs":
        return S.prbs(p.get("amplitude", 10.0), p.get("duration", 60.0), Ts)
    if kind == "plateaus":
        return S.plateaus(
            p.get("v_min", 0.006), p.get("v_max", 1.0), int(p.get("levels", 9)),
            p.get("hold", 1.5), Ts, travel=p.get("travel", 0.15),
        )  # fmt: skip
    if kind == "ramps":
        return S.torque_ramps(p.get("peak", 20.0), p.get("ramp_time", 10.0), Ts)
    return S.presliding(p.get("amplitude", 1.0), p.get("duration", 8.0), Ts)


def _toml(v: Any) -> str:
    from flexjoint._io import toml_value

    return toml_value(v)


def scenario_text(
    exc: S.Excitation, rig: str = "kim", kc: float | None = None, kd: float | None = None
) -> str:
    """The scenario TOML running ``exc`` on the simulated ``rig``."""
    check_choice("rig", rig, tuple(RIGS))
    Ts = exc.Ts
    rate = 1.0 / Ts
    h = 1e-4 if round(Ts / 1e-4) * 1e-4 == Ts or abs(Ts / 1e-4 - round(Ts / 1e-4)) < 1e-9 else Ts
    model = RIGS[rig]
    lines = [
        f"# flexjoint identify plan {exc.kind}: the rig's signal on a simulated {rig} rig",
        f'name = "identify-{exc.kind}"',
        f'title = "Identification experiment: {exc.kind} on the {rig} rig"',
        f"duration = {(len(exc) - 1) * Ts!r}",
        f"h = {h!r}",
        f"log_every = {max(int(round(Ts / h)), 1)}",
        "",
        "[robot]",
    ]
    lines += [f"{k} = {_toml(v)}" for k, v in model["robot"].items()]
    lines += ["", "[drive]"] + [f"{k} = {_toml(v)}" for k, v in model["drive"].items()]
    lines += ["", "[friction]"] + [f"{k} = {_toml(v)}" for k, v in model["friction"].items()]
    lines += [
        "",
        "[sensors]",
        "# 2^17-count encoders, JTS noise 0.01 Nm, velocities by backward differences",
        f"theta_resolution = {2 * 3.141592653589793 / 2**17!r}",
        f"q_resolution = {2 * 3.141592653589793 / 2**17!r}",
        "tau_noise = 0.01",
        "exact_velocity = false",
        "delay = 1",
        "",
    ]
    channel = "feedforward" if exc.channel == "feedforward" else "reference"
    lines += [
        f"[[signals.{channel}]]",
        'kind = "table"',
        "t = " + _toml([float(x) for x in exc.t]),
        "y = " + _toml([float(x) for x in exc.y]),
        "",
        "[[variants]]",
        'name = "rig"',
        "[[variants.controllers]]",
    ]
    if exc.channel == "reference":
        lines += ['kind = "motor_pd"', f"Kc = {kc or 3000.0!r}", f"Kd = {kd or 60.0!r}"]
    elif kc is not None:
        lines += ['kind = "motor_pd"', f"Kc = {kc!r}", f"Kd = {kd or 0.0!r}"]
    else:
        lines += ['kind = "open_loop"']
    lines += [f"rate_hz = {rate!r}", ""]
    lines += [
        "[[metrics]]",
        'name = "theta_rms"',
        'kind = "rms"',
        'series = "theta"',
        'unit = "rad"',
        "",
    ]
    return "\n".join(lines)


def write_plan(
    kind: str,
    out: str | os.PathLike,
    Ts: float = 1e-3,
    rig: str = "kim",
    kc: float | None = None,
    kd: float | None = None,
    force: bool = False,
    **params: Any,
) -> dict[str, str]:
    """Write the plan's files into ``out`` (atomically: all or nothing, by the rule of
    :func:`flexjoint._io.output_dir`: a non-empty folder flexjoint did not write is
    refused unless ``force``, and then only the plan's three files change in it); returns
    their paths."""
    from flexjoint._io import check_output_dir, output_dir

    check_choice("kind", kind, PLAN_KINDS)
    if rig not in RIGS:
        raise ParameterError("rig", rig, "one of " + ", ".join(RIGS))
    if kc is not None:
        kc = check_positive("kc", kc, "Nm/rad")
    if kd is not None:
        kd = check_nonnegative("kd", kd, "Nm s/rad")
    exc = make_excitation(kind, Ts, **params)
    text = scenario_text(exc, rig, kc, kd)
    check_output_dir(out, force=force)
    with output_dir(out, command="identify plan", force=force) as tmp:
        exc.to_csv(os.path.join(tmp, "signal.csv"))
        with open(os.path.join(tmp, "scenario.toml"), "w") as f:
            f.write(text)
        with open(os.path.join(tmp, "plan.json"), "w") as f:
            meta = {"kind": kind, "Ts": Ts, "rig": rig, "params": exc.params}
            meta["segments"] = [list(s) for s in exc.segments]
            json.dump(meta, f, indent=2, default=float)
    o = os.fspath(out)
    return {k: os.path.join(o, k) for k in ("signal.csv", "scenario.toml", "plan.json")}


def read_plan_segments(path: str | os.PathLike) -> list[tuple[str, float, float]]:
    """The segments ``(name, t0, t1)`` [s from the signal's start] of a ``plan.json``
    written by :func:`write_plan` (an untrusted file: its size, JSON and every segment
    checked; a bad one is one :class:`ParameterError` naming the file)."""
    import math

    where = os.fspath(path)
    want = "a plan.json written by `flexjoint identify plan`"
    with open(where, "rb") as f:
        raw = f.read(MAX_PLAN_BYTES + 1)
    if len(raw) > MAX_PLAN_BYTES:
        raise ParameterError(f"{where}: size", f"more than {MAX_PLAN_BYTES} bytes", want)
    try:
        doc = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError):
        raise ParameterError(where, "a file that is not UTF-8 JSON", want) from None
    segs = doc.get("segments") if isinstance(doc, dict) else None
    if not isinstance(segs, list) or not segs:
        raise ParameterError(f"{where}: segments", type(segs).__name__, "a non-empty list")
    out = []
    for i, seg in enumerate(segs):
        ok = (
            isinstance(seg, list)
            and len(seg) == 3
            and isinstance(seg[0], str)
            and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
                for x in seg[1:]
            )
            and 0.0 <= seg[1] < seg[2]
        )
        if not ok:
            raise ParameterError(
                f"{where}: segments[{i}]", repr(seg)[:80], "[name, t0, t1] with 0 <= t0 < t1 [s]"
            )
        out.append((seg[0], float(seg[1]), float(seg[2])))
    return out
