"""C99 code generation for the controller blocks and the discrete filters of flexjoint.

:func:`export_c` writes, for one controller (a wrapper and what it wraps count as one),

* ``P.h``: the sampling period and every parameter as ``#define`` constants, the input
  and state structs, ``P_init``, ``P_reset``, ``P_step`` (and ``P_motor_setpoint`` when
  the controller takes an outer set-point), the simulator adapter ``P_sim_*``;
* ``P.c``: the core's control-law kernels (``cpp/kernels``) verbatim, the parameter
  initialisers of the blocks (the numbers their specs lower to) and the glue that calls
  the kernels in the native blocks' order, so that in double precision it reproduces the
  native block's command tick by tick;
* ``P_test.c``: a test-vector program (inputs recorded from the native block in a
  closed-loop run -> the native block's commands); exit status 0 when they agree.

:func:`export_filter` writes a discrete filter of :mod:`flexjoint.design` as a cascade of
biquads (second-order sections).  The generated code uses no heap and no globals (the
parameters are constants; tables are ``static const`` inside functions) and includes
only ``<math.h>`` and ``<stddef.h>``.  See ``docs/export.md``.
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from flexjoint._io import check_output_dir, output_dir
from flexjoint.errors import ParameterError
from flexjoint.export.ir import SS, Node, lower, split_outer
from flexjoint.export.vectors import BUS_FIELDS, Recording, bus_index, bus_offset, record

__all__ = [
    "export_c",
    "export_filter",
    "PRECISIONS",
    "generate_c",
    "generate_filter",
    "TEST_RTOL",
    "check_prefix",
    "comment_safe",
]

PRECISIONS = ("double", "float")
#: tolerance of the test-vector programs: |u - u_ref| <= rtol * max(1, max_k |u_ref|) per
#: joint (double: the native arithmetic reproduced; float: single-precision rounding
#: accumulated over the recorded ticks)
TEST_RTOL = {"double": 1e-12, "float": 5e-3}
#: the same for the filters: the biquad cascade is another realisation than the core's
#: state-space recursion the expected outputs come from, so they differ by rounding
FILTER_RTOL = {"double": 1e-9, "float": 5e-3}
#: ticks of recorded test vectors (fewer for many joints, to keep P_test.c small)
_TEST_VALUES = 14000

_C_KEYWORDS = {
    "auto",
    "break",
    "case",
    "char",
    "const",
    "continue",
    "default",
    "do",
    "double",
    "else",
    "enum",
    "extern",
    "float",
    "for",
    "goto",
    "if",
    "inline",
    "int",
    "long",
    "register",
    "restrict",
    "return",
    "short",
    "signed",
    "sizeof",
    "static",
    "struct",
    "switch",
    "typedef",
    "union",
    "unsigned",
    "void",
    "volatile",
    "while",
    "main",
}


#: the headers of the C standard library (C89 to C23): a prefix with one of these names
#: (any case: a case-insensitive file system finds ``Math.h`` for ``<math.h>``) would
#: write a ``P.h`` that ``#include <math.h>`` can pick up instead of the library's
_C_HEADERS = {
    "assert",
    "complex",
    "ctype",
    "errno",
    "fenv",
    "float",
    "inttypes",
    "iso646",
    "limits",
    "locale",
    "math",
    "setjmp",
    "signal",
    "stdalign",
    "stdarg",
    "stdatomic",
    "stdbit",
    "stdbool",
    "stdckdint",
    "stddef",
    "stdint",
    "stdio",
    "stdlib",
    "stdnoreturn",
    "string",
    "tgmath",
    "threads",
    "time",
    "uchar",
    "wchar",
    "wctype",
}
#: prefixes whose generated names fall into a name space the C standard reserves: C11's
#: ``atomic_``, ``memory_order_`` (<stdatomic.h>), ``cnd_``, ``mtx_``, ``thrd_``, ``tss_``
#: (<threads.h>) followed by a lower-case letter (``mtx_init`` is one of them), and the
#: macros ``FE_``, ``LC_``, ``SIG_`` followed by an upper-case letter (<fenv.h>,
#: <locale.h>, <signal.h>: ``FE_N`` of a prefix ``fe``)
_C_RESERVED = {"atomic", "memory_order", "cnd", "mtx", "thrd", "tss", "fe", "lc", "sig"}


def check_prefix(prefix: Any, name: str = "prefix") -> str:
    """A C identifier for the generated names (``P_step``, ``P_STATE``...) and files
    (``P.h``, ``P.c``): not a C keyword, not the name of a standard C header, not a name
    space the standard reserves, no double or trailing underscore (``P__x`` is reserved
    in C++, where ``P.h`` is included too)."""
    ok = isinstance(prefix, str) and re.fullmatch(r"[A-Za-z][A-Za-z0-9_]{0,39}", prefix)
    if not ok or prefix.lower() in _C_KEYWORDS or "__" in prefix or prefix.endswith("_"):
        raise ParameterError(
            name,
            prefix,
            "a C identifier: a letter, then up to 39 letters, "
            "digits or single underscores, not ending in one (not a C keyword)",
        )
    low = prefix.lower()
    if low in _C_HEADERS:
        raise ParameterError(
            name,
            prefix,
            f"a name that is not a standard C header's (<{low}.h> would find "
            f"the generated {low}.h)",
        )
    if low in _C_RESERVED:
        raise ParameterError(
            name,
            prefix,
            f"a name outside the name spaces the C standard reserves ({low}_... is one)",
        )
    if low == "fj" or low.startswith("fj_"):
        raise ParameterError(
            name,
            prefix,
            "a name outside fj_..., the names of flexjoint's kernels the generated code embeds",
        )
    return prefix


def comment_safe(text: Any) -> str:
    """``text`` made safe inside a C block comment, on one line: line breaks and other
    unprintable characters become spaces, ``*/`` and ``/*`` are split (``* /``), a
    backslash becomes ``/`` (a backslash before a line break joins two lines) and ``??``
    is split (``??/`` is a backslash under -std=c99's trigraphs).  Every string the
    generators put in a comment goes through here, the user's ``source`` and block
    names included."""
    s = "".join(c if c.isprintable() else " " for c in str(text)).replace("\\", "/")
    while "*/" in s or "/*" in s or "??" in s:
        s = s.replace("*/", "* /").replace("/*", "/ *").replace("??", "? ?")
    return s


def _check_precision(precision: Any) -> str:
    if precision not in PRECISIONS:
        raise ParameterError("precision", precision, "'double' or 'float'")
    return precision


# ---------------------------------------------------------------------------------------
# Literals, names
# ---------------------------------------------------------------------------------------
class _Lang:
    """Type, literals and math functions of one precision."""

    def __init__(self, p: str, precision: str):
        self.p, self.P = p.lower(), p.upper()
        self.single = precision == "float"
        self.real = f"{self.p}_real"

    def lit(self, x: float) -> str:
        """A literal that parses to exactly ``x`` (double) or ``float(x)`` (float)."""
        x = float(x)
        if not np.isfinite(x):
            raise ParameterError("parameter", x, "a finite number")
        text = str(np.float32(x)) if self.single else repr(x)
        if "e" not in text and "." not in text:
            text += ".0"
        if self.single:
            text += "f"
        return f"({text})" if text.startswith("-") else text

    def fn(self, name: str) -> str:
        return name + "f" if self.single else name


def _kind(kind: str) -> Any:
    """The template entry of a block kind, ``templates/kinds/<kind>.c.j2``, as a module:
    ``short`` (the tag of its generated names), ``law`` (one line for the header),
    ``units`` (``(parameter, unit, meaning)`` per parameter, for the header) and the macro
    ``step(e, node, tag, fname, r, N, z)`` that writes its static step function (the
    friction compensations: ``pre`` and ``post`` around the law of their block)."""
    return _templates().get_template(f"kinds/{kind}.c.j2").module


# ---------------------------------------------------------------------------------------
# The emitter
# ---------------------------------------------------------------------------------------
class _Emitter:
    """The generic half of the generated glue: literals, named constants, the state table
    and the per-joint tables of the kernels' parameters.  The per-kind half, the state
    fields, the parameter initialiser and the kernel call of each block, is a template
    entry, ``templates/kinds/<kind>.c.j2``, rendered by :meth:`emit` with this emitter as
    ``e`` (its methods record the constants, state fields, inputs and kernels the entry
    uses, in the order it calls them)."""

    def __init__(self, lang: _Lang, n: int, Ts: float):
        self.L, self.n, self.Ts = lang, n, Ts
        self.p, self.P, self.real = lang.p, lang.P, lang.real
        self.macros: list = []  # (name, value text, comment)
        self.state: list = []  # (ctype, name, dims, comment)
        self.reset: list = []  # statements
        self.funcs: list = []  # static function texts, in dependency order
        self.fields: set = {"theta", "dtheta"}
        self.doc: list = []  # comment lines of the parameter listing
        self.kernels: set = set()  # the kernels (cpp/kernels) the code calls

    # -- what a template entry records ----------------------------------------------------
    def use(self, *kernels: str) -> None:
        """The entry calls these kernels (embedded verbatim, with their includes)."""
        self.kernels |= set(kernels)

    def need(self, *fields: str) -> None:
        """The entry reads these input fields."""
        self.fields |= set(fields)

    def lit(self, x) -> str:
        return self.L.lit(x)

    def f(self, name: str) -> str:
        return self.L.fn(name)

    def macro(self, name: str, value: float, comment: str = "") -> str:
        full = f"{self.P}_{name.upper()}"
        self.macros.append((full, self.lit(value), comment))
        return full

    def joint_macros(
        self, tag: str, key: str, values: Sequence[float], unit: str, meaning: str
    ) -> list:
        names = []
        for j, v in enumerate(values):
            names.append(
                self.macro(
                    f"{tag}_{_safe(key)}_{j}",
                    v,
                    f"{key}[{j}] [{unit}]" + (f" {meaning}" if meaning else ""),
                )
            )
        return names

    def state_field(self, ctype: str, name: str, dims: tuple, comment: str, zero: str) -> str:
        """A field of the state struct (reset to ``zero``); returns ``s->name``."""
        self.state.append((ctype, name, dims, comment))
        if not dims:
            self.reset.append(f"s->{name} = {zero};")
        elif len(dims) == 1:
            self.reset.append(f"for (i = 0; i < {dims[0]}; ++i) s->{name}[i] = {zero};")
        else:
            raise ValueError(dims)
        return f"s->{name}"

    def filter_states(self, prefix: str, orders: Sequence[int], what: str) -> list:
        """One state array per joint of a filter of these orders (``NULL`` for order 0)."""
        z = self.lit(0.0)
        return [
            self.state_field(self.real, f"{prefix}{j}", (str(m),), f"state of {what}, joint {j}", z)
            if m
            else "NULL"
            for j, m in enumerate(orders)
        ]

    @staticmethod
    def orders(filters: Sequence) -> list:
        """The state sizes of per-joint filters: an :class:`SS`'s order, or two per
        second-order section."""
        return [f.order if isinstance(f, SS) else 2 * len(f) for f in filters]

    @staticmethod
    def scratch(filters: Sequence) -> int:
        """The size of the fj_dss scratch array for these filters (at least 1)."""
        return max([1] + [f.order for f in filters])

    def per_joint(self, pattern: str) -> list:
        """``pattern % {"j": j}`` for every joint."""
        return [pattern % {"j": j} for j in range(self.n)]

    def head(self, fname: str) -> str:
        r, p = self.real, self.p
        return (
            f"static void {fname}({p}_state *s, const {p}_input *in, const {r} *theta,\n"
            f"    const {r} *dtheta, {r} *u)\n{{\n"
            f"    (void)s;\n    (void)in;\n    (void)theta;\n    (void)dtheta;\n"
        )

    # -- parameter tables ---------------------------------------------------------------
    def params(self, node: Node, tag: str) -> dict:
        """The named constants of ``node.params`` (one per joint): key -> macro names."""
        out = {}
        docs = {k: (u, m) for k, u, m in _kind(node.kind).units}
        for key, values in node.params.items():
            unit, meaning = docs.get(key, ("", ""))
            out[key] = self.joint_macros(tag, key, values, unit, meaning)
        return out

    def par_table(self, ctype: str, mp: dict, keys: tuple, name: str = "par") -> str:
        """``static const ctype name[N] = {...}``: a kernel's parameters per joint."""
        rows = ", ".join("{" + ", ".join(mp[k][j] for k in keys) + "}" for j in range(self.n))
        return f"    static const {ctype} {name}[{self.P}_N] = {{{rows}}};"

    def ss_macros(self, tag: str, ss: SS, what: str) -> dict:
        m = ss.order
        names = {
            "A": [
                [self.macro(f"{tag}_A{i}{j}", ss.A[i][j], f"{what}: A[{i}][{j}]") for j in range(m)]
                for i in range(m)
            ],
            "B": [self.macro(f"{tag}_B{i}", ss.B[i], f"{what}: B[{i}]") for i in range(m)],
            "C": [self.macro(f"{tag}_C{i}", ss.C[i], f"{what}: C[{i}]") for i in range(m)],
            "D": self.macro(f"{tag}_D", ss.D, f"{what}: D"),
        }
        return names

    def dss_table(self, tag: str, name: str, filters: list, what: str) -> str:
        """``static const fj_dss {name}[N]``: the kernel parameters of one filter per
        joint (their numbers as macros), as lines of a function body."""
        lines, init = [], []
        for j, ss in enumerate(filters):
            names = self.ss_macros(f"{tag}_{what}_{j}", ss, f"{what}(z) of joint {j}")
            m = ss.order
            if m:
                flat = [names["A"][i][k] for i in range(m) for k in range(m)]
                for key, vals in (("A", flat), ("B", names["B"]), ("C", names["C"])):
                    lines.append(
                        f"    static const fj_real {name}_{key}{j}[{len(vals)}] = "
                        f"{{{', '.join(vals)}}};"
                    )
                init.append(f"{{{m}, {name}_A{j}, {name}_B{j}, {name}_C{j}, {names['D']}}}")
            else:
                init.append(f"{{0, NULL, NULL, NULL, {names['D']}}}")
        lines.append(f"    static const fj_dss {name}[{self.P}_N] = {{{', '.join(init)}}};")
        return "\n".join(lines)

    def sos_table(self, tag: str, name: str, filters: list, what: str) -> str:
        """``static const fj_sos {name}[N]``: one cascade of second-order sections per
        joint (rows ``b0, b1, b2, a1, a2``; the numbers as macros), as lines of a
        function body."""
        lines, init = [], []
        for j, rows in enumerate(filters):
            vals = [
                self.macro(
                    f"{tag}_{what}_{j}_S{k}_{c}", v, f"{what}(z) of joint {j}: section {k} {c}"
                )
                for k, row in enumerate(rows)
                for c, v in zip(("B0", "B1", "B2", "A1", "A2"), row)
            ]
            lines.append(
                f"    static const fj_real {name}_c{j}[{len(vals)}] = {{{', '.join(vals)}}};"
            )
            init.append(f"{{{len(rows)}, {name}_c{j}}}")
        lines.append(f"    static const fj_sos {name}[{self.P}_N] = {{{', '.join(init)}}};")
        return "\n".join(lines)

    # -- blocks -------------------------------------------------------------------------
    @staticmethod
    def child_tag(node: Node, path: str) -> str:
        """The tag of ``node``'s names (``dob_pd``: the PD inside the DOB)."""
        short = _kind(node.kind).short
        return f"{path}_{short}" if path else short

    def document(self, node: Node, path: str) -> str:
        """List ``node`` in the header's parameter comment; returns its tag."""
        tag = self.child_tag(node, path)
        self.doc.append((tag, node))
        return tag

    @staticmethod
    def wrapped(node: Node) -> Node:
        if node.inner is None:
            raise ValueError(f"{node.kind}: no wrapped block")
        return node.inner

    def emit(self, node: Node, path: str) -> str:
        """The static step function of ``node`` from its template entry
        ``templates/kinds/<kind>.c.j2`` (the macro ``step``; a wrapper's entry emits its
        wrapped block first); returns the function's name."""
        tag = self.document(node, path)
        fname = f"{self.p}_{tag}_step"
        text = str(
            _kind(node.kind).step(self, node, tag, fname, self.real, f"{self.P}_N", self.lit(0.0))
        )
        self.funcs.append(text[:-1] if text.endswith("\n") else text)
        return fname


def _safe(key: str) -> str:
    return re.sub(r"[^A-Za-z0-9]", "", key)


# ---------------------------------------------------------------------------------------
# Rendering
# ---------------------------------------------------------------------------------------
@dataclass
class Generated:
    """The text of the generated files and what describes them."""

    files: dict  # file name -> text
    prefix: str
    n: int
    period: float
    precision: str
    fields: tuple  # the input struct's fields, in bus order
    state_bytes: int  # sizeof(state) on an LP64 / AAPCS target (checked by the tests)
    description: str
    #: the controller reads a motor-level set-point: its input has ``has_setpoint`` and
    #: the header declares ``P_motor_setpoint``
    reads_setpoint: bool = False
    #: an outer loop before the generated block writes that set-point (what the native
    #: block learns from ``Block::connect``; the simulated bus's has_setpoint is 1)
    has_setpoint: bool = False


def _state_bytes(state: list, precision: str) -> int:
    """sizeof the state struct (real = 8 or 4 bytes, int = 4; natural alignment)."""
    rs = 4 if precision == "float" else 8
    if not state:  # struct { int unused; }
        return 4
    off, align = 0, 4
    for ctype, _, dims, _ in state:
        size = 4 if ctype == "int" else rs
        count = 1
        for d in dims:
            count *= int(d) if d.isdigit() else 0
        align = max(align, size)
        off = (off + size - 1) // size * size + size * count
    return (off + align - 1) // align * align


def _dims(e: _Emitter, dims: tuple) -> tuple:
    return tuple(str(e.n) if d == f"{e.P}_N" else d for d in dims)


def _describe(node: Node) -> str:
    """``motor_dob(motor_pd)``, ``cascade_inner+friction_observer``."""
    name = node.name + (f"+{node.friction.kind}" if node.friction is not None else "")
    if node.inner is None:
        return name
    return f"{name}({_describe(node.inner)})"


def generate_c(
    controller: Any,
    robot,
    *,
    precision: str = "double",
    prefix: str | None = None,
    h: float | None = None,
    recording: Recording | None = None,
    source: str = "",
    ticks: int | None = None,
) -> Generated:
    """The generated files of :func:`export_c` as text (nothing written)."""
    from flexjoint import __version__
    from flexjoint.sim.simulate import expand_controllers

    precision = _check_precision(precision)
    if prefix is not None:
        check_prefix(prefix)
    blocks = expand_controllers(controller, robot)
    outer, block = split_outer(blocks, robot)
    if prefix is None:
        prefix = re.sub(r"_+", "_", re.sub(r"[^A-Za-z0-9_]", "_", block.name)).strip("_")
        prefix = prefix if re.match(r"[A-Za-z]", prefix or "") else "controller"
        try:
            check_prefix(prefix)
        except ParameterError as err:
            raise ParameterError(
                "prefix",
                prefix,
                f"{err.expected}; it comes from the block name {block.name!r}: pass prefix=",
            ) from None
    prefix = check_prefix(prefix)
    n = robot.n
    lower(block, robot, 1.0 / float(block.rate_hz), outer)  # refuse early, before running
    if recording is None:
        recording = record(
            blocks, len(blocks) - 1, robot, ticks=_default_ticks(n) if ticks is None else ticks, h=h
        )
    Ts = recording.period
    node = lower(block, robot, Ts, outer)
    lang = _Lang(prefix, precision)
    e = _Emitter(lang, n, Ts)
    top = e.emit(node, "")
    has_sp = "theta_d" in e.fields
    fields = tuple(f for f in BUS_FIELDS if f in e.fields)
    K = [float(d.K) for d in robot.drives]
    files = {}
    desc = _describe(node)
    c_text = _source(e, lang, top, fields, has_sp, K, Ts)
    code = re.sub(r"/\*.*?\*/", " ", c_text, flags=re.S)  # the macros the code reads
    used = set(re.findall(r"\b[A-Z][A-Z0-9_]*\b", code))
    files[f"{lang.p}.h"] = _header(
        e, lang, node, fields, has_sp, K, precision, Ts, desc, source, __version__, outer, used
    )
    files[f"{lang.p}.c"] = c_text
    files[f"{lang.p}_test.c"] = _test_program(lang, n, fields, recording, precision, desc)
    return Generated(
        files=files,
        prefix=lang.p,
        n=n,
        period=Ts,
        precision=precision,
        fields=fields,
        state_bytes=_state_bytes([(c, nm, _dims(e, d), cm) for c, nm, d, cm in e.state], precision),
        description=desc,
        reads_setpoint=has_sp,
        has_setpoint=outer is not None,
    )


def _default_ticks(n: int) -> int:
    fields = 2 + 9 * n
    return int(max(64, min(400, _TEST_VALUES // fields)))


#: the input struct's fields, documented
_FIELD_DOC = {
    "theta": "motor angle [rad]",
    "dtheta": "motor velocity [rad/s]",
    "q": "link angle [rad]",
    "dq": "link velocity [rad/s]",
    "tau_s": "joint torque [Nm]",
    "dtau_s": "joint torque rate [Nm/s]",
    "q_d": "link reference [rad]",
    "dq_d": "its velocity [rad/s]",
    "ddq_d": "its acceleration [rad/s^2]",
    "theta_d": "motor set-point [rad]",
    "dtheta_d": "its velocity [rad/s]",
    "ddtheta_d": "its acceleration [rad/s^2]",
    "tau_d": "joint-torque set-point [Nm]",
    "dtau_d": "its rate [Nm/s]",
}


def _header(
    e: _Emitter,
    lang: _Lang,
    node: Node,
    fields: tuple,
    has_sp: bool,
    K: list,
    precision: str,
    Ts: float,
    desc: str,
    source: str,
    version: str,
    outer,
    used: set,
) -> str:
    p, r = lang.p, lang.real
    doc = []
    for tag, nd in e.doc:
        entry = _kind(nd.kind)
        doc.append(f"{nd.name} [{tag}]: {entry.law}")
        for k, v in nd.opts.items():
            if k == "estimated":
                continue  # shown as feedback
            if isinstance(v, tuple):
                doc.append(f"    {k} = {', '.join(map(str, v))}")
            elif k != "gravity":
                doc.append(f"    {k} = {v}")
            else:
                doc.append(f"    gravity model: {v}")
        for k, v in nd.doc.items():
            if v is not None:
                doc.append(f"    {k}: {v}")
        for k, unit, meaning in entry.units:
            if k in nd.params:
                vals = ", ".join(f"{x:.10g}" for x in nd.params[k])
                doc.append(f"    {k} [{unit}] = {vals}" + (f"  ({meaning})" if meaning else ""))
    outer_note = ""
    if outer is not None:
        outer_note = (
            f"Outer loop ({outer.name}, {outer.rate_hz:g} Hz): not generated "
            "(it needs the robot's M, C, g).  Your dynamics code computes tau_d, dtau_d, "
            f"ddtau_d at the outer rate and calls {p}_motor_setpoint() for each joint "
            "(Bus::write_motor_setpoint).  The set-point is held between outer ticks"
            + (
                " and extrapolated to first order over them."
                if "phase" in "".join(s[1] for s in e.state)
                else "."
            )
        )
    text = _render(
        "controller.h.j2",
        p=p,
        P=lang.P,
        r=r,
        version=version,
        desc=comment_safe(desc),
        source_note=comment_safe(f", from {source}") if source else "",
        Ts_repr=repr(Ts),
        Ts_lit=lang.lit(Ts),
        rate=f"{1.0 / Ts:.6g}",
        n=e.n,
        precision=precision,
        doc=[comment_safe(d) for d in doc],
        outer_note=comment_safe(outer_note),
        has_sp=has_sp,
        K=[lang.lit(k) for k in K] if has_sp else [],
        macros=[m for m in e.macros if m[0] in used],
        doc_macros=[m for m in e.macros if m[0] not in used],
        ctype="float" if lang.single else "double",
        fields=[(f, _FIELD_DOC[f]) for f in fields],
        state=[
            (r if ctype == r else ctype, name, "".join(f"[{x}]" for x in dims), comment)
            for ctype, name, dims, comment in e.state
        ],
    )
    return "\n".join(_wrap_comment(text.split("\n")))


def _braced(items: Sequence[str]) -> str:
    """A C initialiser ``{a, b, c}`` of the items."""
    return "{" + ", ".join(items) + "}"


def _inline(comment: str) -> str:
    """`` /* comment */`` after a line of code, the text made safe (:func:`comment_safe`)."""
    return f" /* {comment_safe(comment)} */"


def _wrap_comment(lines: list, width: int = 96) -> list:
    """The leading comment block (``/* first``, `` * text`` lines, `` */``) made safe
    (:func:`comment_safe` on every line's text) and its long lines wrapped (continuations
    indented); the lines after it unchanged."""
    import textwrap

    out: list = []
    in_comment = True
    for k, ln in enumerate(lines):
        if in_comment and ln == " */":
            in_comment = False
        elif in_comment:
            if k == 0:
                if not ln.startswith("/* "):
                    raise ValueError(ln)
                ln = "/* " + comment_safe(ln[3:])
            elif ln == " *" or ln.startswith(" * "):
                ln = (" * " + comment_safe(ln[3:])).rstrip()
            else:
                raise ValueError(ln)
        if not in_comment or len(ln) <= width or not ln.startswith(" * "):
            out.append(ln)
            continue
        body = ln[3:]
        indent = " " * (len(body) - len(body.lstrip()) + 4)
        out += [
            " * " + t
            for t in textwrap.wrap(
                body, width - 3, subsequent_indent=indent, break_on_hyphens=False
            )
        ]
    return out


def _source(
    e: _Emitter, lang: _Lang, top: str, fields: tuple, has_sp: bool, K: list, Ts: float
) -> str:
    p, P = lang.p, lang.P
    kernels = ""
    if e.kernels:
        from flexjoint.export.kernels import embedded

        kernels = embedded(e.kernels)
    setpoint, used = [], set()
    for f, expr in (
        ("tau_d", "tau_d"),
        ("dtau_d", "dtau_d"),
        ("theta_d", "q_d + tau_d / K[i]"),
        ("dtheta_d", "dq_d + dtau_d / K[i]"),
        ("ddtheta_d", "ddq_d + ddtau_d / K[i]"),
        ("q_d", "q_d"),
        ("dq_d", "dq_d"),
        ("ddq_d", "ddq_d"),
    ):
        if f in fields:
            setpoint.append((f, expr))
            used |= set(re.findall(r"[a-z_]+", expr))
    return _render(
        "controller.c.j2",
        p=p,
        P=P,
        r=lang.real,
        single=lang.single,
        kernels=kernels,
        funcs=e.funcs,
        state=e.state,
        reset=e.reset,
        reset_loops=any(x.startswith("for ") for x in e.reset),
        top=top,
        has_sp=has_sp,
        K_names=", ".join(f"{P}_K_{j}" for j in range(e.n)),
        setpoint=setpoint,
        setpoint_unused=[
            a for a in ("q_d", "dq_d", "ddq_d", "tau_d", "dtau_d", "ddtau_d") if a not in used
        ],
        bus_fields=[(f, *bus_offset(f)) for f in fields],  # the core's bus layout
        sp_at=bus_offset("has_setpoint")[0],
        sp_per=bus_offset("has_setpoint")[1],
    )


def _render(template: str, **values: Any) -> str:
    """A file skeleton of ``templates/`` filled with ``values`` (C text: no escaping;
    every string that reaches a comment is passed through :func:`comment_safe` by the
    caller (the ``inline`` filter does it for end-of-line comments), every name has been
    checked by :func:`check_prefix`)."""
    return _templates().get_template(template).render(**values)


_TEMPLATES: Any = None


def _templates() -> Any:
    global _TEMPLATES
    if _TEMPLATES is None:
        import jinja2

        _TEMPLATES = jinja2.Environment(
            loader=jinja2.FileSystemLoader(str(Path(__file__).parent / "templates")),
            extensions=["jinja2.ext.do"],
            autoescape=False,  # C, not HTML
            trim_blocks=True,
            lstrip_blocks=True,
            keep_trailing_newline=True,
            undefined=jinja2.StrictUndefined,
        )
        _TEMPLATES.filters["inline"] = _inline
        _TEMPLATES.filters["braced"] = _braced
    return _TEMPLATES


def _c_double(x: float) -> str:
    t = repr(float(x))
    return t if ("e" in t or "." in t or "n" in t) else t + ".0"


def _test_program(
    lang: _Lang, n: int, fields: tuple, rec: Recording, precision: str, desc: str
) -> str:
    has_sp = "theta_d" in fields
    cols = [(f, j) for f in fields for j in range(n)]
    rtol = TEST_RTOL[precision]
    peak = np.maximum(1.0, np.max(np.abs(rec.u), axis=0))
    inputs = []
    for k in range(rec.ticks):
        vals = [rec.bus[k, bus_index(f, j, n)] for f, j in cols]
        if has_sp:
            vals.append(rec.bus[k, bus_index("has_setpoint", 0, n)])
        inputs.append(", ".join(_c_double(v) for v in vals))
    text = _render(
        "controller_test.c.j2",
        p=lang.p,
        P=lang.P,
        r=lang.real,
        desc=comment_safe(desc),
        T=rec.ticks,
        NC=len(cols) + (1 if has_sp else 0),
        ncols=len(cols),
        rtol=repr(rtol),
        rtol_g=f"{rtol:g}",
        precision=precision,
        columns=", ".join(f"{f}[{j}]" for f, j in cols) + (", has_setpoint" if has_sp else ""),
        inputs=inputs,
        uref=[", ".join(_c_double(v) for v in rec.u[k]) for k in range(rec.ticks)],
        peak=", ".join(_c_double(v) for v in peak),
        fields=fields,
        has_sp=has_sp,
    )
    return "\n".join(_wrap_comment(text.split("\n")))


# ---------------------------------------------------------------------------------------
# Filters as biquad cascades
# ---------------------------------------------------------------------------------------
def _sos(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    """Second-order sections ``[b0, b1, b2, 1, a1, a2]`` (powers of z^-1) of ``num(z) /
    den(z)`` by the design layer's :func:`flexjoint.design.realization.to_sos` (which keeps the
    delay of a strictly proper filter), checked here against the impulse response of
    ``num / den`` before any code is written from them."""
    import control
    import scipy.signal as ss

    from flexjoint.design.realization import to_sos

    num = np.asarray(num, float) / den[0]
    den = np.asarray(den, float) / den[0]
    sos = np.atleast_2d(to_sos(control.tf(num, den, 1.0)))
    impulse = np.zeros(64)
    impulse[0] = 1.0
    want = ss.lfilter(np.concatenate([np.zeros(len(den) - len(num)), num]), den, impulse)
    got = ss.sosfilt(sos, impulse)
    if not np.allclose(got, want, rtol=1e-8, atol=1e-10 * max(1.0, np.max(np.abs(want)))):
        raise RuntimeError("second-order sections do not reproduce the filter")
    return sos


def generate_filter(tf: Any, name: str, *, precision: str = "double") -> Generated:
    """The files of :func:`export_filter` as text."""
    import control

    from flexjoint import __version__, _core
    from flexjoint.design._poly import tf_parts, tf_repr
    from flexjoint.design.realization import to_discrete_ss

    precision = _check_precision(precision)
    prefix = check_prefix(name, "name")
    if not isinstance(tf, (control.TransferFunction, control.StateSpace)):
        raise ParameterError(prefix, tf, "a discrete control.TransferFunction")
    num, den, dt = tf_parts(tf, prefix)
    if dt is True:
        raise ParameterError(
            prefix,
            tf_repr(tf),
            "a discrete filter with a given sample period (dt = True is unspecified)",
        )
    if not dt:
        raise ParameterError(
            prefix,
            tf_repr(tf),
            "a discrete filter (dt > 0): a continuous "
            "one is discretised first, e.g. "
            "flexjoint.design.discretize",
        )
    if len(num) > len(den):
        raise ParameterError(
            prefix, tf_repr(tf), "a proper (causal) discrete filter: deg num <= deg den"
        )
    sysd = control.tf(num, den, dt)
    sos = _sos(num, den)
    lang = _Lang(prefix, precision)
    p, P, r = lang.p, lang.P, lang.real
    S = sos.shape[0]
    # expected outputs: the core's own recursion (DiscreteSS of to_discrete_ss)
    k = np.arange(400)
    x = np.sin(0.05 * k) + 0.5 * np.sign(np.sin(0.013 * k + 0.3)) + 0.2 * np.cos(0.7 * k + 1.0)
    if len(den) == 1:
        y = float(num[0] / den[0]) * x
    else:
        A, B, C, D = to_discrete_ss(sysd)
        f = _core.DiscreteSS(
            np.asarray(A, float),
            np.asarray(B, float).ravel(),
            np.asarray(C, float).ravel(),
            float(np.asarray(D).ravel()[0]),
        )
        y = np.asarray(f.filter(x))
    macros = []
    for s in range(S):
        for col, key in ((0, "B0"), (1, "B1"), (2, "B2"), (4, "A1"), (5, "A2")):
            macros.append((f"{P}_S{s}_{key}", lang.lit(sos[s, col])))
    rtol = FILTER_RTOL[precision]
    peak = max(1.0, float(np.max(np.abs(y))))
    common = {"p": p, "P": P, "r": r, "S": S, "precision": precision}
    h = _render(
        "filter.h.j2",
        **common,
        version=__version__,
        tf_text=comment_safe(tf_repr(sysd)),
        dt_repr=repr(dt),
        dt_lit=lang.lit(dt),
        macros=macros,
        ctype="float" if lang.single else "double",
    )
    c = _render("filter.c.j2", **common, zero=lang.lit(0.0))
    t = _render(
        "filter_test.c.j2",
        **common,
        NT=len(x),
        rtol=repr(rtol),
        rtol_g=f"{rtol:g}",
        peak=_c_double(peak),
        x_rows=[", ".join(_c_double(v) for v in x[i : i + 6]) for i in range(0, len(x), 6)],
        y_rows=[", ".join(_c_double(v) for v in y[i : i + 6]) for i in range(0, len(y), 6)],
    )
    files = {
        f"{p}.h": "\n".join(_wrap_comment(h.split("\n"))),
        f"{p}.c": c,
        f"{p}_test.c": "\n".join(_wrap_comment(t.split("\n"))),
    }
    return Generated(
        files=files,
        prefix=p,
        n=1,
        period=float(dt),
        precision=precision,
        fields=(),
        state_bytes=S * 2 * (4 if precision == "float" else 8),
        description=f"filter {tf_repr(sysd)}",
    )


# ---------------------------------------------------------------------------------------
# Writing
# ---------------------------------------------------------------------------------------
def check_out_dir(
    out_dir: str | os.PathLike, *, force: bool = False, option: str = "out_dir"
) -> Path:
    """``out_dir`` as a Path if it can be created or written into, else the error that
    writing it would raise (:class:`OSError` naming it; a file, or a non-empty folder
    flexjoint did not write without ``force``: :class:`ParameterError` naming ``option``,
    see :func:`flexjoint._io.output_dir`)."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ParameterError(option, str(out), "a folder (this is a file)")
    parent = out.parent
    if not parent.exists():
        raise FileNotFoundError(2, "No such folder", str(parent))
    if not parent.is_dir():
        raise NotADirectoryError(20, "Not a directory", str(parent))
    target = out if out.exists() else parent
    if not os.access(target, os.W_OK | os.X_OK):
        raise PermissionError(13, "Permission denied", str(out))
    check_output_dir(out, force=force, option=option)
    return out


def write_files(
    files: dict, out_dir: str | os.PathLike, *, force: bool = False, option: str = "out_dir"
) -> list:
    """Write ``files`` (name -> text) into ``out_dir`` as one set: all files go to a
    staging folder first and replace their namesakes together (the files of other
    exports into the same folder stay)
    (:func:`flexjoint._io.output_dir`: a kill at any moment leaves the old set or the new
    one, never a new ``.h`` beside an old ``.c``).  A non-empty folder flexjoint did not
    write is refused unless ``force`` (then only these files change in it).  Returns the
    paths written.  Raises :class:`OSError` naming the folder when it cannot be written."""
    out = check_out_dir(out_dir, force=force, option=option)
    try:
        with output_dir(out, command="export", force=force, option=option, add=True) as tmp:
            for name, text in files.items():
                with open(os.path.join(tmp, name), "w", encoding="utf-8", newline="\n") as fh:
                    fh.write(text)
    except PermissionError as err:  # name the folder asked for, not the staging one
        raise PermissionError(err.errno, err.strerror, str(out)) from None
    return [out / name for name in files]


def export_c(
    controller: Any,
    robot,
    out_dir: str | os.PathLike,
    *,
    precision: str = "double",
    prefix: str | None = None,
    h: float | None = None,
    recording: Recording | None = None,
    source: str = "",
    force: bool = False,
) -> list:
    """Generate C99 code for ``controller`` on ``robot`` into ``out_dir``.

    Parameters
    ----------
    controller : a block description (``MotorDOB(...)``, ...), a factory such as
        ``LetienController``, or a list of them (a cascade: outer loop first; the outer
        computed-torque loop is not generated, the inner loop reads its set-point)
    robot : the FlexibleJointRobot it runs on (gains per joint, the drives' K, friction)
    out_dir : folder for ``P.h``, ``P.c``, ``P_test.c`` (created if missing)
    precision : ``"double"`` or ``"float"`` (type, literals, math functions)
    prefix : ``P`` of the generated names (a C identifier; default from the block name)
    h : physics step [s] of the simulation the code is to match: the sampling period is
        ``period_steps(rate_hz, h) * h``, as :func:`flexjoint.sim.simulate` configures the
        block (default: the block period in steps of at most 1e-4 s)
    recording : the test vectors (:func:`flexjoint.export.vectors.record`, whose period
        is then the generated period); default: a closed-loop run of the native blocks on
        ``robot`` at ``h`` with :func:`flexjoint.export.vectors.excitation`
    source : a note for the comment header (e.g. the scenario and variant)
    force : write into a non-empty ``out_dir`` flexjoint did not write (only the three
        files change in it; see :func:`write_files`)

    Returns
    -------
    list of pathlib.Path : the files written

    Raises
    ------
    ParameterError
        A block that cannot be generated (named, with the reason), a bad ``precision``
        or ``prefix``; :class:`OSError` when ``out_dir`` cannot be written.  Nothing is
        written then.
    """
    check_out_dir(out_dir, force=force)
    gen = generate_c(
        controller,
        robot,
        precision=precision,
        prefix=prefix,
        h=h,
        recording=recording,
        source=source,
    )
    return write_files(gen.files, out_dir, force=force)


def export_filter(
    tf: Any,
    name: str,
    out_dir: str | os.PathLike,
    *,
    precision: str = "double",
    force: bool = False,
) -> list:
    """Generate C99 code for the discrete filter ``tf`` (``Q(z)``, ``(Pn^-1 Q)(z)``,
    ``C0(z)``, ... from :mod:`flexjoint.design`) as a cascade of biquads.

    ``name`` is the C prefix of the generated names; ``out_dir`` receives ``name.h``,
    ``name.c`` and ``name_test.c``.  A continuous or improper filter raises
    :class:`ParameterError` naming ``name``; nothing is written then."""
    check_out_dir(out_dir, force=force)
    gen = generate_filter(tf, name, precision=precision)
    return write_files(gen.files, out_dir, force=force)
