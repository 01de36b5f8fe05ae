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
from typing import Any

__all__ = ["register", "cmd_identify", "cmd_design_auto"]

_USAGE = (
    "flexjoint identify FILE [FILE ...] --model MODEL [options]\n"
    "       flexjoint identify plan KIND --out DIR [options]"
)


def _plan_parser() -> argparse.ArgumentParser:
    from flexjoint._io import FORCE_HELP
    from flexjoint.cli import _Parser

    from .plan import PLAN_KINDS, RIGS

    p = _Parser(prog="flexjoint identify plan", description="Write an experiment: the signal "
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
    from flexjoint.cli import _Parser

    from .estimate import MODELS

    p = _Parser(prog="flexjoint identify", description="Identify a model from measured data.")
    p.add_argument("files", nargs="+", metavar="FILE", help="CSV or Parquet logs (joined)")
    p.add_argument("--model", required=True, choices=MODELS)
    p.add_argument("--units", default=None, help="COLUMN=UNIT pairs, e.g. theta=deg,u=mNm")
    p.add_argument(
        "--joint", type=int, default=0, help="joint of a flexjoint time series (theta[J] ...)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--report", metavar="FILE.html", default=None, help="write the fit report")
    p.add_argument("--force", action="store_true", help="--report may replace any file")
    p.add_argument("--delay", type=int, default=None, help="measurement delay [samples]")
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
    a.add_argument("--json", action="store_true")
    a.set_defaults(func=cmd_design_auto)


def cmd_identify(args: argparse.Namespace) -> int:
    """Dispatch ``flexjoint identify plan ...`` and ``flexjoint identify FILE ...``."""
    rest = list(args.args)
    asked = getattr(args, "show_help", False) or (rest[:1] in (["-h"], ["--help"]))
    if not rest or asked:
        (sys.stdout if asked else sys.stderr).write(
            "usage: " + _USAGE + "\n\n" + (__doc__ or "") + "\n"
        )
        return 0 if asked else 2
    if rest[0] == "plan":
        return _plan(_plan_parser().parse_args(rest[1:]))
    return _fit(_fit_parser().parse_args(rest))


def _plan(a: argparse.Namespace) -> int:
    from .plan import write_plan

    keys = ("amplitude", "f_min", "f_max", "duration", "period", "v_min", "v_max", "hold",
            "travel", "peak", "ramp_time", "periods", "levels")  # fmt: skip
    params = {k: getattr(a, k) for k in keys if getattr(a, k) is not None}
    paths = write_plan(a.kind, a.out, Ts=a.ts, rig=a.rig, kc=a.kc, kd=a.kd, force=a.force, **params)
    for p in paths.values():
        print(p)
    print(f"try it: flexjoint run {paths['scenario.toml']}")
    return 0


def _load(files: list[str], units: Any, joint: int = 0):
    from .data import concat, load_data

    recs = [load_data(f, units=units, joint=joint) for f in files]
    return recs[0] if len(recs) == 1 else concat(recs)


def _fit(a: argparse.Namespace) -> int:
    from .estimate import identify

    if a.report:  # refuse to replace a file of the user's before any work
        from flexjoint._io import check_output_file

        from .report import GENERATOR

        check_output_file(a.report, mark=GENERATOR, force=a.force)
    data = _load(a.files, a.units, a.joint)
    opts: dict[str, Any] = {}
    if a.model in ("motor", "stick", "tf"):
        opts = {
            "delay": a.delay,
            "num_order": a.num_order,
            "den_order": a.den_order,
            "output": a.output,
        }
    elif a.model == "joint":
        opts = {"link_inertia": a.link_inertia}
    elif a.delay is not None:
        opts = {"delay": a.delay}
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
        for w in r.warnings:
            print(f"  warning: {w}")
        if "design" in out:
            print(_design_text(out["design"]))
        if a.report:
            print(f"report written to {a.report}")
    return 0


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
    lo, hi = r.ci["Bn"]
    Bi = (Bn * (1 - bn_range), Bn * (1 + bn_range)) if bn_range is not None else (lo, hi)
    if dn_range is not None:
        Di = (Dn - dn_range, Dn + dn_range)
    else:
        Di = r.ci.get("Dn", (Dn, Dn)) if r.determined("Dn") else (0.0, max(Dn, 0.0))
    return design_auto(
        Bn, Dn, data.Ts, B_interval=Bi, D_interval=Di,
        noise_theta=_noise_from(data) if noise is None else noise, noise_limit=noise_limit,
        delay=r.info.get("delay_samples", 1) if delay is None else delay, Kc=kc, Kd=kd,
        tau_limit=tau_limit,
    )  # fmt: skip


def _design_text(d: dict) -> str:
    if not d["feasible"]:
        return f"design auto: NO DESIGN: {d['reason']}"
    lines = [
        f"design auto: order {d['order']}, tau = {d['tau']:.4g} s, rejection bandwidth "
        f"{d['rejection_bandwidth_rad_s']:.4g} rad/s (Ts = {d['Ts']:g} s)",
        f"  box: B in [{d['box']['B'][0]:.4g}, {d['box']['B'][1]:.4g}], D in "
        f"[{d['box']['D'][0]:.4g}, {d['box']['D'][1]:.4g}]",
        f"  outer PD: {d['outer_pd']}",
    ]
    for o, c in d["candidates"].items():
        lines.append(
            f"  {o:<4} {c['outcome']}" + (f" (tau {c['tau']:.4g} s)" if "tau" in c else "")
        )
    v = d.get("verification") or {}
    if v:
        lines.append(
            f"  verification: {v['runs']} runs, {v['unstable']} unstable, {v['not_rejected']} "
            f"not rejecting (worst ratio {v['worst_rejection']:.3g}, limit {v['rejection_limit']})"
        )
    return "\n".join(lines)


def cmd_design_auto(args: argparse.Namespace) -> int:
    """Run ``flexjoint design auto``; exit status 0 (design found and verified), 1 (no
    design, or a Monte Carlo run failed), 2 (bad input)."""
    from .robust import design_auto, verify_design

    if args.data:
        from .estimate import identify

        data = _load([args.data], args.units)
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
        verify_design(d, runs=args.runs)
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
