"""``flexjoint export``: generated C for a scenario's controller or a designed filter.

::

    flexjoint export c NAME|FILE [--variant V] --out DIR [--precision double|float]
                                 [--prefix P] [--json]
    flexjoint export filter --from-json FILE [--which q_z ...] --out DIR [--name N] ...
    flexjoint export filter --num B0 B1 ... --den 1 A1 ... --dt TS --out DIR [--name N] ...

Without ``--variant`` the first variant whose controllers can be generated is exported
(and named on stderr).  ``--json`` prints one JSON object (the files written and what
they hold) on stdout.  Every user error is one line on stderr and exit status 2.
"""

from __future__ import annotations

import json
import math
import re
import sys
from typing import Any

from flexjoint._io import FORCE_HELP
from flexjoint._util import add_command
from flexjoint.errors import ParameterError

__all__ = ["register", "main"]

#: the discrete filters of ``flexjoint design ... --json`` and the C name suffix of each
JSON_FILTERS = {"q_z": "q", "pn_inv_q_z": "pn_inv_q", "c_z": "c0"}
_CONTINUOUS = {"q_s", "pn_inv_q_s", "c_s", "pn"}


_EXPORT = """generate C code for a controller or a discrete filter

Generate C99 code (header, source and a test-vector program) for the controller of a
scenario variant or for a discrete filter of flexjoint design.  See docs/export.md.
"""
_EXPORT_C = """a scenario variant's controller

Generate the controller of a scenario variant as C99.
"""
_EXPORT_FILTER = """a discrete filter as a biquad cascade

Generate a discrete filter (Q(z), (Pn^-1 Q)(z), C0(z), ...) as a cascade of second-order
sections in C99.
"""


def register(subparsers: Any) -> None:
    """Add ``flexjoint export c`` and ``flexjoint export filter`` to the CLI."""
    p = add_command(subparsers, "export", None, _EXPORT)
    sub = p.add_subparsers(dest="export_command", metavar="WHAT", parser_class=type(p))
    c = add_command(sub, "c", cmd_c, _EXPORT_C)
    c.add_argument("scenario", metavar="NAME|FILE", help="a shipped scenario or a TOML file")
    c.add_argument(
        "--variant",
        default=None,
        help="the variant (default: the first whose controllers can be generated)",
    )
    c.add_argument("--out", required=True, metavar="DIR", help="output folder")
    c.add_argument("--force", action="store_true", help=FORCE_HELP)
    c.add_argument("--precision", default="double", help="double (default) or float")
    c.add_argument(
        "--prefix",
        default=None,
        help="C prefix of the generated names (default <scenario>_<variant>)",
    )
    c.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    f = add_command(sub, "filter", cmd_filter, _EXPORT_FILTER)
    f.add_argument(
        "--from-json",
        metavar="FILE",
        default=None,
        help="the JSON of 'flexjoint design ... --json' ('-': standard input)",
    )
    f.add_argument(
        "--which",
        action="append",
        default=None,
        metavar="FIELD",
        help="the filter of the JSON: q_z, pn_inv_q_z or c_z (repeatable; "
        "default every discrete filter in it)",
    )
    f.add_argument(
        "--num",
        nargs="+",
        default=None,
        metavar="B",
        help="numerator coefficients, highest power of z first",
    )
    f.add_argument(
        "--den",
        nargs="+",
        default=None,
        metavar="A",
        help="denominator coefficients, highest power of z first",
    )
    f.add_argument("--dt", default=None, metavar="TS", help="sample period [s] of --num/--den")
    f.add_argument(
        "--name",
        default="filter",
        help="C prefix (default filter; with "
        "--from-json the field is appended: filter_q, filter_pn_inv_q, filter_c0)",
    )
    f.add_argument("--out", required=True, metavar="DIR", help="output folder")
    f.add_argument("--force", action="store_true", help=FORCE_HELP)
    f.add_argument("--precision", default="double", help="double (default) or float")
    f.add_argument("--json", action="store_true", help="print one JSON object on stdout")

    def usage(args: Any) -> int:  # ``flexjoint export`` without WHAT
        p.print_help(sys.stderr)
        return 2

    p.set_defaults(func=usage)


def _prefix_of(*parts: str) -> str:
    text = re.sub(r"_+", "_", re.sub(r"[^A-Za-z0-9]", "_", "_".join(parts))).strip("_")
    if not re.match(r"[A-Za-z]", text):
        text = "c_" + text
    return text[:40].rstrip("_")


def cmd_c(args: Any) -> int:
    from flexjoint.export.c import (
        _check_precision,
        _default_ticks,
        check_out_dir,
        check_prefix,
        generate_c,
        write_files,
    )
    from flexjoint.export.ir import lower, split_outer
    from flexjoint.export.vectors import scenario_recording
    from flexjoint.scenarios import ScenarioError, build, load

    _check_precision(args.precision)
    if args.prefix is not None:
        check_prefix(args.prefix, "--prefix")
    check_out_dir(args.out, force=args.force, option="--out")
    sc = load(args.scenario)
    if args.variant is not None and args.variant not in sc.variants:
        raise ScenarioError(
            sc.source,
            "--variant",
            f"got {args.variant!r}, expected one of {', '.join(sc.variants)}",
        )
    names = [args.variant] if args.variant is not None else list(sc.variants)
    errors = []
    for name in names:
        var = sc.model.variants[sc.variants.index(name)]
        try:  # refuse a block that cannot be generated before running anything
            blocks = build.controllers(sc, var)
            robot = build.robot(sc)
            outer, block = split_outer(blocks, robot)
            lower(block, robot, 1.0 / float(block.rate_hz), outer)
            break
        except ParameterError as err:
            errors.append((name, err))
    else:
        name, first = errors[0]
        raise ParameterError(f"{sc.name} variant {name}: {first.name}", first.value, first.expected)
    if args.variant is None and len(sc.variants) > 1:
        sys.stderr.write(
            f"flexjoint export: variant {name} (of {', '.join(sc.variants)}; --variant chooses)\n"
        )
    prefix = args.prefix or _prefix_of(sc.name, name)
    _, robot, rec = scenario_recording(sc, name, ticks=_default_ticks(sc.n), excite=True)
    gen = generate_c(
        blocks,
        robot,
        precision=args.precision,
        prefix=prefix,
        recording=rec,
        source=f"scenario {sc.name}, variant {name}",
    )
    paths = write_files(gen.files, args.out, force=args.force, option="--out")
    if args.json:
        sys.stdout.write(
            json.dumps(
                {
                    "files": [str(p) for p in paths],
                    "scenario": sc.name,
                    "variant": name,
                    "controller": gen.description,
                    "prefix": gen.prefix,
                    "precision": gen.precision,
                    "n": gen.n,
                    "period_s": gen.period,
                    "inputs": list(gen.fields),
                    "reads_setpoint": gen.reads_setpoint,
                    "has_setpoint": gen.has_setpoint,
                    "state_bytes": gen.state_bytes,
                    "test_ticks": rec.ticks,
                }
            )
            + "\n"
        )
    else:
        sys.stdout.write("".join(f"{p}\n" for p in paths))
    return 0


def _coeffs(values, name: str) -> list:
    out = []
    for v in values:
        for part in str(v).replace(",", " ").split():
            try:
                x = float(part)
            except ValueError:
                raise ParameterError(name, v, "numbers, highest power of z first") from None
            if not math.isfinite(x):
                raise ParameterError(name, v, "finite numbers")
            out.append(x)
    if not out:
        raise ParameterError(name, values, "at least one coefficient")
    return out


def _filters_from_json(path: str, which, name: str) -> list:
    """``[(prefix, tf)]`` of the discrete filters of a design document
    (:class:`flexjoint.design.document.DesignDocument`, ``flexjoint design --json``)."""
    import control

    from flexjoint.design.document import DesignDocument

    # size and depth limits, the schema: one-line errors naming the field
    doc = DesignDocument.load(path, "--from-json")
    fields = which or [k for k in JSON_FILTERS if k in doc]
    if not fields:
        raise ParameterError(
            "--from-json",
            path,
            "a design with discrete filters (q_z, pn_inv_q_z, c_z): run flexjoint design with --ts",
        )
    out = []
    for k in fields:
        if k in _CONTINUOUS:
            raise ParameterError(
                f"--which {k}",
                "a continuous-time filter",
                "a discrete one (q_z, pn_inv_q_z, c_z): only discrete filters run on a controller",
            )
        if k not in JSON_FILTERS:
            raise ParameterError("--which", k, "q_z, pn_inv_q_z or c_z")
        if k not in doc:
            raise ParameterError(
                f"--which {k}", f"{path} without {k}", "a filter of the design (design with --ts)"
            )
        entry = doc[k]
        tf = control.tf(
            _coeffs(entry["num"], f"{k}.num"), _coeffs(entry["den"], f"{k}.den"), doc.ts
        )
        out.append((f"{name}_{JSON_FILTERS[k]}", tf))
    return out


def cmd_filter(args: Any) -> int:
    import control

    from flexjoint.export.c import (
        _check_precision,
        check_out_dir,
        check_prefix,
        generate_filter,
        write_files,
    )

    _check_precision(args.precision)
    check_prefix(args.name, "--name")
    check_out_dir(args.out, force=args.force, option="--out")
    direct = args.num is not None or args.den is not None or args.dt is not None
    if args.from_json is not None and direct:
        raise ParameterError("--from-json", args.from_json, "no --num/--den/--dt with it")
    if args.from_json is not None:
        filters = _filters_from_json(args.from_json, args.which, args.name)
    else:
        if args.which:
            raise ParameterError("--which", args.which[0], "--from-json FILE with it")
        for opt, v in (("--num", args.num), ("--den", args.den), ("--dt", args.dt)):
            if v is None:
                raise ParameterError(opt, None, "--num, --den and --dt (or --from-json FILE)")
        try:
            dt = float(args.dt)
        except ValueError:
            raise ParameterError("--dt", args.dt, "a sample period [s] > 0") from None
        if not (math.isfinite(dt) and dt > 0):
            raise ParameterError("--dt", args.dt, "a sample period [s] > 0")
        filters = [
            (args.name, control.tf(_coeffs(args.num, "--num"), _coeffs(args.den, "--den"), dt))
        ]
    files: dict = {}
    info = []
    for prefix, tf in filters:
        check_prefix(prefix, "--name")
        gen = generate_filter(tf, prefix, precision=args.precision)
        files.update(gen.files)
        info.append(
            {
                "prefix": gen.prefix,
                "filter": gen.description,
                "dt_s": gen.period,
                "state_bytes": gen.state_bytes,
            }
        )
    paths = write_files(files, args.out, force=args.force, option="--out")
    if args.json:
        sys.stdout.write(
            json.dumps(
                {"files": [str(p) for p in paths], "filters": info, "precision": args.precision}
            )
            + "\n"
        )
    else:
        sys.stdout.write("".join(f"{p}\n" for p in paths))
    return 0


def main(argv: list[str] | None = None) -> int:
    """``python -m flexjoint.export.cli c ...`` (the leading ``export`` is optional)."""
    from flexjoint.cli import main as flexjoint_main

    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] != "export":
        argv = ["export", *argv]
    return flexjoint_main(argv)


if __name__ == "__main__":
    sys.exit(main())
