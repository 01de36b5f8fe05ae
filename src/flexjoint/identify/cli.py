"""``flexjoint identify`` and ``flexjoint design auto``.

::

    flexjoint identify plan KIND --out DIR [--ts 0.001] [--rig kim|stick|letien] [...]
    flexjoint identify FILE [FILE ...] --model motor|stick|tf|joint|friction [--json]
                       [--units theta=deg,...] [--report fit.html [--force]] [--design]
    flexjoint design auto --bn 2.3 --dn 0.01 --ts 0.001 [--bn-range 0.2] [--json]
    flexjoint design auto --data log.csv [--bn-range 0.2]   (identify, design, verify)

User errors print one line and exit with status 2 (the top-level command line's
convention); nothing is written then.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from typing import Any

__all__ = ["register", "cmd_identify", "cmd_design_auto"]

_USAGE = (
    "flexjoint identify FILE [FILE ...] --model MODEL [options]\n"
    "       flexjoint identify plan KIND --out DIR [options]"
)


def _plan_parser() -> argparse.ArgumentParser:
    from flexjoint._io import FORCE_HELP
    from flexjoint._util import OneLineParser

    from .plan import PLAN_KINDS, RIGS

    p = OneLineParser(prog="flexjoint identify plan", description="Write an experiment: the signal "
                "(CSV for the drive) and a scenario that runs it in simulation first.")  # fmt: skip
    p.add_argument("kind", choices=PLAN_KINDS)
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--force", action="store_true", help=FORCE_HELP)
    p.add_argument("--ts", type=float, default=1e-3, help="controller period [s]")
    p.add_argument("--rig", choices=tuple(RIGS), default="kim", help="simulated rig")
    p.add_argument("--kc", type=float, default=None, help="motor PD stiffness (closed loop)")
    p.add_argument("--kd", type=float, default=None, help="motor PD damping")
    for name, help_ in (
        ("amplitude", "peak torque [Nm]"), ("f-min", "[Hz]"), ("f-max", "[Hz]"),
        ("duration", "[s]"), ("period", "multisine period [s]"), ("v-min", "[rad/s]"),
        ("v-max", "[rad/s]"), ("hold", "plateau hold [s]"), ("travel", "plateau travel [rad]"),
        ("peak", "ramp peak [Nm]"), ("ramp-time", "[s]"),
    ):  # fmt: skip
        p.add_argument(f"--{name}", type=float, default=None, help=help_)
    p.add_argument("--periods", type=int, default=None)
    p.add_argument("--levels", type=int, default=None, help="plateau speeds")
    return p


def _fit_parser() -> argparse.ArgumentParser:
    from flexjoint._util import OneLineParser

    from .estimate import MODELS

    p = OneLineParser(prog="flexjoint identify", description="Identify a model from measured data.")
    p.add_argument(
        "files", nargs="+", metavar="FILE", help="CSV or Parquet logs (joined), or a ROS 2 bag"
    )
    p.add_argument("--model", required=True, choices=MODELS)
    p.add_argument("--units", default=None, help="COLUMN=UNIT pairs, e.g. theta=deg,u=mNm")
    p.add_argument(
        "--joint",
        default=None,
        help="joint: an index of a flexjoint time series (theta[J] ...), a bag's joint name, "
        "or 'all' (every joint of a bag, one table)",
    )
    p.add_argument("--topic", default=None, help="bag: the sensor_msgs/JointState topic")
    p.add_argument(
        "--column",
        action="append",
        default=[],
        metavar="tau_s=/TOPIC",
        help="bag: the joint torque from another JointState topic's effort",
    )
    p.add_argument(
        "--validate",
        nargs="+",
        default=[],
        metavar="FILE",
        help="friction: held-out logs (or bags); the model is chosen by their error",
    )
    p.add_argument(
        "--plan",
        default=None,
        metavar="plan.json",
        help="friction: the plan's segments (plateaus, pre-sliding) as the log's windows, "
        "its t = 0 at the log's first stamp",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--report", metavar="FILE.html", default=None, help="write the fit report")
    p.add_argument("--force", action="store_true", help="--report may replace any file")
    p.add_argument("--delay", type=int, default=None, help="measurement delay [samples]")
    p.add_argument(
        "--latency",
        type=float,
        default=None,
        metavar="SECONDS",
        help="motor, stick, tf, friction: the known measurement latency [s], sub-tick "
        "allowed (replaces --delay; the fits shift by it exactly)",
    )
    p.add_argument(
        "--latency-tol",
        type=float,
        default=None,
        metavar="SECONDS",
        help="how well --latency is known [s] (default a tenth of the sample period): the "
        "timing bound of the intervals (without --latency: half a sample + the jitter)",
    )
    p.add_argument("--num-order", type=int, default=None, help="tf: numerator order")
    p.add_argument("--den-order", type=int, default=None, help="tf: denominator order")
    p.add_argument("--output", choices=("theta", "q"), default=None)
    p.add_argument("--link-inertia", type=float, default=None, help="joint without tau_s")
    p.add_argument("--design", action="store_true", help="motor: design auto and verify")
    p.add_argument("--bn-range", type=float, default=None, help="design: +- relative Bn")
    return p


def register(subparsers: Any) -> None:
    """Add ``identify`` to the top-level parser and ``auto`` to its ``design`` command."""
    p = subparsers.add_parser(
        "identify",
        help="identify models from measured data; plan experiments",
        usage=_USAGE,
        description="Identify the nominal plant, the joint or the friction from a log, or "
        "write an experiment plan (`flexjoint identify plan KIND --out DIR`). See docs/identify.md.",
        add_help=False,
    )
    p.add_argument("-h", "--help", action="store_true", dest="show_help")
    p.add_argument("args", nargs=argparse.REMAINDER)
    p.set_defaults(func=cmd_identify)
    design = subparsers.choices.get("design")
    if design is not None:
        sub = next((a for a in design._actions if isinstance(a, argparse._SubParsersAction)), None)
        if sub is not None:
            _add_auto(sub)
            sub.metavar = "{" + ",".join(sub.choices) + "}"


def _add_auto(sub: Any) -> None:
    a = sub.add_parser(
        "auto",
        help="robust motor DOB from identified intervals (Q family and tau), verified",
        description="Choose the Q family and tau of Kim & Chung's motor DOB that maximise "
        "the rejection bandwidth under robust stability over the intervals, the sampling "
        "bound and a noise limit; verify by a Monte Carlo of native simulations.",
    )
    a.add_argument("--data", default=None, metavar="FILE", help="identify Bn, Dn from a log first")
    a.add_argument("--units", default=None)
    a.add_argument("--bn", type=float, default=None)
    a.add_argument("--dn", type=float, default=0.0)
    a.add_argument("--ts", type=float, default=None, help="sample period [s] (default: the data's)")
    a.add_argument(
        "--bn-range", type=float, default=None, help="+- relative Bn (default: 95 %% CI)"
    )
    a.add_argument("--dn-range", type=float, default=None, help="+- absolute Dn")
    a.add_argument("--noise", type=float, default=None, help="encoder noise [rad] (default: data)")
    a.add_argument("--noise-limit", type=float, default=1.0, help="RMS torque from noise [Nm]")
    a.add_argument("--delay", type=int, default=1)
    a.add_argument("--kc", type=float, default=50.0)
    a.add_argument("--kd", type=float, default=5.0)
    a.add_argument("--tau-limit", type=float, default=0.05, help="slowest acceptable Q [s]")
    a.add_argument("--runs", type=int, default=20, help="Monte Carlo runs (0: none)")
    a.add_argument(
        "--joint-k", type=float, default=2.0e4, help="verification: joint stiffness [Nm/rad]"
    )
    a.add_argument(
        "--joint-d", type=float, default=18.9, help="verification: joint damping [Nm s/rad]"
    )
    a.add_argument(
        "--link-inertia", type=float, default=1.0, help="verification: link inertia [kg m^2]"
    )
    a.add_argument("--json", action="store_true")
    a.set_defaults(func=cmd_design_auto)


def cmd_identify(args: argparse.Namespace) -> int:
    """Dispatch ``flexjoint identify plan ...`` and ``flexjoint identify FILE ...``."""
    rest = list(args.args)
    asked = getattr(args, "show_help", False) or (rest[:1] in (["-h"], ["--help"]))
    if asked and rest[:1] == ["plan"]:
        rest = ["plan", "-h"]
    elif not rest or asked:
        if not asked:
            sys.stderr.write(
                "flexjoint identify: error: got no FILE, expected FILE [FILE ...] --model "
                "MODEL or plan KIND --out DIR (flexjoint identify -h lists the options)\n"
            )
            return 2
        sys.stdout.write(help_text())
        return 0
    try:  # -h of a form, or a usage error (one line, status 2), ends here
        if rest[0] == "plan":
            plan = _plan_parser().parse_args(rest[1:])
        else:
            fit = _fit_parser().parse_args(rest)
    except SystemExit as e:
        return int(e.code or 0)
    return _plan(plan) if rest[0] == "plan" else _fit(fit)


def help_text() -> str:
    """``flexjoint identify -h``: the options of both forms (fit a log, plan an
    experiment)."""
    fit = _fit_parser().format_help().rstrip()
    plan = _plan_parser().format_help().rstrip()
    return (
        "usage: " + _USAGE + "\n\n"
        "Identify a model from a log, or write an experiment plan. See docs/identify.md.\n\n"
        "== fit a log ==\n" + fit + "\n\n== plan an experiment ==\n" + plan + "\n"
    )


def _int_in(option: str, value: int | None, lo: int, hi: int, what: str = "") -> None:
    from flexjoint.errors import ParameterError

    if value is not None and not lo <= value <= hi:
        raise ParameterError(option, value, f"an integer in {lo}..{hi}{what}")


def _ts_in_range(option: str, value: float | None) -> None:
    from flexjoint.errors import ParameterError, check_positive

    from .signals import TS_RANGE

    if value is None:
        return
    check_positive(option, value, "s")
    if not TS_RANGE[0] <= value <= TS_RANGE[1]:
        raise ParameterError(
            option, value, f"a sample period in [{TS_RANGE[0]:g}, {TS_RANGE[1]:g}] [s]"
        )


def _plan(a: argparse.Namespace) -> int:
    from flexjoint.errors import ParameterError

    from .plan import write_plan

    keys = ("amplitude", "f_min", "f_max", "duration", "period", "v_min", "v_max", "hold",
            "travel", "peak", "ramp_time", "periods", "levels")  # fmt: skip
    params = {k: getattr(a, k) for k in keys if getattr(a, k) is not None}
    _ts_in_range("--ts", a.ts)
    try:
        paths = write_plan(
            a.kind, a.out, Ts=a.ts, rig=a.rig, kc=a.kc, kd=a.kd, force=a.force, **params
        )
    except ParameterError as e:  # the generators name their arguments: name the options
        options = {k: "--" + k.replace("_", "-") for k in keys + ("kc", "kd")} | {"Ts": "--ts"}
        if e.name in options:
            raise ParameterError(options[e.name], e.value, e.expected) from None
        raise
    for p in paths.values():
        print(p)
    print(f"try it: flexjoint run {paths['scenario.toml']}")
    return 0


def is_bag(path: str) -> bool:
    """A ROS 2 bag: a folder with a ``metadata.yaml``, or a ``.mcap`` / ``.db3`` file."""
    import os

    if os.path.isdir(path):
        return os.path.isfile(os.path.join(path, "metadata.yaml"))
    return os.path.splitext(path)[1].lower() in (".mcap", ".db3")


def _columns_option(items: list[str]) -> dict[str, str]:
    from flexjoint.errors import ParameterError

    out: dict[str, str] = {}
    for it in items:
        name, sep, topic = it.partition("=")
        if not sep or name.strip() != "tau_s" or not topic.strip():
            raise ParameterError("--column", it, "tau_s=/TOPIC (a JointState topic)")
        out["tau_s"] = topic.strip()
    return out


def _load_one(path: str, a: argparse.Namespace):
    from flexjoint.errors import ParameterError

    from .data import MeasuredData, load_data

    joint = a.joint
    if is_bag(path):
        from .bag import read_bag

        if not a.topic:
            raise ParameterError("--topic", None, f"the JointState topic of the bag {path}")
        key = int(joint) if isinstance(joint, str) and joint.isdigit() else joint
        log = read_bag(path, a.topic, joint=key, columns=_columns_option(a.column))
        return MeasuredData.from_columns(log.columns, source=log.source)
    for opt in ("topic", "column"):
        if getattr(a, opt):
            raise ParameterError(
                f"--{opt}", getattr(a, opt), f"a ROS 2 bag as FILE ({path} is not)"
            )
    if joint is None:
        index = 0
    elif isinstance(joint, str) and joint.isdigit():
        index = int(joint)
    else:
        raise ParameterError("--joint", joint, "a joint index of the log (0, 1, ...)")
    return load_data(path, units=a.units, joint=index)


def _load(files: list[str], a: argparse.Namespace):
    from .data import concat

    recs = [_load_one(f, a) for f in files]
    return recs[0] if len(recs) == 1 else concat(recs)


def _check_fit_args(a: argparse.Namespace) -> None:
    """Every option of ``identify FILE`` checked, and the report's path, before any file
    is read."""
    import math

    from flexjoint._io import check_output_file
    from flexjoint.errors import ParameterError, check_positive

    from .estimate import MAX_DELAY
    from .report import GENERATOR

    _int_in("--delay", a.delay, 0, MAX_DELAY, " [samples]")
    if a.link_inertia is not None:
        check_positive("--link-inertia", a.link_inertia, "kg m^2")
    if a.bn_range is not None:
        _relative_range("--bn-range", a.bn_range)
    for opt, val in (("--latency", a.latency), ("--latency-tol", a.latency_tol)):
        if val is not None and not (math.isfinite(val) and val >= 0):
            raise ParameterError(opt, val, "a time >= 0 [s]")
    if a.latency_tol is not None and a.latency is None:
        raise ParameterError("--latency-tol", a.latency_tol, "a --latency to go with it")
    if a.latency is not None and a.model == "joint":
        raise ParameterError("--latency", a.latency, "--model motor, stick, tf or friction")
    if a.report:
        check_output_file(a.report, mark=GENERATOR, force=a.force, option="--report")


def _relative_range(option: str, value: float) -> None:
    from flexjoint.errors import ParameterError, check_nonnegative

    if not check_nonnegative(option, value) < 1.0:
        raise ParameterError(option, value, "a relative half-width in [0, 1) (0.2: +-20 %)")


def _fit(a: argparse.Namespace) -> int:
    from .estimate import identify

    _check_fit_args(a)
    if a.validate and a.model != "friction":
        raise ValueError(f"--validate: got --model {a.model}, expected --model friction")
    if a.plan is not None and a.model != "friction":
        raise ValueError(f"--plan: got --model {a.model}, expected --model friction")
    segments = None
    if a.plan is not None:
        from .plan import read_plan_segments

        segments = read_plan_segments(a.plan)
    if a.joint == "all":
        return _fit_all_joints(a, segments)
    data = _with_plan(_load(a.files, a), segments)
    held = [_load_one(f, a) for f in a.validate]
    opts: dict[str, Any] = _latency_options(a, data)
    delay = None if opts else a.delay  # a stated latency says the delay
    if a.model in ("motor", "stick", "tf"):
        opts = {
            **opts,
            "delay": delay,
            "num_order": a.num_order,
            "den_order": a.den_order,
            "output": a.output,
        }
    elif a.model == "joint":
        opts = {"link_inertia": a.link_inertia}
    elif delay is not None:
        opts["delay"] = delay
    if held:
        opts["held_out"] = held
    r = identify(data, a.model, **opts)
    r.info["source"] = data.source
    out = r.as_dict()
    if a.design:
        if a.model != "motor":
            raise ValueError(f"--design: got --model {a.model}, expected --model motor")
        d = _design_from(r, data, a.bn_range, None, None, 1.0, 50.0, 5.0, 0.05)
        if d.feasible:
            from .robust import verify_design

            verify_design(d, runs=20)
        out["design"] = d.as_dict()
    if a.report:
        from .report import write_fit_report

        write_fit_report(r, a.report, force=a.force)
        out["report"] = a.report
    if a.json:
        print(json.dumps(out, allow_nan=False))
    else:
        print(f"{r.model} model from {data.source} ({len(data)} samples, Ts = {data.Ts:g} s)")
        for k, v in r.estimates.items():
            lo, hi = r.ci.get(k, (float("nan"), float("nan")))
            txt = f"{v:.6g}  [{lo:.6g}, {hi:.6g}]" if r.determined(k) else "not determined"
            print(f"  {k:<8} {txt}")
        if note := r.info.get("quantisation", {}).get("note"):
            print(f"  note: {note}")
        for w in r.warnings:
            print(f"  warning: {w}")
        if "models" in r.info:
            print(_models_table(r.info["models"], r.info.get("choice", "")))
        if "design" in out:
            print(_design_text(out["design"]))
        if a.report:
            print(f"report written to {a.report}")
    return 0


def _latency_options(a: argparse.Namespace, data) -> dict[str, Any]:
    """``latency_s``, ``latency_tol_s`` of ``--latency``, ``--latency-tol``, checked
    against the log (shorter than it; the tolerance at most one sample; ``--delay``, if
    given too, its whole samples), each error naming the option."""
    from .data import check_latency, latency_rows

    lat, tol = check_latency(a.latency, a.latency_tol, data, names=("--latency", "--latency-tol"))
    if lat is None:
        return {}
    latency_rows(lat, data.Ts, a.delay, names=("--latency", "--delay"))
    return {"latency_s": lat, "latency_tol_s": tol}


def _with_plan(data, segments):
    """``data`` with a plan's segments as its windows, the plan's t = 0 at its first
    stamp (``segments`` None: unchanged)."""
    if segments is None:
        return data
    t0 = float(data.t[0])
    shifted = [(name, t0 + lo, t0 + hi) for name, lo, hi in segments]
    return replace(data, meta={**data.meta, "segments": shifted})


def _fit_all_joints(a: argparse.Namespace, segments=None) -> int:
    """``--joint all`` on a bag: every joint of the topic in one pass, one row a joint."""
    from flexjoint.errors import ParameterError

    from .bag import read_bag_joints
    from .data import MeasuredData
    from .estimate import identify

    if len(a.files) != 1 or not is_bag(a.files[0]) or not a.topic:
        raise ParameterError("--joint", "all", "one ROS 2 bag as FILE and its --topic")
    if a.validate or a.design or a.report:
        raise ParameterError("--joint", "all", "no --validate, --design or --report with it")
    logs = read_bag_joints(a.files[0], a.topic, None, _columns_option(a.column))
    results = {}
    for log in logs:
        data = MeasuredData.from_columns(log.columns, source=f"{log.source}:{log.joint}")
        data = _with_plan(data, segments)
        opts = _latency_options(a, data)  # checked against each joint's own stamps
        if a.delay is not None and not opts:
            opts["delay"] = a.delay
        results[log.joint] = identify(data, a.model, **opts)
    if a.json:
        print(json.dumps({j: r.as_dict() for j, r in results.items()}, allow_nan=False))
        return 0
    keys = list(next(iter(results.values())).estimates)
    print(f"{a.model} model of every joint of {a.files[0]}:{a.topic}")
    print("  " + f"{'joint':>12}" + "".join(f"{k:>12}" for k in keys))
    for j, r in results.items():
        cells = "".join(
            f"{r.estimates[k]:>12.5g}" if r.determined(k) else f"{'-':>12}" for k in keys
        )
        print(f"  {j:>12}{cells}")
    return 0


def _models_table(rows: list[dict], choice: str) -> str:
    """The friction models fitted from motion, one line each: parameters, in-sample and
    held-out RMS [Nm], and why the reported one was chosen."""
    params = ("f_c", "f_s", "v_s", "f_v", "f_l", "bias", "B")
    rms = [k for k in rows[0] if k.startswith("rms_")] if rows else []
    head = ["model"] + [p for p in params if any(p in r for r in rows)] + rms
    lines = ["  " + "  ".join(f"{h:>12}" for h in head)]
    for r in rows:
        cells = [f"{r['model']:>12}"]
        for h in head[1:]:
            v = r.get(h)
            cells.append(f"{v:>12.5g}" if isinstance(v, float) else f"{'-':>12}")
        lines.append("  " + "  ".join(cells))
    lines.append(f"  chosen by {choice}")
    return "\n".join(lines)


def _noise_from(data) -> float:
    """Encoder noise [rad]: the residual of the angle about a 3-point smooth, or the
    quantisation step / sqrt(12), whichever is larger."""
    import numpy as np

    th = data.theta
    d2 = th[2:] - 2 * th[1:-1] + th[:-2]
    sig = float(np.std(d2)) / np.sqrt(6.0)
    steps = np.abs(np.diff(th))
    steps = steps[steps > 0]
    q = float(steps.min()) if steps.size else 0.0
    return max(min(sig, 10 * q / np.sqrt(12.0)) if q > 0 else sig, q / np.sqrt(12.0))


def _design_from(r, data, bn_range, dn_range, noise, noise_limit, kc, kd, tau_limit, delay=None):
    from .robust import design_auto

    Bn, Dn = r.estimates["Bn"], r.estimates["Dn"]
    if not r.determined("Bn"):
        raise ValueError("design auto: Bn is not determined by the data (see the warnings)")
    Dn = Dn if r.determined("Dn") else 0.0
    from .robust import DEFAULT_BOX

    lo, hi = r.ci["Bn"]
    if bn_range is not None:
        Bi = (Bn * (1 - bn_range), Bn * (1 + bn_range))
        box_why = f"Bn +- {bn_range:.0%} (--bn-range)"
    else:  # the 95 % interval says how well the log fixed Bn, not how far the motor moves
        Bi = (min(lo, Bn * (1 - DEFAULT_BOX)), max(hi, Bn * (1 + DEFAULT_BOX)))
        box_why = (
            f"Bn: the wider of the identified 95 % interval [{lo:.4g}, {hi:.4g}] and "
            f"+-{DEFAULT_BOX:.0%} (--bn-range sets another)"
        )
    if dn_range is not None:
        Di = (Dn - dn_range, Dn + dn_range)
    else:
        Di = r.ci.get("Dn", (Dn, Dn)) if r.determined("Dn") else (0.0, max(Dn, 0.0))
        Di = (max(Di[0], 0.0), max(Di[1], 0.0))  # a motor's damping is not negative
    d = design_auto(
        Bn, Dn, data.Ts, B_interval=Bi, D_interval=Di,
        noise_theta=_noise_from(data) if noise is None else noise, noise_limit=noise_limit,
        delay=r.info.get("delay_samples", 1) if delay is None else delay, Kc=kc, Kd=kd,
        tau_limit=tau_limit,
    )  # fmt: skip
    d.box["why"] = box_why
    return d


def _design_text(d: dict) -> str:
    if not d["feasible"]:
        return f"design auto: NO DESIGN: {d['reason']}"
    lines = [
        f"design auto: order {d['order']}, tau = {d['tau']:.4g} s, rejection bandwidth "
        f"{d['rejection_bandwidth_rad_s']:.4g} rad/s (Ts = {d['Ts']:g} s)",
        f"  box: B in [{d['box']['B'][0]:.4g}, {d['box']['B'][1]:.4g}], D in "
        f"[{d['box']['D'][0]:.4g}, {d['box']['D'][1]:.4g}]"
        + (f" ({d['box']['why']})" if d["box"].get("why") else ""),
        f"  outer PD: {d['outer_pd']}",
    ]
    for o, c in d["candidates"].items():
        lines.append(
            f"  {o:<4} {c['outcome']}"
            + (f" (tau {c['tau']:.4g} s)" if "tau" in c else "")
            + (f"; {c['verification']}" if "verification" in c else "")
        )
    v = d.get("verification") or {}
    if v:
        lines.append(
            f"  verification: {v['runs']} runs, {v['unstable']} unstable, {v['not_rejected']} "
            f"not rejecting (worst ratio {v['worst_rejection']:.3g}, limit {v['rejection_limit']})"
        )
    return "\n".join(lines)


def _check_auto_args(a: argparse.Namespace) -> None:
    """Every option of ``design auto`` checked before any work (one line naming it)."""
    from flexjoint.errors import check_nonnegative, check_positive

    from .estimate import MAX_DELAY
    from .robust import MAX_RUNS

    _int_in("--runs", a.runs, 0, MAX_RUNS, " (0: no verification)")
    _int_in("--delay", a.delay, 0, MAX_DELAY, " [samples]")
    if a.noise is not None:
        check_nonnegative("--noise", a.noise, "rad")
    check_positive("--noise-limit", a.noise_limit, "Nm")
    check_positive("--kc", a.kc, "Nm/rad")
    check_nonnegative("--kd", a.kd, "Nm s/rad")
    check_positive("--tau-limit", a.tau_limit, "s")
    check_positive("--joint-k", a.joint_k, "Nm/rad")
    check_nonnegative("--joint-d", a.joint_d, "Nm s/rad")
    check_positive("--link-inertia", a.link_inertia, "kg m^2")
    if a.bn is not None:
        check_positive("--bn", a.bn, "kg m^2")
    check_nonnegative("--dn", a.dn, "Nm s/rad")
    _ts_in_range("--ts", a.ts)
    if a.bn_range is not None:
        _relative_range("--bn-range", a.bn_range)
    if a.dn_range is not None:
        check_nonnegative("--dn-range", a.dn_range, "Nm s/rad")


def cmd_design_auto(args: argparse.Namespace) -> int:
    """Run ``flexjoint design auto``; exit status 0 (design found and verified), 1 (no
    design, or a Monte Carlo run failed), 2 (bad input)."""
    from .robust import design_auto, design_verified

    _check_auto_args(args)
    if args.data:
        from .data import load_data
        from .estimate import identify

        data = load_data(args.data, units=args.units)
        r = identify(data, "motor")
        d = _design_from(r, data, args.bn_range, args.dn_range, args.noise, args.noise_limit,
                         args.kc, args.kd, args.tau_limit)  # fmt: skip
    else:
        if args.bn is None or args.ts is None:
            raise ValueError("design auto: got neither --data nor --bn/--ts, expected one of them")
        rel = 0.0 if args.bn_range is None else args.bn_range
        dr = 0.0 if args.dn_range is None else args.dn_range
        d = design_auto(
            args.bn, args.dn, args.ts, B_interval=(args.bn * (1 - rel), args.bn * (1 + rel)),
            D_interval=(args.dn - dr, args.dn + dr), noise_theta=args.noise or 0.0,
            noise_limit=args.noise_limit, delay=args.delay, Kc=args.kc, Kd=args.kd,
            tau_limit=args.tau_limit,
        )  # fmt: skip
    if d.feasible and args.runs > 0:
        joint = {"K": args.joint_k, "J": args.link_inertia, "D_joint": args.joint_d}
        d = design_verified(d, runs=args.runs, **joint)
    out = d.as_dict()
    out["toml"] = d.to_toml()
    if args.json:
        print(json.dumps(out, allow_nan=False))
    else:
        print(_design_text(out))
        if d.feasible:
            print(d.to_toml())
    if not d.feasible:
        return 1
    return 0 if (not d.verification or d.verification["passed"]) else 1
