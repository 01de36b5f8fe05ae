"""Notebook HTML of the design values (``_repr_html_`` of
:class:`flexjoint.design.dob.DOBFilters` and :class:`flexjoint.design.dob.DiscreteDOB`):
two-column tables of escaped text."""

from __future__ import annotations

import html
import math
from typing import Any

import numpy as np

from . import _poly as P

__all__ = ["dob_filters_html", "discrete_dob_html"]


def dob_filters_html(f: Any) -> str:
    """The continuous DOB filters: the filters, relative degrees, the rejection bandwidth."""
    from .responses import rejection_bandwidth

    wb = rejection_bandwidth(f.q)
    return _html_table(
        "DOBFilters (continuous)",
        [
            ("P<sub>n</sub>(s)", _tf_text(f.pn, "s")),
            ("Q(s)", _tf_text(f.q, "s")),
            ("1 - Q(s)", _tf_text(f.sensitivity, "s")),
            ("P<sub>n</sub><sup>-1</sup>Q(s)", _tf_text(f.pn_inv_q, "s")),
            ("relative degree", f"Pn {f.rel_degree_pn}, Q {f.rel_degree_q}"),
            ("poles of Q", _roots_text(f.q)),
            ("rejection bandwidth", f"{wb / (2 * math.pi):.4g} Hz (|1 - Q| = -3 dB)"),
        ],
    ) + _svg({"Q": f.q, "1 - Q": f.sensitivity}, "|Q| and |1 - Q|")


def discrete_dob_html(d: Any) -> str:
    """The discrete DOB filters: period, method, the filters and their largest pole radius."""
    rows = [
        ("Ts", f"{d.Ts:g} s ({1.0 / d.Ts:g} Hz), method {html.escape(d.method)}"),
        ("Q(z)", _tf_text(d.q, "z")),
        ("P<sub>n</sub><sup>-1</sup>Q(z)", _tf_text(d.pn_inv_q, "z")),
    ]
    if d.pn is not None:
        rows.append(("P<sub>n</sub>(z)", _tf_text(d.pn, "z")))
    for label, sys in (("Q(z)", d.q), ("Pn^-1 Q(z)", d.pn_inv_q)):
        den = P.tf_coeffs(sys)[1]
        r = float(np.max(np.abs(np.roots(den)))) if len(den) > 1 else 0.0
        rows.append((f"largest |pole| of {html.escape(label)}", f"{r:.6g}"))
    qz = {f"Q(z) {d.method}": d.q, "1 - Q(z)": P.make_tf(*_one_minus(d.q), d.Ts)}
    return _html_table("DiscreteDOB", rows) + _svg(
        qz, f"|Q(z)|, |1 - Q(z)| up to {0.5 / d.Ts:g} Hz"
    )


def _one_minus(sys: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(num, den)`` of ``1 - sys``."""
    num, den = P.tf_coeffs(sys)
    return P.polysub_clean(den, num), den


def _svg(systems: dict, title: str) -> str:
    """The small magnitude figure of a summary (inline SVG; "" when it cannot be drawn)."""
    from .plots import magnitude_svg

    try:
        return f"<div>{magnitude_svg(systems, title)}</div>"
    except (ValueError, ArithmeticError, np.linalg.LinAlgError):  # a summary never fails
        return ""


def _tf_text(sys: Any, var: str) -> str:
    num, den = P.tf_coeffs(sys)
    num, den = num / den[0], den / den[0]
    return html.escape(f"({P.fmt_poly(num, var)}) / ({P.fmt_poly(den, var)})")


def _roots_text(sys: Any) -> str:
    den = P.tf_coeffs(sys)[1]
    out = []
    for r in np.roots(den) if len(den) > 1 else []:
        r = complex(r)
        small = abs(r.imag) <= 1e-6 * max(abs(r), 1e-300)
        out.append(
            f"{r.real:.4g}" if small else f"{r.real:.4g} {'+-'[r.imag < 0]} {abs(r.imag):.4g}j"
        )
    return ", ".join(out) or "none"


def _html_table(title: str, rows: list[tuple[str, str]]) -> str:
    """A two-column HTML table (cells already escaped) for ``_repr_html_``."""
    body = "".join(
        f'<tr><th style="text-align:left;padding-right:1em">{k}</th>'
        f'<td style="text-align:left;font-family:monospace">{v}</td></tr>'
        for k, v in rows
    )
    return f"<table><caption><b>{html.escape(title)}</b></caption>{body}</table>"
