"""Self-contained HTML report: the claims table, per scenario a variant x metric table
with units and the figures, no external resources.

Figures are interactive (Bokeh, zoom and pan; :mod:`flexjoint.report.interactive`) with
Bokeh's JavaScript inlined once in the page, so it works offline; a section without them
shows its PNG figures (inline base64).  A small inline script marks the page when every
image has rendered (``<body data-images-ok="true|false" data-images="N">``).  The
"published" column quotes the paper only for claims that have a published statement;
the others are the toolkit's own checks.
"""

from __future__ import annotations

import base64
import html
import math
from datetime import UTC, datetime

__all__ = ["render_report", "fmt_value", "is_published", "CLAIM_COLUMNS"]

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:2em auto;max-width:72em;
color:#222;line-height:1.4;padding:0 1em}
h1{font-size:1.6em}h2{font-size:1.25em;margin-top:2em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;width:100%;font-size:0.88em;margin:0.8em 0}
th,td{border:1px solid #ddd;padding:4px 6px;vertical-align:top;text-align:left}
th{background:#f4f4f4}td.num{font-family:ui-monospace,monospace;white-space:nowrap}
.ok{color:#146c2e;font-weight:600}.no{color:#a4161a;font-weight:600}
.note{color:#555;font-size:0.92em}figure{margin:1em 0}figure img{max-width:100%;border:1px solid #eee}
figcaption{font-size:0.85em;color:#555}code{background:#f6f6f6;padding:0 3px}
.bkfig{margin:0.8em 0;width:100%}.own{color:#777;font-style:italic}
table.claims{table-layout:fixed}table.claims td{overflow-wrap:anywhere}
table.claims td.num{white-space:normal}table.claims .crit{font-family:ui-monospace,monospace}
"""

#: the widths of the claims table's columns (scenario, claim, published, ours, verdict):
#: fixed, so that a long criterion wraps in its cell instead of crowding out the claim
CLAIM_COLUMNS = (("scenario", 12), ("claim", 32), ("published", 22), ("ours", 18), ("verdict", 16))

_SCRIPT = """
window.addEventListener('load', function () {
  var imgs = document.getElementsByTagName('img'); var ok = true;
  for (var i = 0; i < imgs.length; i++) {
    if (!imgs[i].complete || imgs[i].naturalWidth === 0) { ok = false; }
  }
  document.body.setAttribute('data-images', String(imgs.length));
  document.body.setAttribute('data-images-ok', ok ? 'true' : 'false');
});
"""


def fmt_value(x) -> str:
    if x is None:
        return "–"
    if isinstance(x, float) and not math.isfinite(x):
        return "diverged" if x > 0 else str(x)
    if isinstance(x, (int, float)):
        return f"{x:.4g}"
    return html.escape(str(x))


def is_published(claim: dict) -> bool:
    """Does the claim quote a published statement (its ``published`` text is not empty)?"""
    return bool(str(claim.get("published") or "").strip())


def _claims_table(claims: list[dict]) -> str:
    rows = []
    for c in claims:
        published = (
            html.escape(c["published"])
            if is_published(c)
            else '<span class="own">– (own check, not a published claim)</span>'
        )
        verdict = (
            '<span class="ok">holds</span>'
            if c["holds"]
            else '<span class="no">does not hold</span>'
        )
        note = f'<div class="note">{html.escape(c.get("note", ""))}</div>' if c.get("note") else ""
        rows.append(
            f"<tr><td>{html.escape(c['scenario'])}</td><td><b>{html.escape(c['claim'])}</b><br>"
            f"{html.escape(c.get('text', ''))}</td><td>{published}</td>"
            f"<td class=num>{fmt_value(c['value'])}<br><span class='note crit'>"
            f"{html.escape(c['criterion'])}</span></td><td>{verdict}{note}</td></tr>"
        )
    cols = "".join(f'<col style="width:{w}%">' for _, w in CLAIM_COLUMNS)
    head = "".join(f"<th>{name}</th>" for name, _ in CLAIM_COLUMNS)
    return (
        f"<table class=claims><colgroup>{cols}</colgroup><tr>{head}</tr>"
        + "".join(rows)
        + "</table>"
    )


def _variant_metric_table(variants: list, metrics: dict, units: dict) -> str:
    """Rows: the variants; columns: the metrics, each with its unit."""
    names: dict[str, None] = {}
    known = {v for v, _ in variants}
    for key in metrics:
        v, _, m = key.partition(".")
        if v in known:
            names.setdefault(m)
    if not names:
        return ""
    unit_of = {}
    for m in names:
        us = {units.get(f"{v}.{m}", "") for v, _ in variants if f"{v}.{m}" in metrics}
        unit_of[m] = next(iter(us)) if len(us) == 1 else ""
    head = "".join(
        f"<th><code>{html.escape(m)}</code>"
        + (f" [{html.escape(unit_of[m])}]" if unit_of[m] else "")
        + "</th>"
        for m in names
    )
    rows = []
    for v, label in variants:
        cells = "".join(
            f"<td class=num>{fmt_value(metrics[f'{v}.{m}'])}</td>"
            if f"{v}.{m}" in metrics
            else "<td class=num>–</td>"
            for m in names
        )
        if any(f"{v}.{m}" in metrics for m in names):
            rows.append(f"<tr><td>{html.escape(label)}</td>{cells}</tr>")
    return f"<table class=vm><tr><th>variant</th>{head}</tr>{''.join(rows)}</table>"


def _metrics_table(metrics: dict, units: dict) -> str:
    rows = "".join(
        f"<tr><td><code>{html.escape(k)}</code></td><td class=num>{fmt_value(v)}</td>"
        f"<td>{html.escape(units.get(k, ''))}</td></tr>"
        for k, v in metrics.items()
    )
    return f"<table><tr><th>metric</th><th>value</th><th>unit</th></tr>{rows}</table>"


def render_report(
    sections: list[dict], title: str = "flexjoint reproduction report", command: str = ""
) -> str:
    """HTML text of a report.

    ``sections``: one dict a scenario with ``name``, ``title``, ``paper``, ``description``,
    ``claims`` (list of claim dicts), ``metrics`` (dict), ``units`` (dict),
    ``diverged`` (dict), ``wall_s`` (dict), ``figures`` (list of (caption, png bytes)),
    ``variants`` (list of (name, label)) and ``interactive`` (the HTML of
    :func:`flexjoint.report.interactive.scenario_bokeh`, "" for none: the PNGs are shown).
    """
    from flexjoint.report.interactive import bokeh_js

    all_claims = [c for s in sections for c in s["claims"]]
    n_hold = sum(c["holds"] for c in all_claims)
    pub = [c for c in all_claims if is_published(c)]
    now = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    interactive = any(s.get("interactive") for s in sections)
    parts = [
        "<!DOCTYPE html><html lang=en><head><meta charset=utf-8>",
        f"<title>{html.escape(title)}</title><style>{_CSS}</style>",
        f"<script>{_SCRIPT}</script>",
        bokeh_js() if interactive else "",
        "</head><body>",
        f"<h1>{html.escape(title)}</h1>",
        f"<p>{sum(c['holds'] for c in pub)} of {len(pub)} published claims hold in simulation"
        + (
            f" ({n_hold} of {len(all_claims)} claims with the toolkit's own checks)"
            if len(pub) != len(all_claims)
            else ""
        )
        + f". Generated {now}"
        + (f" by <code>{html.escape(command)}</code>" if command else "")
        + ". Figures: drag to pan, scroll to zoom, hover for the values, click a legend "
        "entry to hide its lines (a variant, or a series in every variant).</p>",
        "<h2>Claims</h2>",
        _claims_table(all_claims),
    ]
    for s in sections:
        parts.append(
            f'<h2 id="{html.escape(s["name"])}">{html.escape(s["name"])}: '
            f"{html.escape(s['title'])}</h2>"
        )
        if s.get("paper"):
            parts.append(f"<p class=note>{html.escape(s['paper'])}</p>")
        if s.get("description"):
            parts.append(f"<p>{html.escape(s['description'])}</p>")
        if s.get("diverged"):
            items = ", ".join(
                f"{html.escape(v)} at t = {d['t']:.3g} s ({html.escape(d['state'])})"
                for v, d in s["diverged"].items()
            )
            parts.append(f"<p class=no>Diverged: {items}</p>")
        vm = _variant_metric_table(s.get("variants", []), s["metrics"], s.get("units", {}))
        if vm:
            parts.append(vm)
        if s.get("interactive"):
            parts.append(s["interactive"])
        else:
            for cap, png in s.get("figures", []):
                b64 = base64.b64encode(png).decode("ascii")
                parts.append(
                    f'<figure><img alt="{html.escape(cap)}" src="data:image/png;base64,{b64}">'
                    f"<figcaption>{html.escape(cap)}</figcaption></figure>"
                )
        parts.append(
            "<details><summary>metrics</summary>"
            + _metrics_table(s["metrics"], s.get("units", {}))
            + "</details>"
        )
        if s.get("wall_s"):
            wall = ", ".join(f"{html.escape(k)} {v:.2f} s" for k, v in s["wall_s"].items())
            parts.append(f"<p class=note>simulation wall time: {wall}</p>")
    parts.append("</body></html>")
    return "\n".join(parts)
