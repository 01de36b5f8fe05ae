"""Run directories, written atomically.

A scenario directory holds ``metrics.json``, ``claims.json``, the time series
(``timeseries/<variant>.parquet``), ``figures/*.png`` and ``report.html``.  A reproduce
directory holds one scenario directory each plus the combined ``report.html``,
``claims.json`` and ``metrics.json``.

Everything is written into a hidden staging folder and moved into place only when
complete, by the rule of :func:`flexjoint._io.output_dir` (the folder's marker
``.flexjoint``, ``--force``, crash-safe swap; see docs/scenarios.md).
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

from flexjoint._util import jsonable

__all__ = ["write_scenario_dir", "write_report_dir"]


def _write_json(path: Path, data) -> None:
    # A plain (non-atomic) write is enough: it is only called by write_scenario_dir and
    # write_report_dir, whose directory is always the staging one of
    # flexjoint._io.output_dir (see flexjoint.scenarios.cli), which is moved into place only once complete.  Outside
    # such a directory use flexjoint._io.atomic_write instead.
    path.write_text(json.dumps(jsonable(data), indent=2, allow_nan=False) + "\n")


def _units(sc) -> dict:
    return {f"{v}.{m.name}": m.unit for m in sc.model.metrics for v in (m.variants or sc.variants)}


def section(run, figures, interactive: str | None = None) -> dict:
    """The report section of a run (plain data: it crosses process boundaries)."""
    from flexjoint.report.interactive import scenario_bokeh

    sc = run.scenario
    return {
        "variants": [(v.name, v.label or v.name) for v in sc.model.variants],
        "interactive": scenario_bokeh(run) if interactive is None else interactive,
        "name": sc.name,
        "title": sc.title,
        "paper": sc.model.paper,
        "description": sc.model.description,
        "claims": run.claims,
        "metrics": run.metrics,
        "units": _units(sc),
        "diverged": run.diverged,
        "wall_s": run.wall_s,
        "figures": figures,
    }


def write_scenario_dir(run, d: str | os.PathLike, figures=None, command: str = "") -> dict:
    """Write one scenario run into the (existing, empty) directory ``d``; returns its
    report section (with the figures as PNG bytes)."""
    from flexjoint.report.figures import scenario_figures
    from flexjoint.report.html import render_report

    d = Path(d)
    sc = run.scenario
    figures = scenario_figures(run) if figures is None else figures
    (d / "timeseries").mkdir(parents=True, exist_ok=True)
    for v, res in run.results.items():
        res.to_parquet(d / "timeseries" / f"{v}.parquet")
    (d / "figures").mkdir(exist_ok=True)
    for i, (cap, png) in enumerate(figures):
        slug = re.sub(r"[^a-z0-9]+", "-", cap.lower()).strip("-")[:40] or "figure"
        (d / "figures" / f"{i + 1:02d}-{slug}.png").write_bytes(png)
    _write_json(
        d / "metrics.json",
        {
            "scenario": sc.name,
            "metrics": run.metrics,
            "units": _units(sc),
            "diverged": run.diverged,
            "wall_s": run.wall_s,
        },
    )
    _write_json(d / "claims.json", run.claims)
    (d / "scenario.toml.json").write_text(json.dumps(sc.raw, indent=2, default=str) + "\n")
    sec = section(run, figures)
    (d / "report.html").write_text(
        render_report([sec], title=f"flexjoint: {sc.name}", command=command)
    )
    return sec


def write_report_dir(sections: list[dict], d: str | os.PathLike, command: str = "") -> None:
    """Write the combined report, claims and metrics of a reproduce run into ``d``."""
    from flexjoint.report.html import render_report

    d = Path(d)
    claims = [c for s in sections for c in s["claims"]]
    _write_json(d / "claims.json", claims)
    _write_json(
        d / "metrics.json",
        {
            s["name"]: {"metrics": s["metrics"], "diverged": s["diverged"], "wall_s": s["wall_s"]}
            for s in sections
        },
    )
    (d / "report.html").write_text(render_report(sections, command=command))
