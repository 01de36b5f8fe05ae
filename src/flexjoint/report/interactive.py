"""Interactive figures of a scenario run (Bokeh, zoom, pan and a hover read-out),
embedded in the report with Bokeh's JavaScript inlined, so that the page works offline.

For each scenario: the ``[[plots]]`` of its file (time series, one colour per variant
and a dash per series or joint, so a ``theta_n`` drawn over ``theta`` stays visible;
Bode plots of the DOB variants' Q-filters, ``Q(s)`` wide and pale under ``Q(z)``
discretised as the variant runs it, in Hz), and a figure of the motor command ``u`` of
the variants no plot of the file shows it for, with the load (the external torques,
drawn once when the variants share it).  Every line is named ``"<variant>: <series>"``
for the hover read-out (series, t or f, value); the legend has one entry a variant and
one a dash (:class:`_Lines`), and a figure grows until its legend fits.  Long series
are reduced to the minimum and maximum of each of at most :data:`MAX_BUCKETS` buckets,
which keeps every peak.  :func:`scenario_bokeh` returns the HTML fragment (plain
strings, so it crosses process boundaries); :func:`bokeh_js` the inline library.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["scenario_bokeh", "bokeh_js", "envelope", "legend_height", "MAX_BUCKETS", "FIG_HEIGHT"]

#: a time series is reduced to min/max pairs of at most this many buckets
MAX_BUCKETS = 1500
_COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2"]
#: one dash a series or joint of a figure (a variant is a colour)
_DASHES: list[Any] = ["solid", "dashed", "dotted", "dashdot", [10, 3, 2, 3], [2, 5], [12, 4]]
_TOOLS = "pan,wheel_zoom,box_zoom,reset,save"
#: the height [px] of a figure whose legend fits (taller ones grow with their legend)
FIG_HEIGHT = 320


def bokeh_js() -> str:
    """The ``<script>`` elements of Bokeh's core library, inlined (no network)."""
    from bokeh.resources import Resources

    return Resources(mode="inline", components=["bokeh"]).render_js()


def envelope(
    t: np.ndarray, y: np.ndarray, buckets: int = MAX_BUCKETS
) -> tuple[np.ndarray, np.ndarray]:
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


def _figure(
    title: str,
    ylabel: str,
    x_range=None,
    log_x: bool = False,
    xlabel: str = "t [s]",
    x_name: str = "t",
    x_unit: str = "s",
):
    """A figure with zoom, pan and a hover read-out (series, x, value) of its lines."""
    from bokeh.models import HoverTool
    from bokeh.plotting import figure

    kw: dict[str, Any] = {}
    if x_range is not None:
        kw["x_range"] = x_range
    fig = figure(
        title=title,
        x_axis_label=xlabel,
        y_axis_label=ylabel,
        height=FIG_HEIGHT,
        sizing_mode="stretch_width",
        tools=_TOOLS,
        active_scroll="wheel_zoom",
        x_axis_type="log" if log_x else "linear",
        **kw,
    )
    fig.toolbar.logo = None
    fig.add_tools(
        HoverTool(
            tooltips=[
                ("series", "$name"),
                (x_name, f"@x{{%0.5g}} {x_unit}"),
                ("value", f"@y{{%0.5g}} {ylabel}"),
            ],
            formatters={"@x": "printf", "@y": "printf"},
            line_policy="nearest",
        )
    )
    return fig


class _Lines:
    """The lines of one figure and its legend, grouped: one entry a variant (its colour;
    a click hides all its lines) and, when the figure draws several series or joints,
    one entry a style (the dash of a series or joint, shown grey; a click hides those
    lines in every variant).  Each line is named ``"<variant>: <series>"`` for the hover
    read-out."""

    def __init__(self, fig):
        self.fig = fig
        self.by_group: dict[str, list] = {}
        self.by_style: dict[str, list] = {}
        self.style_of: dict[str, tuple[Any, float, float]] = {}

    def line(
        self,
        x,
        y,
        *,
        group: str,
        style: str,
        series: str,
        color: str,
        dash: Any,
        width: float,
        alpha: float = 1.0,
    ):
        from bokeh.models import ColumnDataSource

        src = ColumnDataSource({"x": np.asarray(x, float), "y": np.asarray(y, float)})
        r = self.fig.line(
            "x",
            "y",
            source=src,
            name=series,
            color=color,
            line_dash=dash,
            line_width=width,
            line_alpha=alpha,
        )
        self.by_group.setdefault(group, []).append(r)
        self.by_style.setdefault(style, []).append(r)
        self.style_of.setdefault(style, (dash, width, alpha))
        return r

    def of_variant(
        self,
        x: Any,
        y: Any,
        label: str,
        vi: int,
        style: str,
        k: int,
        *,
        widths: tuple[float, float],
    ) -> Any:
        """A line of variant ``label`` (``vi``: its index, which picks its colour) in its
        ``k``-th style (which picks the dash); ``widths``: of the first style, of the
        others."""
        return self.line(
            x,
            y,
            group=label,
            style=style,
            series=f"{label}: {style}",
            color=_COLOURS[vi % len(_COLOURS)],
            dash=_DASHES[k % len(_DASHES)],
            width=widths[0] if k == 0 else widths[1],
        )

    def _entry(self, label: str, rs: list, color: str, dash: Any, width: float, alpha: float):
        """A legend entry drawn by an empty sample line of its own style whose
        visibility (a click on the entry) is passed on to the lines ``rs``."""
        from bokeh.models import ColumnDataSource, CustomJS
        from bokeh.models.annotations import LegendItem

        sample = self.fig.line(
            "x",
            "y",
            source=ColumnDataSource({"x": [math.nan], "y": [math.nan]}),
            color=color,
            line_dash=dash,
            line_width=width,
            line_alpha=alpha,
        )
        sample.js_on_change(
            "visible",
            CustomJS(args={"lines": rs}, code="for (const r of lines) r.visible = cb_obj.visible"),
        )
        return LegendItem(label=label, renderers=[sample])

    def finish(self) -> None:
        from bokeh.models.annotations import Legend

        items = [
            self._entry(g, rs, rs[0].glyph.line_color, "solid", 2.0, 1.0)
            for g, rs in self.by_group.items()
        ]
        if len(self.by_style) > 1:
            items += [
                self._entry(style, rs, "#555555", dash, width, alpha)
                for style, rs in self.by_style.items()
                for dash, width, alpha in [self.style_of[style]]
            ]
        if not items:
            return
        legend = Legend(
            items=items,
            click_policy="hide",
            label_text_font_size="9pt",
            glyph_height=16,
            label_height=16,
            spacing=2,
        )
        self.fig.add_layout(legend, "right")
        # the whole legend fits in the figure: it grows with its entries
        self.fig.height = max(FIG_HEIGHT, legend_height(len(items)) + 90)


def legend_height(n: int) -> int:
    """The height [px] of a legend of ``n`` entries (as laid out by :class:`_Lines`:
    16-px entries, 2-px spacing, padding and margin)."""
    return 18 * n + 2 * 10 + 2 * 10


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
    lines = _Lines(fig)
    styles: dict[str, int] = {}
    for vi, v in enumerate(variants):
        res = run.results[v]
        if len(res) == 0:
            continue
        t = res.t
        m = np.ones_like(t, bool) if p.window is None else (t >= p.window[0]) & (t <= p.window[1])
        for expr in p.series:
            try:
                x = series(res, expr)
            except ParameterError:
                continue  # this variant does not log that block signal
            for j in _joints(x.shape[1], p.joint):
                style = expr + (f", joint {j + 1}" if x.shape[1] > 1 else "")
                k = styles.setdefault(style, len(styles))
                tt, yy = envelope(t[m], x[m, j])
                lines.of_variant(tt, yy, labels[v], vi, style, k, widths=(1.4, 2.0))
    lines.finish()
    return fig


def _drawn_u(sc, variants) -> set[str]:
    """The variants whose motor command ``u`` a time plot of the scenario already draws."""
    out: set[str] = set()
    for p in sc.model.plots:
        if p.kind == "time" and any(s.replace(" ", "") == "u" for s in p.series):
            out.update(v for v in (p.variants or sc.variants) if v in variants)
    return out


def _loads(run, variants) -> list[tuple[str, str, int, np.ndarray, np.ndarray]]:
    """``(owner, name, joint, t, load)`` of the non-zero external torques: once when
    the variants with a load all have the same one (a run that stopped early: the same
    up to its end), else one a variant (owner: the variant; for the shared one "" when
    every variant has it, else the names of those that do, in parentheses)."""
    found: dict[tuple[str, int], list[tuple[str, np.ndarray, np.ndarray]]] = {}
    for v in variants:
        res = run.results[v]
        for name in ("tau_ext_link", "tau_ext_motor"):
            a = getattr(res, name)
            for j in range(res.n):
                if np.any(a[:, j] != 0):
                    found.setdefault((name, j), []).append((v, res.t, a[:, j]))
    out = []
    for (name, j), runs in found.items():
        _, t0, a0 = max(runs, key=lambda r: len(r[1]))
        same = all(
            np.array_equal(t, t0[: len(t)]) and np.array_equal(a, a0[: len(a)]) for _, t, a in runs
        )
        if same:
            owner = "" if len(runs) == len(variants) else f"({', '.join(v for v, _, _ in runs)})"
            out.append((owner, name, j, t0, a0))
        else:
            out.extend((v, name, j, t, a) for v, t, a in runs)
    return out


def _torque_figure(run, variants, labels):
    """The motor command ``u`` of the variants no time plot shows it for, and the load
    (the external torques, drawn once when the variants share it); None: nothing left."""
    u_of = [v for v in variants if v not in _drawn_u(run.scenario, variants)]
    loads = _loads(run, variants)
    if not u_of and not loads:
        return None
    if u_of and loads:
        title = "Motor command u and the load (external torques) [Nm]"
    elif u_of:
        title = "Motor command u [Nm]"
    else:
        title = "The load (external torques) [Nm]"
    fig = _figure(title, "Nm")
    lines = _Lines(fig)
    for vi, v in enumerate(variants):
        res = run.results[v]
        if v not in u_of or len(res) == 0:
            continue
        for j in range(res.n):
            style = "u" + (f", joint {j + 1}" if res.n > 1 else "")
            tt, yy = envelope(res.t, res.u[:, j])
            lines.of_variant(tt, yy, labels[v], vi, style, j, widths=(1.3, 1.8))
    for owner, name, j, t, a in loads:
        style = name + (f", joint {j + 1}" if run.results[variants[0]].n > 1 else "")
        mine = owner in variants  # one variant's own load, in its colour
        tt, yy = envelope(t, a)
        lines.line(
            tt,
            yy,
            group=labels[owner] if mine else f"load {owner or '(all variants)'}",
            style=style,
            series=f"{labels[owner]}: {style}" if mine else f"load: {style}",
            color=_COLOURS[variants.index(owner) % len(_COLOURS)] if mine else "#222222",
            dash="dashed" if name == "tau_ext_link" else "dotted",
            width=2.0,
        )
    lines.finish()
    return fig


def _cartesian_figure(p, run, variants, labels):
    from flexjoint.scenarios.kinematics import cartesian_error

    fig = _figure(p.title or "End-effector position error", "mm")
    fig.yaxis.axis_label = "|x_d - x| [mm]"
    lines = _Lines(fig)
    for vi, v in enumerate(variants):
        res = run.results[v]
        if len(res) == 0 or res.diverged:
            continue
        tt, yy = envelope(res.t, cartesian_error(res, run.scenario) * 1e3)
        lines.of_variant(tt, yy, labels[v], vi, "|x_d - x|", 0, widths=(1.4, 1.4))
    lines.finish()
    return fig


def _bode_figures(p, sc, variants):
    from flexjoint.design import frequency_response
    from flexjoint.design.responses import magnitude_db, phase_deg
    from flexjoint.report.figures import dob_filters_of

    dobs = dob_filters_of(sc, variants)
    if not dobs:
        return []
    qs = [d.q for d in dobs]
    periods = [d.Ts for d in dobs]
    poles = [abs(complex(x)) for q in qs for x in np.atleast_1d(q.poles())]
    lo = min(poles) / 100 if poles else 1e-2
    hi = max(max(poles) * 100 if poles else 1e3, max(math.pi / Ts for Ts in periods))
    w = np.logspace(math.log10(lo), math.log10(hi), 600)
    f = w / (2 * math.pi)
    mag = _figure(
        p.title or "Q-filters",
        "dB",
        log_x=True,
        xlabel="frequency [Hz]",
        x_name="f",
        x_unit="Hz",
    )
    mag.yaxis.axis_label = "magnitude [dB]"
    phase = _figure(
        "phase of Q and Q(z)",
        "deg",
        x_range=mag.x_range,
        log_x=True,
        xlabel="frequency [Hz]",
        x_name="f",
        x_unit="Hz",
    )
    phase.yaxis.axis_label = "phase [deg]"
    lm, lp = _Lines(mag), _Lines(phase)
    for k, d in enumerate(dobs):
        c = _COLOURS[k % len(_COLOURS)]
        g = frequency_response(d.q, w)
        wz = w[w < math.pi / d.Ts]
        gz = frequency_response(d.qz, wz)
        z_label = f"Q(z) {d.method}, Ts = {d.Ts:g} s"
        q_label = f"Q ({d.filter})"
        # the continuous filter wide and pale under the discrete one, thin and dashed;
        # (style, legend text, dash, width, alpha) of each
        cont = ("Q", q_label, "solid", 4.0, 0.45)
        disc = ("Q(z)", z_label, "dashed", 1.6, 1.0)
        sens = ("1 - Q", "1 - Q", "dotted", 2.0, 1.0)  # the sensitivity S = 1 - Q
        fz = wz / (2 * math.pi)
        for lines, x, y, (style, text, dash, width, alpha) in (
            (lm, f, magnitude_db(g), cont),
            (lm, fz, magnitude_db(gz), disc),
            (lp, f, phase_deg(g), cont),
            (lp, fz, phase_deg(gz), disc),
            (lm, f, magnitude_db(1 - g), sens),
        ):
            lines.line(
                x,
                y,
                group=d.label,
                style=style,
                series=f"{d.label}: {text}",
                color=c,
                dash=dash,
                width=width,
                alpha=alpha,
            )
    mag.y_range.start = -80
    # the module that defines it: bokeh.models re-exports it through star imports its
    # type stubs do not carry
    from bokeh.models.annotations.geometry import Span

    for fig, lines in ((mag, lm), (phase, lp)):
        for Ts in sorted(set(periods)):
            fig.add_layout(
                Span(
                    location=0.5 / Ts,
                    dimension="height",
                    line_color="#555555",
                    line_dash="dotdash",
                    line_width=1,
                )
            )
        lines.finish()
    return [mag, phase]


def scenario_bokeh(run: Any) -> str:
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
        torque = _torque_figure(run, ran, labels)
        if torque is not None:
            figs.append(torque)
    if not figs:
        return ""
    script, divs = components(figs)
    body = "".join(f'<div class="bkfig">{d}</div>' for d in divs)
    return body + script
