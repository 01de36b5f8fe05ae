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


def _mname(*parts: str) -> str:
    return "_".join(p.upper() for p in parts if p)


_TAG = {
    "motor_pd": "pd",
    "gravity_comp_pd": "gpd",
    "inertia_reshaping": "ir",
    "motor_dob": "dob",
    "classic_dob": "cdob",
    "motor_pid": "pid",
    "cascade_inner": "inner",
    "state_feedback": "sf",
    "lugre": "lugre",
    "friction_observer": "fo",
}

#: per kind: (parameter, unit, meaning) for the comment header
_DOCS = {
    "motor_pd": [("Kc", "Nm/rad", "motor stiffness K_C"), ("Kd", "Nm s/rad", "motor damping K_D")],
    "gravity_comp_pd": [
        ("Kc", "Nm/rad", "motor stiffness K_C"),
        ("Kd", "Nm s/rad", "motor damping K_D"),
        ("K", "Nm/rad", "joint stiffness (theta_d = q_d + g(q_d)/K)"),
    ],
    "inertia_reshaping": [("r", "-", "r = B / B_theta")],
    "motor_dob": [
        ("Bn", "kg m^2", "nominal motor inertia"),
        ("Dn", "Nm s/rad", "nominal motor damping"),
        ("c1", "Nm s/rad", "derivative gain of C(s) = c1 s + C0(s)"),
        ("eps", "rad/s", "passivity term threshold (0: off)"),
        ("phi", "-", "nominal ZOH: e^{-a Ts}, a = Dn/Bn"),
        ("psi", "s", "nominal ZOH: (1 - phi)/a"),
        ("gw", "1/(kg m^2) s", "nominal ZOH: psi/Bn"),
        ("gth", "s^2/(kg m^2)", "nominal ZOH: (Ts - psi)/(a Bn)"),
    ],
    "classic_dob": [("Dq", "-", "direct feedthrough of Q(z)")],
    "motor_pid": [("KP", "Nm/rad", ""), ("KI", "Nm/(rad s)", ""), ("KD", "Nm s/rad", "")],
    "cascade_inner": [
        ("J", "kg m^2", "motor inertia of J ddtheta_d"),
        ("KP", "Nm/rad", ""),
        ("KI", "Nm/(rad s)", ""),
        ("KD", "Nm s/rad", ""),
        ("KT", "-", ""),
        ("KS", "s", ""),
    ],
    "lugre": [
        ("f_v", "Nm s/rad", "viscous"),
        ("f_c", "Nm", "Coulomb level"),
        ("f_s", "Nm", "static level"),
        ("v_s", "rad/s", "Stribeck velocity"),
        ("f_l", "-", "load dependence"),
        ("sigma0", "Nm/rad", "bristle stiffness"),
        ("sigma1", "Nm s/rad", "bristle damping"),
        ("v_eps", "rad/s", "sgn smoothing (static models)"),
    ],
    "friction_observer": [
        ("Bn", "kg m^2", "nominal motor inertia"),
        ("L", "rad/s", "observer bandwidth"),
    ],
}
_DOCS["state_feedback"] = _DOCS["cascade_inner"]

_LAWS = {
    "motor_pd": "u = -K_C (theta - theta_d) - K_D (dtheta [- dtheta_d])   (MotorPD::step)",
    "gravity_comp_pd": "u = -K_C (theta - theta_d) - K_D dtheta + g(q_d), theta_d = q_d + "
    "g(q_d)/K   (Kim & Chung eq. 43, GravityCompPD::step)",
    "inertia_reshaping": "u = r tau_c + (1 - r) tau_s   (Kim & Chung eq. 42)",
    "motor_dob": "u = tau_c + tau_k + C0(z) e_n + c1 (dtheta_n - dtheta), e_n = theta_n - "
    "theta; nominal motor Bn ddtheta_n + Dn dtheta_n = tau_c + tau_k - tau_s "
    "(exact ZOH)   (Kim & Chung Fig. 3, MotorDOB::step)",
    "classic_dob": "u = (v - (Pn^-1 Q)(z) y + C_q x_q) / (1 - D_q), d_hat = (Pn^-1 Q)(z) y "
    "- Q(z) u   (Lee & Jung Fig. 7, ClassicDOB::step)",
    "motor_pid": "u = tau_d + K_P e + K_D de + K_I int(e) - tau_f_hat, e = theta_d - theta "
    "(Le-Tien controller 1, MotorPID::step)",
    "cascade_inner": "u = J ddtheta_d + tau_d + K_P e + K_D de + K_I int(e) + K_T e_tau + "
    "K_S de_tau - tau_f_hat   (Le-Tien eq. 10, CascadeInner::step)",
    "state_feedback": "u = tau_d + K_P e - K_D dtheta + K_T e_tau - K_S dtau_s - tau_f_hat "
    "(Le-Tien controller 2, CascadeInner::step with tracking = false)",
    "lugre": "dz/dt = v - sigma0 |v| z / g(v, tau_s), tau_f_hat = -(sigma0 z + sigma1 dz/dt + "
    "f_v v), z advanced exactly over Ts   (LuGreCompensator::estimate)",
    "friction_observer": "r = L (Bn dtheta - I), dI/dt = u - tau_s + r, tau_f_hat = r "
    "(FrictionObserver)",
}


# ---------------------------------------------------------------------------------------
# The emitter
# ---------------------------------------------------------------------------------------
class _Emitter:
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

    # -- helpers ------------------------------------------------------------------------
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

    def add_state(self, ctype: str, name: str, dims: tuple, comment: str, zero: str) -> str:
        self.state.append((ctype, name, dims, comment))
        if not dims:
            self.reset.append(f"s->{name} = {zero};")
        elif len(dims) == 1:
            self.reset.append(f"for (i = 0; i < {dims[0]}; ++i) s->{name}[i] = {zero};")
        else:
            raise ValueError(dims)
        return f"s->{name}"

    def head(self, fname: str) -> str:
        r, p = self.real, self.p
        return (
            f"static void {fname}({p}_state *s, const {p}_input *in, const {r} *theta,\n"
            f"    const {r} *dtheta, {r} *u)\n{{\n"
            f"    (void)s;\n    (void)in;\n    (void)theta;\n    (void)dtheta;\n"
        )

    # -- filters --------------------------------------------------------------------------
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

    # -- parameters -------------------------------------------------------------------------
    def params(self, node: Node, tag: str) -> dict:
        out = {}
        docs = {k: (u, m) for k, u, m in _DOCS.get(node.kind, [])}
        for key, values in node.params.items():
            unit, meaning = docs.get(key, ("", ""))
            out[key] = self.joint_macros(tag, key, values, unit, meaning)
        return out

    # -- nodes ------------------------------------------------------------------------------
    def emit(self, node: Node, path: str) -> str:
        tag = f"{path}_{_TAG[node.kind]}" if path else _TAG[node.kind]
        self.doc.append((tag, node))
        return getattr(self, "_" + node.kind)(node, tag)

    def par_table(self, ctype: str, mp: dict, keys: tuple) -> str:
        """``static const ctype par[N] = {...}``: a kernel's parameters per joint."""
        rows = ", ".join("{" + ", ".join(mp[k][j] for k in keys) + "}" for j in range(self.n))
        return f"    static const {ctype} par[{self.P}_N] = {{{rows}}};"

    def _motor_pd(self, node: Node, tag: str) -> str:
        """The kernel fj_motor_pd (cpp/kernels/fj_motor_pd.h), as MotorPD::step calls it."""
        self.kernels.add("fj_motor_pd")
        mp = self.params(node, tag)
        track = node.opts["track_velocity"]
        self.fields |= {"q_d", "theta_d"} | ({"dq_d", "dtheta_d"} if track else set())
        r, N = self.real, f"{self.P}_N"
        fname = f"{self.p}_{tag}_step"
        dth_d = "in->has_setpoint ? in->dtheta_d[i] : in->dq_d[i]" if track else self.lit(0.0)
        b = [
            self.head(fname),
            self.par_table("fj_motor_pd", mp, ("Kc", "Kd")),
            "    int i;",
            f"    for (i = 0; i < {N}; ++i) {{",
            f"        const {r} th_d = in->has_setpoint ? in->theta_d[i] : in->q_d[i];",
            f"        const {r} dth_d = {dth_d};",
            "        fj_real e;",
            "        u[i] = fj_motor_pd_step(&par[i], theta[i], dtheta[i], th_d, dth_d, &e);",
            "    }",
            "}",
        ]
        self.funcs.append("\n".join(b))
        return fname

    def _gravity_comp_pd(self, node: Node, tag: str) -> str:
        """The kernel fj_gravity_pd (cpp/kernels/fj_gravity_pd.h) with g(q_d) of the
        closed-form link model, as GravityCompPD::step calls it."""
        self.kernels.add("fj_gravity_pd")
        mp = self.params(node, tag)
        self.fields |= {"q_d"}
        r, f, N = self.real, self.f, f"{self.P}_N"
        grav = node.opts["gravity"]
        fname = f"{self.p}_{tag}_step"
        b = [
            self.head(fname),
            self.par_table("fj_gravity_pd", mp, ("Kc", "Kd", "K")),
            "    int i;",
            "    /* g(q_d) of the link model (cpp/src/link_model.cpp) */",
        ]
        if grav["kind"] == "none":
            for j in range(self.n):
                b.append(f"    const {r} g{j} = {self.lit(0.0)};")
        elif grav["kind"] == "inverted_stick":
            mgl = self.macro(f"{tag}_MGL", grav["mgl"], "M g L [Nm] of the inverted stick")
            b.append(f"    const {r} g0 = -{mgl} * {f('sin')}(in->q_d[0]);")
        else:
            m = {
                k: self.macro(f"{tag}_{k}", grav[k], f"planar arm {k}")
                for k in ("m1", "m2", "l1", "lc1", "lc2", "g")
            }
            b.append(
                f"    const {r} c1 = {f('cos')}(in->q_d[0]), "
                f"c12 = {f('cos')}(in->q_d[0] + in->q_d[1]);"
            )
            b.append(
                f"    const {r} g0 = ({m['m1']} * {m['lc1']} + {m['m2']} * {m['l1']}) * "
                f"{m['g']} * c1 + {m['m2']} * {m['lc2']} * {m['g']} * c12;"
            )
            b.append(f"    const {r} g1 = {m['m2']} * {m['lc2']} * {m['g']} * c12;")
        b += [
            f"    const {r} g[{N}] = {{{', '.join(f'g{j}' for j in range(self.n))}}};",
            f"    for (i = 0; i < {N}; ++i) {{",
            "        fj_real th_d, e;",
            "        u[i] = fj_gravity_pd_step(&par[i], theta[i], dtheta[i], in->q_d[i], g[i], "
            "&th_d, &e);",
            "    }",
            "}",
        ]
        self.funcs.append("\n".join(b))
        return fname

    def _inertia_reshaping(self, node: Node, tag: str) -> str:
        """The kernel fj_inertia_reshaping (cpp/kernels/fj_inertia_reshaping.h)."""
        inner = self.emit(_wrapped(node), tag)
        self.kernels.add("fj_inertia_reshaping")
        mp = self.params(node, tag)
        self.fields |= {"tau_s"}
        r, N = self.real, f"{self.P}_N"
        fname = f"{self.p}_{tag}_step"
        b = [
            self.head(fname),
            self.par_table("fj_inertia_reshaping", mp, ("r",)),
            f"    {r} tau_c[{N}];",
            "    int i;",
            f"    {inner}(s, in, theta, dtheta, tau_c);",
            f"    for (i = 0; i < {N}; ++i)",
            "        u[i] = fj_inertia_reshaping_step(&par[i], tau_c[i], in->tau_s[i]);",
            "}",
        ]
        self.funcs.append("\n".join(b))
        return fname

    def dss_table(self, tag: str, name: str, filters: list, what: str) -> list:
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
        return lines

    def _motor_dob(self, node: Node, tag: str) -> str:
        """The kernel fj_motor_dob (cpp/kernels/fj_motor_dob.h) per joint, as the native
        MotorDOB::step calls it."""
        inner = self.emit(_wrapped(node), tag)
        self.kernels.add("fj_motor_dob")
        mp = self.params(node, tag)
        self.fields |= {"tau_s"}
        r, N, z = self.real, f"{self.P}_N", self.lit(0.0)
        th_n = self.add_state(r, f"{tag}_th_n", (N,), "nominal motor angle theta_n [rad]", z)
        dth_n = self.add_state(r, f"{tag}_dth_n", (N,), "nominal motor velocity [rad/s]", z)
        started = self.add_state("int", f"{tag}_started", (), "nominal model started", "0")
        xs = []
        for j, ss in enumerate(node.filters["C0"]):
            if ss.order:
                xs.append(
                    self.add_state(
                        r, f"{tag}_c0_x{j}", (str(ss.order),), f"state of C0(z), joint {j}", z
                    )
                )
            else:
                xs.append("NULL")
        mmax = max([1] + [ss.order for ss in node.filters["C0"]])
        fname = f"{self.p}_{tag}_step"
        b = [self.head(fname)]
        b += self.dss_table(tag, "c0", node.filters["C0"], "C0")
        b += [
            self.par_table("fj_motor_dob", mp, ("c1", "eps", "phi", "psi", "gw", "gth")),
            f"    fj_real *const c0_x[{N}] = {{{', '.join(xs)}}};",
            f"    fj_real tmp[{mmax}]; /* the filters' scratch */",
            f"    {r} tau_c[{N}];",
            "    int i;",
            f"    if (!{started}) {{ /* the nominal motor starts where the real one is */",
            f"        for (i = 0; i < {N}; ++i) {{",
            "            fj_motor_dob_state st;",
            "            fj_motor_dob_start(&st, theta[i], dtheta[i]);",
            f"            {th_n}[i] = st.th_n;",
            f"            {dth_n}[i] = st.dth_n;",
            "        }",
            f"        {started} = 1;",
            "    }",
        ]
        if node.opts["estimated"]:
            b.append(f"    {inner}(s, in, {th_n}, {dth_n}, tau_c); /* estimated feedback */")
        else:
            b.append(f"    {inner}(s, in, theta, dtheta, tau_c); /* measured feedback */")
        b += [
            f"    for (i = 0; i < {N}; ++i) {{",
            "        fj_motor_dob_state st;",
            "        fj_motor_dob_out o;",
            f"        st.th_n = {th_n}[i];",
            f"        st.dth_n = {dth_n}[i];",
            "        fj_motor_dob_step(&par[i], &c0[i], c0_x[i], tmp, &st, theta[i], dtheta[i],",
            "                          in->tau_s[i], tau_c[i], &o);",
            f"        {th_n}[i] = st.th_n;",
            f"        {dth_n}[i] = st.dth_n;",
            "        u[i] = o.u;",
            "    }",
            "}",
        ]
        self.funcs.append("\n".join(b))
        return fname

    def _classic_dob(self, node: Node, tag: str) -> str:
        """The kernel fj_classic_dob (cpp/kernels/fj_classic_dob.h) per joint, as the
        native ClassicDOB::step calls it."""
        outer = self.emit(_wrapped(node), tag)
        self.kernels.add("fj_classic_dob")
        self.params(node, tag)  # D_q: documentation (the kernel reads Q's D)
        link = node.opts["link"]
        if link:
            self.fields |= {"q"}
        r, N, z = self.real, f"{self.P}_N", self.lit(0.0)
        xs: dict = {"pnq": [], "q": []}
        for key, what in (("pnq", "(Pn^-1 Q)(z)"), ("q", "Q(z)")):
            for j, ss in enumerate(node.filters[key]):
                if ss.order:
                    xs[key].append(
                        self.add_state(
                            r,
                            f"{tag}_{key}_x{j}",
                            (str(ss.order),),
                            f"state of {what}, joint {j}",
                            z,
                        )
                    )
                else:
                    xs[key].append("NULL")
        mmax = max([1] + [ss.order for key in ("pnq", "q") for ss in node.filters[key]])
        fname = f"{self.p}_{tag}_step"
        b = [self.head(fname)]
        b += self.dss_table(tag, "pnq", node.filters["pnq"], "PNQ")
        b += self.dss_table(tag, "qf", node.filters["q"], "Q")
        par = ", ".join(f"{{pnq[{j}], qf[{j}]}}" for j in range(self.n))
        b += [
            f"    const fj_classic_dob par[{N}] = {{{par}}};",
            f"    fj_real *const pnq_x[{N}] = {{{', '.join(xs['pnq'])}}};",
            f"    fj_real *const q_x[{N}] = {{{', '.join(xs['q'])}}};",
            f"    fj_real tmp[{mmax}]; /* the filters' scratch */",
            f"    {r} v[{N}];",
            "    int i;",
            f"    {outer}(s, in, theta, dtheta, v);",
            f"    for (i = 0; i < {N}; ++i) {{",
            "        fj_real d_hat;",
            "        u[i] = fj_classic_dob_step(&par[i], pnq_x[i], q_x[i], tmp, v[i], "
            + ("in->q[i]" if link else "theta[i]")
            + ", &d_hat);",
            "    }",
            "}",
        ]
        self.funcs.append("\n".join(b))
        return fname

    # -- Le-Tien motor-level blocks ---------------------------------------------------------
    def _setpoint_fields(self) -> None:
        self.fields |= {
            "q_d",
            "dq_d",
            "ddq_d",
            "theta_d",
            "dtheta_d",
            "ddtheta_d",
            "tau_d",
            "dtau_d",
        }

    def _phase(self, node: Node, tag: str) -> str | None:
        hold = node.opts["hold"]
        if hold > 1 and node.opts["extrapolate"]:
            return self.add_state(
                "int", f"{tag}_phase", (), f"inner ticks since the outer tick (0..{hold - 1})", "0"
            )
        return None

    def _friction_estimate(self, fr: Node | None, tag: str) -> tuple:
        """Lines computing fhat[] (all joints, before the law) and lines after it."""
        if fr is None:
            return [], []
        r, N, z = self.real, f"{self.P}_N", self.lit(0.0)
        ftag = f"{tag}_{_TAG[fr.kind]}"
        self.doc.append((ftag, fr))
        mp = self.params(fr, ftag)
        self.fields |= {"tau_s"}
        pre = [f"    {r} fhat[{N}];"]
        post: list = []
        if fr.kind == "lugre":  # the kernel fj_friction (fj_lugre_comp_step)
            self.kernels.add("fj_friction")
            kinds = fr.opts["kinds"]
            codes = {"none": 0, "viscous": 1, "coulomb": 2, "stribeck": 3, "lugre": 4}
            keys = ("f_v", "f_c", "f_s", "v_s", "f_l", "sigma0", "sigma1", "v_eps")
            rows = ", ".join(
                "{" + ", ".join([str(codes[kind])] + [mp[k][j] for k in keys]) + "}"
                for j, kind in enumerate(kinds)
            )
            pre += [
                f"    static const fj_friction lg_par[{N}] = {{{rows}}}; /* {', '.join(kinds)} */",
                "    int lg_i;",
            ]
            if "lugre" in kinds:
                zs = self.add_state(r, f"{ftag}_z", (N,), "bristle deflection z [rad]", z)
                zp = f"&{zs}[lg_i]"
            else:
                pre.append(f"    fj_real lg_z = {z}; /* no LuGre joint: no state */")
                zp = "&lg_z"
            pre += [
                f"    for (lg_i = 0; lg_i < {N}; ++lg_i)",
                f"        fhat[lg_i] = fj_lugre_comp_step(&lg_par[lg_i], {zp}, {self.P}_TS, "
                "dtheta[lg_i], in->tau_s[lg_i]);",
            ]
        else:  # friction observer: the kernel fj_friction_observer
            self.kernels.add("fj_friction_observer")
            I_ = self.add_state(r, f"{ftag}_I", (N,), "observer momentum integral I [Nm s]", z)
            st = self.add_state("int", f"{ftag}_started", (), "observer started", "0")
            rows = ", ".join(f"{{{mp['Bn'][j]}, {mp['L'][j]}, {self.P}_TS}}" for j in range(self.n))
            pre += [
                f"    static const fj_friction_observer fo_par[{N}] = {{{rows}}};",
                f"    {r} fo_r[{N}];",
                "    int fo_i;",
                f"    if (!{st}) {{",
                f"        for (fo_i = 0; fo_i < {N}; ++fo_i)",
                f"            fj_friction_observer_start(&fo_par[fo_i], &{I_}[fo_i], dtheta[fo_i]);",
                f"        {st} = 1;",
                "    }",
                f"    for (fo_i = 0; fo_i < {N}; ++fo_i) {{",
                f"        fo_r[fo_i] = fj_friction_observer_estimate(&fo_par[fo_i], &{I_}[fo_i], "
                "dtheta[fo_i]);",
                "        fhat[fo_i] = fo_r[fo_i];",
                "    }",
            ]
            post = [
                f"    for (fo_i = 0; fo_i < {N}; ++fo_i)",
                f"        fj_friction_observer_applied(&fo_par[fo_i], &{I_}[fo_i], u[fo_i], "
                "in->tau_s[fo_i], fo_r[fo_i]);",
            ]
        return pre, post

    def _dt(self, phase: str | None) -> str:
        if phase is None:
            return f"    const {self.real} dt = {self.lit(0.0)};"
        return f"    const {self.real} dt = ({self.real}){phase} * {self.P}_TS;"

    def _tick(self, node: Node, phase: str | None) -> list:
        if phase is None:
            return []
        return [f"    if (++{phase} == {node.opts['hold']}) {phase} = 0;"]

    def _setpoint_call(self, dt: str) -> str:
        return (
            "        fj_setpoint_get(&sp, in->has_setpoint, "
            f"{dt}, in->theta_d[i], in->dtheta_d[i], in->ddtheta_d[i],\n"
            "                        in->tau_d[i], in->dtau_d[i], in->q_d[i], in->dq_d[i], "
            "in->ddq_d[i]);"
        )

    def _motor_pid(self, node: Node, tag: str) -> str:
        """The kernels fj_setpoint and fj_motor_pid (cpp/kernels), as MotorPID::step
        calls them; the friction estimate before them."""
        self.kernels |= {"fj_setpoint", "fj_motor_pid"}
        mp = self.params(node, tag)
        self._setpoint_fields()
        r, N, z = self.real, f"{self.P}_N", self.lit(0.0)
        xi = self.add_state(r, f"{tag}_xi", (N,), "integral of e [rad s]", z)
        phase = self._phase(node, tag)
        pre, post = self._friction_estimate(node.friction, tag)
        fric = node.friction is not None
        mp["Ts"] = [f"{self.P}_TS"] * self.n
        mp["ff"] = ["1" if node.opts["ff"] else "0"] * self.n
        fname = f"{self.p}_{tag}_step"
        b = [self.head(fname), self.par_table("fj_motor_pid", mp, ("KP", "KI", "KD", "Ts", "ff"))]
        b += pre + [self._dt(phase), "    (void)dt;", "    int i;"]
        b += [
            f"    for (i = 0; i < {N}; ++i) {{",
            "        fj_setpoint sp;",
            "        fj_real e;",
            self._setpoint_call("dt"),
            f"        u[i] = fj_motor_pid_step(&par[i], &{xi}[i], &sp, theta[i], dtheta[i], "
            + ("1, fhat[i], &e);" if fric else f"0, {z}, &e);"),
            "    }",
        ]
        b += post + self._tick(node, phase) + ["}"]
        self.funcs.append("\n".join(b))
        return fname

    def _cascade_inner(self, node: Node, tag: str) -> str:
        """The kernels fj_setpoint and fj_cascade_inner (cpp/kernels), as
        CascadeInner::step calls them; the friction estimate before them."""
        self.kernels |= {"fj_setpoint", "fj_cascade_inner"}
        mp = self.params(node, tag)
        self._setpoint_fields()
        self.fields |= {"tau_s", "dtau_s"}
        r, N, z = self.real, f"{self.P}_N", self.lit(0.0)
        tracking, integ = node.opts["tracking"], node.opts["integrators"]
        xi = self.add_state(r, f"{tag}_xi", (N,), "integral of e [rad s]", z) if integ else None
        phase = self._phase(node, tag)
        pre, post = self._friction_estimate(node.friction, tag)
        fric = node.friction is not None
        mp["Ts"] = [f"{self.P}_TS"] * self.n
        mp["tracking"] = ["1" if tracking else "0"] * self.n
        mp["integrators"] = ["1" if integ else "0"] * self.n
        keys = ("J", "KP", "KI", "KD", "KT", "KS", "Ts", "tracking", "integrators")
        fname = f"{self.p}_{tag}_step"
        b = [self.head(fname), self.par_table("fj_cascade_inner", mp, keys)]
        b += pre + [self._dt(phase), "    (void)dt;", "    int i;"]
        b += [
            f"    for (i = 0; i < {N}; ++i) {{",
            "        fj_setpoint sp;",
            "        fj_real e, et;",
        ]
        if xi is None:
            b.append(f"        fj_real xi = {z}; /* no integrators */")
        b += [
            self._setpoint_call("dt"),
            f"        u[i] = fj_cascade_inner_step(&par[i], {'&xi' if xi is None else f'&{xi}[i]'}, "
            "&sp, theta[i], dtheta[i], in->tau_s[i],",
            "                                     in->dtau_s[i], "
            + ("1, fhat[i], &e, &et);" if fric else f"0, {z}, &e, &et);"),
            "    }",
        ]
        b += post + self._tick(node, phase) + ["}"]
        self.funcs.append("\n".join(b))
        return fname

    _state_feedback = _cascade_inner


def _wrapped(node: Node) -> Node:
    if node.inner is None:
        raise ValueError(f"{node.kind}: no wrapped block")
    return node.inner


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
        doc.append(f"{nd.name} [{tag}]: {_LAWS.get(nd.kind, nd.kind)}")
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
        for k, unit, meaning in _DOCS.get(nd.kind, []):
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
            autoescape=False,  # C, not HTML
            trim_blocks=True,
            lstrip_blocks=True,
            keep_trailing_newline=True,
            undefined=jinja2.StrictUndefined,
        )
        _TEMPLATES.filters["inline"] = _inline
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
