"""``flexjoint design`` command line: ``qfilter`` and ``dob`` sub-commands.

The lead's top-level parser calls :func:`register` with its subparsers object
and then ``args.func(args)``, which returns the exit status (0 success, 2 bad
input; bad input prints exactly one line ``flexjoint design: error: ...`` on
stderr).  ``python -m flexjoint.design.cli design dob ...`` (or without the
leading ``design``) runs the same commands standalone.

Examples::

    flexjoint design qfilter --q binomial:3,1 --tau 0.2 --ts 0.01
    flexjoint design dob --num 0.095 --den 1 0 -5.57 --q binomial:2,0 --tau 0.2 \\
        --ts 0.01 --method zoh --json
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import types
import warnings
from collections.abc import Sequence
from typing import Any, NoReturn

import numpy as np

from flexjoint._util import add_command, one_line_error
from flexjoint.errors import FlexjointError, ParameterError, parse_coefficients


class _Lazy:
    """Module proxy: python-control is imported when a design command runs, not when
    ``flexjoint`` builds its parser."""

    def __init__(self, name: str):
        self._name = name

    def __getattr__(self, attr):
        import importlib

        return getattr(importlib.import_module(self._name), attr)


P = _Lazy("flexjoint.design._poly")
from ._common import DesignWarning  # noqa: E402  (after the lazy proxy P above)
from .specs import DOB_METHODS, KIM_ORDERS, METHODS, parse_q_spec  # noqa: E402

__all__ = ["register", "main", "build_parser"]

PROG = "flexjoint design"


def _one_line_error(self: argparse.ArgumentParser, message: str) -> NoReturn:
    one_line_error(PROG, message)


def _plot_formats() -> list[str]:
    from matplotlib.backend_bases import FigureCanvasBase

    return sorted(FigureCanvasBase.get_supported_filetypes())


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--q",
        required=True,
        metavar="SPEC",
        help="Q-filter: binomial:M,N | butterworth:N | kim:" + "|".join(KIM_ORDERS) + " | QMN",
    )
    p.add_argument("--tau", required=True, type=float, help="Q time constant [s]")
    p.add_argument("--ts", type=float, default=None, help="sampling period [s]")
    p.add_argument(
        "--method",
        default="zoh",
        help="discretisation: "
        + ", ".join(METHODS)
        + " (dob also: "
        + ", ".join(m for m in DOB_METHODS if m not in METHODS)
        + ")",
    )
    p.add_argument("--prewarp-hz", type=float, default=None, help="tustin prewarp frequency [Hz]")
    p.add_argument(
        "--bn", type=float, default=None, help="nominal inertia B_n [kg m^2] (kim family)"
    )
    p.add_argument(
        "--dn", type=float, default=None, help="nominal damping D_n [N m s/rad] (kim family)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE.png", default=None, help="save a Bode plot")
    p.add_argument("--force", action="store_true", help="--plot may replace any file")
    p.add_argument("--strict", action="store_true", help="treat design warnings as errors (exit 2)")


def _command(subparsers: Any, name: str, func: Any, doc: str) -> argparse.ArgumentParser:
    """:func:`flexjoint._util.add_command` whose parser's errors are one line under
    ``PROG`` (also when this module's :func:`build_parser` is the top parser)."""
    p = add_command(subparsers, name, func, doc)
    # a per-instance override of ArgumentParser.error (deliberate: one-line errors on this
    # parser only), which mypy's method-assign check flags as a general rule
    p.error = types.MethodType(_one_line_error, p)  # type: ignore[method-assign]
    return p


_DESIGN = """disturbance-observer design (Q-filters, DOB filters)

Disturbance-observer design: Q-filters and DOB filters.
"""
_QFILTER = """design a Q-filter and show its properties

Design a Q-filter; print Q(s), Q(z), bandwidth, and for the Kim & Chung family the inner
controller C(s).
"""
_DOB = """DOB filters Q and Pn^-1 Q for a nominal plant

Build, check and discretise the DOB filters for a nominal plant Pn = num/den
(coefficients highest power first).
"""


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``design`` sub-command (``qfilter``, ``dob``) to ``subparsers``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The object returned by ``parser.add_subparsers()``.

    Returns
    -------
    argparse.ArgumentParser
        The ``design`` parser.  Each leaf sets ``func``; ``args.func(args)``
        returns the exit status.

    References
    ----------
    docs/design.md (the command line); Python :mod:`argparse`.

    Examples
    --------
    >>> import argparse
    >>> top = argparse.ArgumentParser(prog="flexjoint")
    >>> _ = register(top.add_subparsers(dest="command"))
    >>> args = top.parse_args(["design", "qfilter", "--q", "Q20", "--tau", "0.2", "--json"])
    >>> args.func.__name__
    'cmd_qfilter'
    """
    design = _command(subparsers, "design", None, _DESIGN)
    sub = design.add_subparsers(dest="design_command", metavar="{qfilter,dob}")
    sub.required = True

    pq = _command(sub, "qfilter", cmd_qfilter, _QFILTER)
    _add_common(pq)

    pd = _command(sub, "dob", cmd_dob, _DOB)
    pd.add_argument("--num", nargs="+", required=True, help="numerator of Pn, highest power first")
    pd.add_argument(
        "--den", nargs="+", required=True, help="denominator of Pn, highest power first"
    )
    _add_common(pd)
    pd.add_argument(
        "--omega-convention",
        choices=("lee_jung", "physical"),
        default="lee_jung",
        help="natural frequency for the tau bound (default lee_jung: reproduces "
        "0.01 < tau < 1.13 s of Lee & Jung eq. 19)",
    )
    pd.add_argument(
        "--rule",
        choices=("period", "bandwidth"),
        default="period",
        help="tau upper bound: 1/f_n (period, Lee & Jung) or 1/omega_n",
    )
    pd.set_defaults(ts=None)
    return design


# --------------------------------------------------------------------------- #
def _emit(args: argparse.Namespace, result: Any, lines: list[str], caught: list) -> int:
    from .document import document_of

    messages = [str(w.message) for w in caught]
    for m in messages:
        sys.stderr.write(f"{PROG}: warning: {m}\n")
    if args.strict and messages:
        sys.stderr.write(f"{PROG}: error: {messages[0]} (--strict)\n")
        return 2
    if args.json:
        doc = document_of(result, messages, plot=args.plot or None)
        sys.stdout.write(doc.to_json())
    else:
        sys.stdout.write("\n".join(lines) + "\n")
    return 0


def _tf_line(label: str, sys_: Any, var: str) -> str:
    num, den = P.tf_coeffs(sys_)
    num, den = num / den[0], den / den[0]
    return f"{label:<14} ({P.fmt_poly(num, var)}) / ({P.fmt_poly(den, var)})"


def _run(func, args: argparse.Namespace) -> int:
    try:
        _check_args(args)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", DesignWarning)
            result, lines = func(args)
        caught = [w for w in caught if issubclass(w.category, DesignWarning)]
        return _emit(args, result, lines, caught)
    except (FlexjointError, ValueError, ZeroDivisionError, np.linalg.LinAlgError, OSError) as exc:
        text = " ".join(str(exc).split()) or type(exc).__name__
        sys.stderr.write(f"{PROG}: error: {text}\n")
        return 2


def _check_args(args: argparse.Namespace) -> None:
    """The options checked before any design work: ``--tau`` (in
    :data:`flexjoint.design.TAU_RANGE`), ``--ts``, ``--prewarp-hz``, ``--bn``, ``--dn``,
    ``--q`` and ``--method``, and the ``--plot`` file's folder and format."""
    from flexjoint.errors import check_choice, check_nonnegative, check_positive

    from ._common import check_tau

    parse_q_spec(args.q, name="--q")
    check_tau(args.tau, "--tau")
    if args.ts is not None:
        check_positive("--ts", args.ts, "s")
    methods = DOB_METHODS if hasattr(args, "num") else METHODS
    check_choice("--method", args.method, methods)
    if args.prewarp_hz is not None:
        check_positive("--prewarp-hz", args.prewarp_hz, "Hz")
    if args.bn is not None:
        check_positive("--bn", args.bn, "kg m^2")
    if args.dn is not None:
        check_nonnegative("--dn", args.dn, "N m s/rad")
    if args.plot:
        from flexjoint._io import check_output_file

        check_output_file(
            args.plot, mark=PLOT_MARK, force=args.force, option="--plot", suffixes=_plot_formats()
        )


def _kim_lines(k: Any) -> list[str]:
    """The text of ``c1`` and ``C0(z)`` (:class:`flexjoint.design.document.KimDiscrete`)."""
    lines = []
    if k.c1:
        lines.append(f"{'c1':<14} {k.c1:.6g} N m s/rad on the velocity error (C = c1 s + C0)")
    lines.append(_tf_line(f"{'C0' if k.c1 else 'C'}(z) {k.method}", k.C0z, "z"))
    return lines


def _qfilter(args: argparse.Namespace):
    from .document import _kim_params, design_qfilter

    bn, dn = _kim_params(args.bn, args.dn)
    r = design_qfilter(args.q, args.tau, args.ts, args.method, args.prewarp_hz, bn, dn)
    wb = r.bandwidth
    lines = [
        f"Q-filter {args.q}, tau = {args.tau:g} s",
        _tf_line("Q(s)", r.Q, "s"),
        f"{'Q(0)':<14} {r.dc_gain:.12g}",
        f"{'rel. degree':<14} {r.relative_degree}",
        f"{'rejection bw':<14} {wb:.6g} rad/s ({wb / (2 * math.pi):.6g} Hz, |1-Q| = -3 dB)",
    ]
    if r.C is not None:
        g = r.kim_gains
        lines.append(_tf_line("C(s)", r.C, "s"))
        if g.order == "3-1":
            lines.append(
                f"{'lead':<14} alpha = {g.alpha:.6g}, phi_max = {g.phi_max_deg:.4f} deg "
                f"at {g.omega_max:.6g} rad/s"
            )
    if r.ts is not None:
        lines.append(_tf_line(f"Q(z) {args.method}", r.Qz, "z"))
        if r.kim is not None:
            lines.extend(_kim_lines(r.kim))
    if args.plot:
        _save_bode(args, r.Q, None, f"{args.q}, tau = {args.tau:g} s", lines)
    return r, lines


#: the signature in the metadata of a ``--plot`` figure (PNG Software, else Creator)
PLOT_MARK = "flexjoint design --plot"


def _save_bode(args: argparse.Namespace, Q, Pn, title: str, lines: list) -> None:
    """Write the ``--plot`` Bode figure of Q (and Pn^-1 Q when Pn is given)."""
    from .plots import plot_bode

    fig = plot_bode(
        {args.q: Q},
        Pn,
        Ts=args.ts,
        method=args.method if args.method != "exact" else "zoh",
        title=title,
    )
    from flexjoint._io import atomic_write, check_output_file

    # an existing file is replaced only if it is such a plot (its metadata) or --force
    check_output_file(args.plot, mark=PLOT_MARK, force=args.force, option="--plot")
    fmt = os.path.splitext(args.plot)[1][1:].lower() or "png"
    meta = {"Software" if fmt == "png" else "Creator": PLOT_MARK}
    atomic_write(args.plot, lambda tmp: fig.savefig(tmp, dpi=110, format=fmt, metadata=meta))
    lines.append(f"plot written to {args.plot}")


def _dob(args: argparse.Namespace):
    from .document import design_dob

    if args.ts is None:
        raise ParameterError("--ts", None, "a sampling period [s] for the discrete DOB filters")
    expected = "numbers, highest power first (e.g. 1 0 -5.57)"
    num = parse_coefficients("--num", args.num, expected)
    den = parse_coefficients("--den", args.den, expected)
    r = design_dob(
        num,
        den,
        args.q,
        args.tau,
        args.ts,
        args.method,
        args.prewarp_hz,
        args.bn,
        args.dn,
        args.omega_convention,
        args.rule,
    )
    f, d, bounds, wb = r.filters, r.discrete, r.bounds, r.bandwidth
    upper = "inf" if math.isinf(bounds.upper) else f"{bounds.upper:.4g}"
    lines = [
        f"DOB for Pn = ({P.fmt_poly(np.array(num))}) / ({P.fmt_poly(np.array(den))}), "
        f"Q = {args.q}, tau = {args.tau:g} s, Ts = {args.ts:g} s, method = {args.method}",
        _tf_line("Q(s)", f.q, "s"),
        _tf_line("Pn^-1 Q(s)", f.pn_inv_q, "s"),
        _tf_line("Q(z)", d.q, "z"),
        _tf_line("Pn^-1 Q(z)", d.pn_inv_q, "z"),
        f"{'tau bounds':<14} {bounds.lower:.4g} < tau < {upper} s "
        f"(omega = {bounds.omega_n:.4g} rad/s, {args.omega_convention}, rule {args.rule})",
        f"{'rejection bw':<14} {wb:.6g} rad/s ({wb / (2 * math.pi):.6g} Hz, |1-Q| = -3 dB)",
    ]
    if r.improper:
        lines.insert(
            5,
            f"{'':<14} (Pn^-1 Q is improper: realised by backward Euler, i.e. it uses "
            "the measured velocity; Kim & Chung run C(z) instead)",
        )
    else:
        ng = r.noise
        lines.append(
            f"{'noise gain':<14} |Pn^-1 Q| peak {ng.torque_peak:.6g} N m/rad, "
            f"RMS {ng.torque_rms:.6g} N m per rad RMS white noise"
        )
    if r.kim is not None:
        lines.append(_tf_line("C(s)", r.kim.C, "s"))
        lines.extend(_kim_lines(r.kim))
    if args.plot:
        _save_bode(args, r.filters.q, r.Pn, f"DOB {args.q}, tau = {args.tau:g} s", lines)
    return r, lines


def cmd_qfilter(args: argparse.Namespace) -> int:
    """Run ``flexjoint design qfilter``; return the exit status.

    Prints ``Q(s)``, ``Q(0)``, the relative degree, the rejection bandwidth
    (``|1 - Q| = -3 dB``), with ``--ts`` the discrete ``Q(z)``, and for the Kim
    & Chung family the inner controller ``C(s)`` (Remarks 1-3) and, with ``--ts``,
    ``c1`` and ``C0(z)`` as the motor-DOB block runs them
    (:func:`flexjoint.design.dob.discretize_motor_dob`).

    Parameters
    ----------
    args : argparse.Namespace
        Parsed by the parser of :func:`register`.

    Returns
    -------
    int
        0, or 2 on bad input (one line on stderr).

    References
    ----------
    Lee & Jung eq. (13)-(16); Kim & Chung Remarks 1-3.

    Examples
    --------
    >>> import argparse
    >>> top = argparse.ArgumentParser(prog="flexjoint")
    >>> _ = register(top.add_subparsers())
    >>> cmd_qfilter(top.parse_args(["design", "qfilter", "--q", "Q20", "--tau", "0.2"]))
    Q-filter Q20, tau = 0.2 s
    Q(s)           (25) / (1 s^2 + 10 s + 25)
    Q(0)           1
    rel. degree    2
    rejection bw   2.01419 rad/s (0.320568 Hz, |1-Q| = -3 dB)
    0
    """
    return _run(_qfilter, args)


def cmd_dob(args: argparse.Namespace) -> int:
    """Run ``flexjoint design dob``; return the exit status.

    Builds ``Q`` and ``P_n^{-1} Q`` for ``P_n = num/den``, checks them,
    discretises them (``--method``, ``--ts``), reports Lee & Jung's time-
    constant bounds (eq. 17-19), the rejection bandwidth and noise gains, and
    with ``--json`` prints one object with ``q_s``, ``pn_inv_q_s``, ``q_z``,
    ``pn_inv_q_z`` (``{"num", "den"}``, ``den[0] = 1``), ``ss`` (the
    :func:`flexjoint.design.realization.to_discrete_ss` hand-off) and ``tau_bounds``.

    Parameters
    ----------
    args : argparse.Namespace

    Returns
    -------
    int
        0, or 2 on bad input.

    References
    ----------
    Lee & Jung eq. (12)-(23).

    Examples
    --------
    >>> import argparse, json, contextlib, io
    >>> top = argparse.ArgumentParser(prog="flexjoint")
    >>> _ = register(top.add_subparsers())
    >>> args = top.parse_args(["design", "dob", "--num", "0.095", "--den", "1", "0", "-5.57",
    ...                        "--q", "binomial:2,0", "--tau", "0.2", "--ts", "0.01", "--json"])
    >>> buf = io.StringIO()
    >>> with contextlib.redirect_stdout(buf):
    ...     rc = cmd_dob(args)
    >>> rc, [float(f"{x:.4g}") for x in json.loads(buf.getvalue())["pn_inv_q_z"]["num"]]
    (0, [263.2, -526.1, 262.8])
    """
    return _run(_dob, args)


def build_parser() -> argparse.ArgumentParser:
    """Standalone parser whose only command is ``design`` (for ``python -m``).

    Returns
    -------
    argparse.ArgumentParser

    References
    ----------
    docs/design.md (the command line).

    Examples
    --------
    >>> build_parser().parse_args(["design", "qfilter", "--q", "Q31", "--tau", "0.2"]).tau
    0.2
    """
    parser = argparse.ArgumentParser(prog="flexjoint")
    # a per-instance override of ArgumentParser.error (deliberate: one-line errors on this
    # parser only), which mypy's method-assign check flags as a general rule
    parser.error = types.MethodType(_one_line_error, parser)  # type: ignore[method-assign]
    sub = parser.add_subparsers(dest="command")
    sub.required = True
    register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: ``python -m flexjoint.design.cli [design] {qfilter,dob} ...``.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments (default ``sys.argv[1:]``); a leading ``design`` is optional.

    Returns
    -------
    int
        Exit status.

    References
    ----------
    docs/design.md (the command line).

    Examples
    --------
    >>> import contextlib, io
    >>> with contextlib.redirect_stderr(io.StringIO()) as err:
    ...     main(["dob", "--num", "1", "--den", "1", "0", "0", "--q", "Q10", "--tau", "0.1", "--ts", "0.01"])
    2
    >>> err.getvalue().split(":")[:2]
    ['flexjoint design', ' error']
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] != "design":
        argv = ["design"] + argv
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
