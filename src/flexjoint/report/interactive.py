"""Interactive figures of a scenario run (Bokeh, zoom and pan), embedded in the report
with Bokeh's JavaScript inlined, so that the page works offline.

For each scenario: the ``[[plots]]`` of its file (time series, one colour per variant
and a dash per series, so a ``theta_n`` drawn over ``theta`` stays visible; Bode plots of
the DOB variants' Q-filters, continuous and discrete, in Hz), and always the motor
command ``u`` with the load (the external torques) per variant.  Long series are reduced
to the minimum and maximum of each of at most :data:`MAX_BUCKETS` buckets, which keeps
every peak.  :func:`scenario_bokeh` returns the HTML fragment (plain strings, so it
crosses process boundaries); :func:`bokeh_js` the inline library.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["scenario_bokeh", "bokeh_js", "envelope", "MAX_BUCKETS"]

#: a time series is reduced to min/max pairs of at most this many buckets
MAX_BUCKETS = 1500
_COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2"]
_DASHES = ["solid", "dashed", "dotted", "dashdot"]
_TOOLS = "pan,wheel_zoom,box_zoom,reset,save"


def bokeh_js() -> str:
    """The ``<script>`` elements of Bokeh's core library, inlined (no network)."""
    from bokeh.resources import Resources

    return Resources(mode="inline", components=["bokeh"]).render_js()


def envelope(t: np.ndarray, y: np.ndarray, buckets: int = MAX_BUCKETS):
    """``(t, y)`` reduced to the minimum and the maximum of each of ``buckets`` equal
    chunks, in time order (unchanged when short).

    >>> t = np.arange(10.0); y = np.array([0, 5, 1, 1, 1, 1, -3, 1, 1, 1.0])
    >>> envelope(t, y, 2)[1].tolist()
    [0.0, 5.0, 1.0, -3.0]
    """
    n = len(t)
    if n <= 2 * buckets:
        return t, y
    k = math.ceil(n / buckets)
    m = (n // k) * k
    yy = y[:m].reshape(-1, k)
    base = np.arange(0, m, k)
    lo = base + np.nanargmin(np.where(np.isnan(yy), np.inf, yy), axis=1)
    hi = base + np.nanargmax(np.where(np.isnan(yy), -np.inf, yy), axis=1)
    idx = np.sort(np.concatenate([lo, hi, np.arange(m, n)]))
    return t[idx], y[idx]


def _figure(title: str, ylabel: str, x_range=None, log_x: bool = False, xlabel: str = "t [s]"):
    from bokeh.plotting import figure

    kw: dict[str, Any] = {}
    if x_range is not None:
        kw["x_range"] = x_range
    fig = figure(
        title=title,
        x_axis_label=xlabel,
        y_axis_label=ylabel,
        height=320,
        sizing_mode="stretch_width",
        tools=_TOOLS,
        active_scroll="wheel_zoom",
        x_axis_type="log" if log_x else "linear",
        **kw,
    )
    fig.toolbar.logo = None
    return fig


def _finish(fig) -> None:
    if fig.legend:
        fig.legend.click_policy = "hide"
        fig.legend.label_text_font_size = "9pt"
        fig.add_layout(fig.legend[0], "right")


def _joints(n: int, joint) -> list[int]:
    if joint == "all":
        return list(range(n))
    return [joint] if isinstance(joint, int) else list(joint)


def _time_figure(p, run, variants, labels):
    from flexjoint.errors import ParameterError
    from flexjoint.scenarios.series import series, series_names
    from flexjoint.sim.result import SimulationResult

    units = {SimulationResult.unit_of(series_names(s)[0]) for s in p.series}
    ylabel = p.ylabel or (", ".join(sorted(u for u in units if u)) or "value")
    fig = _figure(p.title or ", ".join(p.series), ylabel)
    for vi, v in enumerate(variants):
        res = run.results[v]
        if len(res) == 0:
            continue
        t = res.t
        m = np.ones_like(t, bool) if p.window is None else (t >= p.window[0]) & (t <= p.window[1])
        for si, expr in enumerate(p.series):
            try:
                x = series(res, expr)
            except ParameterError:
                continue  # this variant does not log that block signal
            for j in _joints(x.shape[1], p.joint):
                tt, yy = envelope(t[m], x[m, j])
                label = (
                    labels[v]
                    + (f" {expr}" if len(p.series) > 1 else "")
                    + (f" [{j}]" if x.shape[1] > 1 else "")
                )
                fig.line(
                    tt,
                    yy,
                    color=_COLOURS[vi % len(_COLOURS)],
                    line_dash=_DASHES[si % len(_DASHES)],
                    line_width=2.2 if si else 1.4,
                    legend_label=label,
                )
    _finish(fig)
    return fig


def _torque_figure(run, variants, labels):
    """u (solid) and the load (the external torques, dashed) of every variant."""
    fig = _figure("Motor command u and the load [Nm]", "torque [Nm]")
    for vi, v in enumerate(variants):
        res = run.results[v]
        if len(res) == 0:
            continue
        c = _COLOURS[vi % len(_COLOURS)]
        for j in range(res.n):
            suffix = f" [{j}]" if res.n > 1 else ""
            tt, yy = envelope(res.t, res.u[:, j])
            fig.line(tt, yy, color=c, line_width=1.3, legend_label=f"{labels[v]} u{suffix}")
            for name, dash in (("tau_ext_link", "dashed"), ("tau_ext_motor", "dotted")):
                load = getattr(res, name)[:, j]
                if np.any(load != 0):
                    tt, yy = envelope(res.t, load)
                    fig.line(
                        tt,
                        yy,
                        color=c,
                        line_dash=dash,
                        line_width=2.0,
                        legend_label=f"{labels[v]} {name}{suffix}",
                    )
    _finish(fig)
    return fig


def _cartesian_figure(p, run, variants, labels):
    from flexjoint.scenarios.kinematics import cartesian_error

    fig = _figure(p.title or "End-effector position error", "|x_d - x| [mm]")
    for vi, v in enumerate(variants):
        res = run.results[v]
        if len(res) == 0 or res.diverged:
            continue
        tt, yy = envelope(res.t, cartesian_error(res, run.scenario) * 1e3)
        fig.line(tt, yy, color=_COLOURS[vi % len(_COLOURS)], line_width=1.4, legend_label=labels[v])
    _finish(fig)
    return fig


def _bode_figures(p, sc, variants):
    from flexjoint.design import discretize, frequency_response
    from flexjoint.report.figures import _dob_period, _q_filters

    qs = _q_filters(sc, variants)
    if not qs:
        return []
    Ts = _dob_period(sc, variants)
    poles = [abs(complex(x)) for q in qs.values() for x in np.atleast_1d(q.poles())]
    lo = min(poles) / 100 if poles else 1e-2
    hi = max(max(poles) * 100 if poles else 1e3, math.pi / Ts if Ts else 0.0)
    w = np.logspace(math.log10(lo), math.log10(hi), 600)
    mag = _figure(p.title or "Q-filters", "magnitude [dB]", log_x=True, xlabel="frequency [Hz]")
    phase = _figure(
        "phase of Q", "phase [deg]", x_range=mag.x_range, log_x=True, xlabel="frequency [Hz]"
    )
    for k, (label, q) in enumerate(qs.items()):
        c = _COLOURS[k % len(_COLOURS)]
        g = frequency_response(q, w)
        f = w / (2 * math.pi)
        mag.line(f, 20 * np.log10(np.abs(g)), color=c, line_width=2, legend_label=f"Q {label}")
        mag.line(
            f,
            20 * np.log10(np.maximum(np.abs(1 - g), 1e-12)),
            color=c,
            line_dash="dotted",
            line_width=2,
            legend_label=f"1 - Q {label}",
        )
        phase.line(f, np.degrees(np.unwrap(np.angle(g))), color=c, line_width=2, legend_label=label)
        if Ts:
            wz = w[w < math.pi / Ts]
            gz = frequency_response(discretize(q, Ts, "zoh"), wz)
            mag.line(
                wz / (2 * math.pi),
                20 * np.log10(np.abs(gz)),
                color=c,
                line_dash="dashed",
                legend_label=f"Q(z) zoh, Ts = {Ts:g} s",
            )
    mag.y_range.start = -80
    for fig in (mag, phase):
        _finish(fig)
    return [mag, phase]


def scenario_bokeh(run) -> str:
    """The HTML fragment (``<div>`` elements and their ``<script>``) of the interactive
    figures of one scenario run; "" when there is nothing to draw."""
    from bokeh.embed import components

    sc = run.scenario
    labels = {v.name: (v.label or v.name) for v in sc.model.variants}
    ran = [v for v in sc.variants if v in run.results]
    figs: list = []
    for p in sc.model.plots:
        variants = [v for v in (p.variants or sc.variants) if v in run.results or p.kind == "bode"]
        if p.kind == "time":
            figs.append(_time_figure(p, run, [v for v in variants if v in run.results], labels))
        elif p.kind == "bode":
            figs.extend(_bode_figures(p, sc, variants))
        else:
            figs.append(
                _cartesian_figure(p, run, [v for v in variants if v in run.results], labels)
            )
    if ran:
        figs.append(_torque_figure(run, ran, labels))
    if not figs:
        return ""
    script, divs = components(figs)
    body = "".join(f'<div class="bkfig">{d}</div>' for d in divs)
    return body + script
