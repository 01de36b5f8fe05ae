"""The HTML fit report: one self-contained page (inline PNG figures) per identification.

Figures (matplotlib ``Figure`` objects, no pyplot state, Agg-safe):
:func:`bode_figure` -- the measured frequency response and the model, with the
coherence; :func:`stribeck_figure` -- the Stribeck curve with the plateau points;
:func:`validation_figure` -- the model against held-out data, with the fit %.  The page
is the template ``fit_report.html.j2`` of the project report's environment
(:mod:`flexjoint.report.pages`: its style, autoescaped), with the report's PNG encoding.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from flexjoint.report.figures import png_bytes
from flexjoint.report.html import fmt_value, png_figure
from flexjoint.report.pages import Markup, render_page

from .result import Identification

__all__ = ["bode_figure", "stribeck_figure", "validation_figure", "figures", "write_fit_report"]


def _figure(height: float) -> tuple[Any, Any]:
    """A figure of the report's width (7.5 in) and ``height`` [in] with one axis."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.5, height))
    return fig, fig.subplots()


def _finish(
    fig: Any,
    ax: Any,
    xlabel: str,
    ylabel: str,
    title: str,
    *,
    legend: bool = True,
    grid: str = "major",
) -> Any:
    """Label, grid (``grid``: the ticks it follows) and lay out a figure of
    :func:`_figure`; returns ``fig``."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, which=grid, alpha=0.3)
    if legend:
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def bode_figure(result: Identification) -> Any:
    """Measured response (dots, coloured by coherence) and the model's ZOH response."""
    from matplotlib.figure import Figure

    from flexjoint.design.responses import phase_deg

    from .forms import model_response

    fr = result.plots["frequency_response"]
    f = result.plots["form"]
    p = result.plots["p"]
    fig = Figure(figsize=(7.5, 6.5))
    ax1, ax2, ax3 = fig.subplots(3, 1, sharex=True, gridspec_kw={"height_ratios": [3, 2, 1.3]})
    ok = result.plots["band"]
    Gm = model_response(f, p, fr.omega, fr.Ts)
    ax1.loglog(
        fr.f[~ok], np.abs(fr.G[~ok]), ".", color="0.75", ms=3, label="measured (low coherence)"
    )
    ax1.loglog(fr.f[ok], np.abs(fr.G[ok]), ".", color="C0", ms=4, label="measured")
    ax1.loglog(fr.f, np.abs(Gm), "-", color="C3", lw=1.5, label="model")
    ax1.set_ylabel(f"|{result.info.get('output', 'y')} / ({result.info.get('input', 'u')})|")
    ax1.legend(fontsize=8)
    ax1.set_title(f"{f.name} model: measured ({fr.estimator}) and identified")
    ph = phase_deg(fr.G)
    ax2.semilogx(fr.f[ok], ph[ok], ".", color="C0", ms=4)
    ax2.semilogx(fr.f, phase_deg(Gm), "-", color="C3", lw=1.5)
    ax2.set_ylabel("phase [deg]")
    ax3.semilogx(fr.f, fr.coherence, "-", color="C2")
    ax3.axhline(0.6, color="0.5", lw=0.8, ls="--")
    ax3.set_ylim(0, 1.05)
    ax3.set_ylabel("coherence")
    ax3.set_xlabel("frequency [Hz]")
    for a in (ax1, ax2, ax3):
        a.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig


def stribeck_figure(result: Identification) -> Any:
    """The identified Stribeck curve with the plateau points (both signs)."""
    from .friction import stribeck

    pl = result.plots["plateaus"]
    e = result.estimates
    fig, ax = _figure(4.2)
    v = np.array([p[2] for p in pl])
    F = np.array([p[3] for p in pl])
    ax.semilogx(np.abs(v[v > 0]), F[v > 0], "o", color="C0", label="plateaus, v > 0")
    ax.semilogx(
        np.abs(v[v < 0]), -F[v < 0], "s", mfc="none", color="C1", label="plateaus, v < 0 (-F)"
    )
    if math.isfinite(e.get("f_c", math.nan)) and v.size:
        vs = e["v_s"] if math.isfinite(e["v_s"]) else 1.0
        fs = e["f_s"] if math.isfinite(e["f_s"]) else e["f_c"]
        grid = np.geomspace(np.abs(v).min() / 3, np.abs(v).max() * 1.5, 300)
        ax.semilogx(
            grid, stribeck(grid, e["f_c"], fs, vs, e["f_v"]), "-", color="C3", label="identified"
        )
    title = f"Stribeck curve ({result.info.get('kind', '?')} model)"
    return _finish(fig, ax, "motor speed |v| [rad/s]", "friction |F| [Nm]", title, grid="both")


def validation_figure(result: Identification) -> Any:
    """Model output against the held-out measurement."""
    v = result.plots["validation"]
    fig, ax = _figure(3.8)
    ax.plot(v["t"], v["y"], "-", color="C0", lw=1.2, label="measured (held out)")
    ax.plot(v["t"], v["yhat"], "--", color="C3", lw=1.0, label="model")
    ylabel = f"{result.info.get('output', 'y')} [rad]"
    return _finish(fig, ax, "t [s]", ylabel, f"held-out validation: fit {v['fit_percent']:.1f} %")


def presliding_figure(result: Identification) -> Any:
    """Friction against bristle deflection in the pre-sliding window (hysteresis)."""
    ps = result.plots["presliding"]
    fig, ax = _figure(3.8)
    for th, _v, _a, _g, Fr in ps["rows"]:
        ax.plot((th - th[0]) * 1e3, Fr, "-", lw=0.8, color="C0")
    title = f"pre-sliding: sigma0 = {ps['sigma0']:.4g} Nm/rad"
    return _finish(
        fig, ax, "motor displacement [mrad]", "u - tau_s - f_v v [Nm]", title, legend=False
    )


def motion_figures(result: Identification) -> list[tuple[str, Any]]:
    """Friction fitted from motion: predicted against measured, over time and over
    velocity."""
    m = result.plots["motion"]
    f1, ax = _figure(3.8)
    ax.plot(m["t"], m["measured"], "-", color="C0", lw=1.0, label="measured")
    ax.plot(m["t"], m["predicted"], "--", color="C3", lw=1.0, label=f"{m['kind']} model")
    _finish(
        f1,
        ax,
        "t [s]",
        "friction [Nm]",
        "friction over time (u - tau_s - B theta'' - bias, smoothed)",
    )
    f2, ax = _figure(3.8)
    k = m["sliding"]
    ax.plot(m["v"][k], m["measured"][k], ".", ms=2, color="C0", alpha=0.4, label="measured")
    ax.plot(m["curve_v"], m["curve_F"], "-", color="C3", lw=1.2, label=f"{m['kind']} model")
    title = "friction over velocity (rows without a reversal in their window)"
    _finish(f2, ax, "motor velocity [rad/s]", "friction [Nm]", title)
    return [
        ("Friction from motion: predicted and measured over time", f1),
        ("Friction from motion: predicted and measured over velocity", f2),
    ]


def figures(result: Identification) -> list[tuple[str, Any]]:
    """``(caption, Figure)`` for every plot the result has data for."""
    out = []
    if "frequency_response" in result.plots and "form" in result.plots:
        out.append(("Measured and model frequency response, with coherence", bode_figure(result)))
    if "motion" in result.plots:
        out += motion_figures(result)
    if result.plots.get("plateaus"):
        out.append(("Stribeck curve with the plateau points", stribeck_figure(result)))
    if "presliding" in result.plots:
        out.append(("Pre-sliding: friction against displacement", presliding_figure(result)))
    if "validation" in result.plots:
        out.append(("Time-domain validation on held-out data", validation_figure(result)))
    return out


def _result(r: Identification) -> dict:
    """The page's data of one result: estimates with their intervals, warnings, the
    scalar details, the figures (inline PNG) and the TOML fragment."""
    estimates = []
    for k, v in r.estimates.items():
        lo, hi = r.ci.get(k, (math.nan, math.nan))
        interval = f"[{fmt_value(lo)}, {fmt_value(hi)}]" if r.determined(k) else "not determined"
        estimates.append({"name": k, "value": fmt_value(v), "interval": interval})
    return {
        "model": r.model,
        "estimates": estimates,
        "warnings": list(r.warnings),
        "info": [
            (k, fmt_value(v))
            for k, v in r.info.items()
            if isinstance(v, (int, float, str)) and k != "toml_extra"
        ],
        "figures": [png_figure(cap, png_bytes(fig)) for cap, fig in figures(r)],
        "toml": r.to_toml(),
    }


#: the signature of a fit report: an existing file is replaced only if it holds it
GENERATOR = '<meta name=generator content="flexjoint identify">'


def render_fit_report(results: list[Identification], title: str, source: str) -> str:
    """The HTML page of one or more results (the template
    ``flexjoint/report/templates/fit_report.html.j2``)."""
    return render_page(
        "fit_report.html.j2",
        generator=Markup(GENERATOR),  # our own constant
        title=title,
        source=source,
        results=[_result(r) for r in results],
    )


def write_fit_report(
    results: Identification | list[Identification],
    path: str | os.PathLike,
    title: str = "",
    force: bool = False,
) -> str:
    """Write the report to ``path`` (atomically); returns the path.  An existing file
    is replaced only if it is such a report (:data:`GENERATOR`) or with ``force``."""
    from flexjoint._io import atomic_write, check_output_file

    check_output_file(path, mark=GENERATOR, force=force)

    rs = [results] if isinstance(results, Identification) else list(results)
    text = render_fit_report(
        rs, title or "flexjoint identification report", rs[0].info.get("source", "")
    )

    def write(tmp: str) -> None:
        with open(tmp, "w") as f:
            f.write(text)

    atomic_write(path, write)
    return os.fspath(path)
