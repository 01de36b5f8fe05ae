"""Run directories, written atomically.

A scenario directory holds ``metrics.json``, ``claims.json``, the time series
(``timeseries/<variant>.parquet``), ``figures/*.png`` and ``report.html``.  A reproduce
directory holds one scenario directory each plus the combined ``report.html``,
``claims.json`` and ``metrics.json``.

Everything is written into a hidden temporary sibling (``.<name>.tmp-<pid>-<random>``)
and moved into place only when complete; an interrupted run leaves at most such a
temporary folder, which the next run removes.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import secrets
import shutil
from pathlib import Path

__all__ = ["atomic_dir", "write_scenario_dir", "write_report_dir", "jsonable"]


def jsonable(x):
    """Replace non-finite floats by None (strict JSON), recursively."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    return x


def _write_json(path: Path, data) -> None:
    # A plain (non-atomic) write is enough: it is only called by write_scenario_dir and
    # write_report_dir, whose directory is always the temporary one of atomic_dir (see
    # flexjoint.scenarios.cli), which is moved into place only once complete.  Outside
    # such a directory use flexjoint._io.atomic_write instead.
    path.write_text(json.dumps(jsonable(data), indent=2, allow_nan=False) + "\n")


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def clean_stale(out: Path) -> None:
    """Remove temporary / old siblings of ``out`` left by runs that no longer exist."""
    pat = re.compile(rf"^\.{re.escape(out.name)}\.(tmp|old)-(\d+)-[0-9a-f]+$")
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        return
    for p in parent.iterdir():
        m = pat.match(p.name)
        if m and not _pid_alive(int(m.group(2))):
            shutil.rmtree(p, ignore_errors=True)


@contextlib.contextmanager
def atomic_dir(out: str | os.PathLike):
    """Yield a temporary directory; on success it replaces ``out`` (an existing ``out``
    is moved aside first, then removed); on error it is removed."""
    out = Path(out).absolute()
    out.parent.mkdir(parents=True, exist_ok=True)
    clean_stale(out)
    tag = f"{os.getpid()}-{secrets.token_hex(4)}"
    tmp = out.parent / f".{out.name}.tmp-{tag}"
    tmp.mkdir()
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    if out.exists():
        old = out.parent / f".{out.name}.old-{tag}"
        os.replace(out, old)
    os.replace(tmp, out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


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
