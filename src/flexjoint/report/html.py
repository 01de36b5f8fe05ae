"""Self-contained HTML report: the claims table, per scenario a variant x metric table
with units and the figures, no external resources.

Figures are interactive (Bokeh, zoom and pan; :mod:`flexjoint.report.interactive`) with
Bokeh's JavaScript inlined once in the page, so it works offline; a section without them
shows its PNG figures (inline base64).  A small inline script marks the page when every
image has rendered (``<body data-images-ok="true|false" data-images="N">``).  The
"published" column quotes the paper only for claims that have a published statement;
the others are the toolkit's own checks.

The page is the template ``templates/report.html.j2`` (:mod:`flexjoint.report.pages`):
this module turns the sections into plain data (numbers formatted as text), the
template lays them out and escapes every text.
"""

from __future__ import annotations

import base64
import math
from datetime import UTC, datetime

from flexjoint.report.pages import Markup, render_page

__all__ = ["render_report", "fmt_value", "is_published", "png_figure", "CLAIM_COLUMNS"]

#: the widths of the claims table's columns (scenario, claim, published, ours, verdict):
#: fixed, so that a long criterion wraps in its cell instead of crowding out the claim
CLAIM_COLUMNS = (("scenario", 12), ("claim", 32), ("published", 22), ("ours", 18), ("verdict", 16))


def fmt_value(x) -> str:
    """A metric's value as text (4 significant digits, "–" for none, "diverged" for
    +inf); plain text: the page's template escapes it."""
    if x is None:
        return "–"
    if isinstance(x, float) and not math.isfinite(x):
        return "diverged" if x > 0 else str(x)
    if isinstance(x, (int, float)):
        return f"{x:.4g}"
    return str(x)


def is_published(claim: dict) -> bool:
    """Does the claim quote a published statement (its ``published`` text is not empty)?"""
    return bool(str(claim.get("published") or "").strip())


def png_figure(caption: str, png: bytes) -> dict:
    """A figure of a page: its caption and its PNG as an inline ``data:`` address."""
    return {"caption": caption, "src": "data:image/png;base64," + base64.b64encode(png).decode()}


def _claim(c: dict) -> dict:
    return {
        "scenario": c["scenario"],
        "claim": c["claim"],
        "text": c.get("text", ""),
        "published": c["published"] if is_published(c) else "",
        "value": fmt_value(c["value"]),
        "criterion": c["criterion"],
        "holds": bool(c["holds"]),
        "note": c.get("note") or "",
    }


def _variant_table(variants: list, metrics: dict, units: dict) -> dict | None:
    """Rows: the variants; columns: the metrics, each with its unit (None: no metric of
    a variant)."""
    names: dict[str, None] = {}
    known = {v for v, _ in variants}
    for key in metrics:
        v, _, m = key.partition(".")
        if v in known:
            names.setdefault(m)
    if not names:
        return None
    columns = []
    for m in names:
        us = {units.get(f"{v}.{m}", "") for v, _ in variants if f"{v}.{m}" in metrics}
        columns.append({"name": m, "unit": next(iter(us)) if len(us) == 1 else ""})
    rows = [
        {
            "label": label,
            "cells": [
                fmt_value(metrics[f"{v}.{m}"]) if f"{v}.{m}" in metrics else "–" for m in names
            ],
        }
        for v, label in variants
        if any(f"{v}.{m}" in metrics for m in names)
    ]
    return {"metrics": columns, "rows": rows}


def _section(s: dict) -> dict:
    units = s.get("units", {})
    return {
        "name": s["name"],
        "title": s["title"],
        "paper": s.get("paper") or "",
        "description": s.get("description") or "",
        "diverged": [
            {"variant": v, "t": f"{d['t']:.3g}", "state": d["state"]}
            for v, d in (s.get("diverged") or {}).items()
        ],
        "variant_table": _variant_table(s.get("variants", []), s["metrics"], units),
        # Bokeh's <div>s and <script> of our own figures (flexjoint.report.interactive)
        "interactive": Markup(s.get("interactive") or ""),
        "figures": [png_figure(cap, png) for cap, png in s.get("figures", [])],
        "metrics": [
            {"name": k, "value": fmt_value(v), "unit": units.get(k, "")}
            for k, v in s["metrics"].items()
        ],
        "wall_s": [
            {"variant": k, "seconds": f"{v:.2f}"} for k, v in (s.get("wall_s") or {}).items()
        ],
    }


def render_report(
    sections: list[dict], title: str = "flexjoint reproduction report", command: str = ""
) -> str:
    """HTML text of a report (the template ``templates/report.html.j2``).

    ``sections``: one dict a scenario with ``name``, ``title``, ``paper``, ``description``,
    ``claims`` (list of claim dicts), ``metrics`` (dict), ``units`` (dict),
    ``diverged`` (dict), ``wall_s`` (dict), ``figures`` (list of (caption, png bytes)),
    ``variants`` (list of (name, label)) and ``interactive`` (the HTML of
    :func:`flexjoint.report.interactive.scenario_bokeh`, "" for none: the PNGs are shown).
    """
    from flexjoint.report.interactive import bokeh_js

    all_claims = [c for s in sections for c in s["claims"]]
    pub = [c for c in all_claims if is_published(c)]
    interactive = any(s.get("interactive") for s in sections)
    return render_page(
        "report.html.j2",
        title=title,
        command=command,
        generated=datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
        published=len(pub),
        published_hold=sum(bool(c["holds"]) for c in pub),
        total=len(all_claims),
        total_hold=sum(bool(c["holds"]) for c in all_claims),
        # the <script> elements of Bokeh's library, inlined once (our own markup)
        bokeh_js=Markup(bokeh_js() if interactive else ""),
        columns=CLAIM_COLUMNS,
        claims=[_claim(c) for c in all_claims],
        sections=[_section(s) for s in sections],
    )
