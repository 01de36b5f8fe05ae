"""The DOB designer as a Bokeh server application on 127.0.0.1.

One document per browser tab: the inputs on the left (``tau`` slid or typed, within the
sampling rule ``tau > Ts``) with the verdict of the sampled loop; on the right, a first
tab with the Bode plots of ``Q``, ``1 - Q`` and the discrete ``Q(z)`` (with ``1/|W|`` of
the uncertainty interval and the Nyquist frequency) and the closed-loop run (angles with
``theta_n``, torques with the load), and a second tab with the loop view
(:func:`flexjoint.app.model.loop_view`: the open loop's Bode plot with its margins, the
closed-loop poles in the z plane, the Nyquist plot on the indented contour).  Every change recomputes in the server process (:mod:`flexjoint.app.model`) and
pushes the new data; the document title counts the updates (``flexjoint app · update
N``), which the browser test watches.

Under the server the computations and the saves run on worker threads, never on the
event loop that serves every session: a change shows "computing…" and the results
arrive on the loop when they are ready; one computation runs at a time for a document,
and the changes that arrive meanwhile (a held arrow key) are coalesced into one more, of
the newest values.  Only the columns whose values changed are sent to the page.  A bad
value is shown in one line beside its field, without a server path; no callback raises.
The identified model is a file uploaded through the page or one of the regular files of
the folder named by ``flexjoint app --data DIR`` (:class:`flexjoint.app.model.DataFolder`).
"""

from __future__ import annotations

import errno
import html
import logging
import math
import os
import re
import socket
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, Future, ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from flexjoint.app import model as M
from flexjoint.design.specs import METHODS
from flexjoint.errors import FlexjointError, ParameterError

log = logging.getLogger("flexjoint.app")

__all__ = ["make_document", "serve", "free_port", "TITLE"]

TITLE = "flexjoint app"
#: at most this many samples of a time series are sent to the browser
MAX_POINTS = 3000
#: tau slider range [s] and step by DOB (its start is raised above Ts: :func:`flexjoint.app.model.tau_range`)
TAU_RANGE = M.TAU_RANGE
#: the largest message a browser may send (an uploaded file travels base64-encoded in
#: one): 4 MiB; a file above :data:`flexjoint.app.model.MAX_MODEL_BYTES` but below this
#: gets its one-line refusal beside the field, a larger message closes that tab's session
WEBSOCKET_MAX_BYTES = 4 << 20
#: worker threads of the computations and saves, shared by the sessions
WORKERS = 2
#: the fields with an error line beside them
FIELDS = ("plant", "num", "den", "identified", "q", "tau", "ts", "method", "interval")
_LABELS = {
    "plant": "plant",
    "num": "Pn numerator",
    "den": "Pn denominator",
    "identified": "identified model",
    "q": "Q family",
    "tau": "τ",
    "ts": "Ts",
    "method": "discretisation",
    "interval": "uncertainty",
}
#: the fields of the ParameterError names (the last part of a dotted name counts too)
_FIELD_OF = {
    "plant": "plant",
    "Pn numerator": "num",
    "Pn denominator": "den",
    "identified model": "identified",
    "Q": "q",
    "order": "q",
    "tau": "tau",
    "Ts": "ts",
    "rate_hz": "ts",
    "method": "method",
    "interval": "interval",
}
#: the tools of every figure of the page
_TOOLS = "pan,wheel_zoom,box_zoom,reset,save"
#: the colours of the figures' lines (matplotlib's first ones, and grey for "PD alone")
BLUE, ORANGE, GREEN, RED, PURPLE, GREY = (
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#999999"
)  # fmt: skip


def _glyph(method: str, *args: Any, **keywords: Any) -> tuple[str, tuple, dict[str, Any]]:
    """A call of a figure's ``method`` (``line``, ``scatter``, ``add_layout``, ...) for
    :func:`_plot` to make."""
    return method, args, keywords


def _plot(
    figure: Callable[..., Any],
    name: str,
    title: Any,
    axes: tuple[str, str],
    size: tuple[int, int],
    glyphs: Sequence[tuple[str, tuple, dict[str, Any]]],
    legend: dict[str, Any] | None = None,
    **options: Any,
) -> Any:
    """One figure of the page from its spec: its ``name`` and ``title``, ``axes`` the
    (x, y) labels, ``size`` (width, height) [px], ``glyphs`` what it draws in this order,
    each a call of a method of the figure (:func:`_glyph`; ``add_layout`` places an
    annotation), ``legend`` the attributes of its legend (``right=True``: the
    legend beside the plot), ``options`` the figure's other keywords (axis type, ranges,
    aspect)."""
    fig = figure(
        title=title,
        x_axis_label=axes[0],
        y_axis_label=axes[1],
        width=size[0],
        height=size[1],
        tools=_TOOLS,
        name=name,
        **options,
    )
    for method, args, keywords in glyphs:
        getattr(fig, method)(*args, **keywords)
    settings = dict(legend or {})
    right = settings.pop("right", False)
    for key, value in settings.items():
        setattr(fig.legend, key, value)
    if right:
        fig.add_layout(fig.legend[0], "right")
    return fig


#: an absolute path of two parts or more (not the "/" of a unit or a fraction)
_PATH = re.compile(r"(?<![\w.)\]|])/[^\s/'\"<>]+(?:/[^\s/'\"<>]+)+/?")


def _ms(ts: float) -> str:
    return M.ts_label(ts)


def public_text(text: str, limit: int = 300) -> str:
    """``text`` in one line, without server paths (each absolute path shows as its last
    part), at most ``limit`` characters.

    >>> public_text("identified model: [Errno 2] No such file: '/srv/x/model.json'")
    "identified model: [Errno 2] No such file: 'model.json'"
    >>> public_text("Pn: got [1.0] / [2.0, 0.0], expected 1/(Bn s^2) in Nm/rad")
    'Pn: got [1.0] / [2.0, 0.0], expected 1/(Bn s^2) in Nm/rad'
    """
    one = " ".join(str(text).split())
    one = _PATH.sub(lambda m: os.path.basename(m.group(0).rstrip("/")), one)
    return one if len(one) <= limit else one[: limit - 1] + "…"


def _options(items) -> list[Any]:
    """A Select's options (values, or (value, label) pairs)."""
    return list(items)


def _decimate(n: int) -> slice:
    return slice(None, None, max(1, math.ceil(n / MAX_POINTS)))


class Designer:
    """The widgets, figures and data sources of one document, and their updates.

    ``data``: the folder of identified models offered by the page (or None: upload
    only).  ``force``: save into ``out_dir`` although it holds files flexjoint did not
    write (never replacing one: saves take free numbered names).  ``executor``: where the computations and saves run (the server's worker
    threads; None: in the caller, as the tests and the benchmark do).
    """

    def __init__(
        self,
        doc,
        out_dir: Path,
        data: M.DataFolder | None = None,
        executor: Executor | None = None,
        force: bool = False,
    ):
        from bokeh.layouts import column, row
        from bokeh.models.annotations.geometry import Span
        from bokeh.models.annotations.labels import Title
        from bokeh.models.ranges import DataRange1d
        from bokeh.models.sources import ColumnDataSource
        from bokeh.models.widgets.buttons import Button
        from bokeh.models.widgets.inputs import FileInput, Select, TextInput
        from bokeh.models.widgets.markups import Div
        from bokeh.models.widgets.sliders import RangeSlider, Slider
        from bokeh.plotting import figure

        self.doc = doc
        self.out_dir = out_dir
        self.data = data
        self.executor = executor
        self.force = force  # --force: the folder may hold files flexjoint did not write
        self.updates = 0
        self._quiet = False
        self._generation = 0  # of the latest computation asked for
        self._busy = False  # a computation runs (under the server)
        self._dirty = False  # the widgets changed while it ran
        self._identified: tuple | None = None  # (num, den, name) of the chosen file
        self.inputs = M.defaults("kim")  # of the plots shown
        self._shown = self.inputs  # of the widgets
        inp = self.inputs
        w = 300
        self.plant = Select(
            title="plant (nominal model Pn)",
            value=inp.plant,
            options=_options(M.PLANTS.items()),
            width=w,
            name="plant",
        )
        self.num = TextInput(title="Pn numerator", value="0.095", width=w, name="num")
        self.den = TextInput(title="Pn denominator", value="1 0 -5.57", width=w, name="den")
        self.upload = FileInput(
            title=f"identified model: upload a JSON file (at most {M.MAX_MODEL_BYTES >> 20} MiB)",
            accept=".json,application/json",
            width=w,
            name="upload",
        )
        names = data.names() if data is not None else []
        self.data_file = Select(
            title="identified model: a file of the data folder",
            value="",
            options=_options([("", "(choose a file)"), *((n, n) for n in names)]),
            width=w,
            name="data_file",
        )
        self.q = Select(
            title="Q family", value=inp.q, options=_options(M.Q_CHOICES[inp.dob]), width=w, name="q"
        )
        lo, hi, step = M.tau_range(inp.dob, inp.Ts)
        self.tau = Slider(
            title="τ [s]",
            start=lo,
            end=hi,
            step=step,
            value=inp.tau,
            format="0[.]0000",
            width=w,
            name="tau",
        )
        self.tau_text = TextInput(
            title="τ [s] typed (Enter): above Ts, the sampling rule",
            value=f"{inp.tau:g}",
            width=w,
            name="tau_text",
        )
        self.ts = Select(
            title="Ts (controller period)",
            value=_ms(inp.Ts),
            options=_options(_ms(t) for t in M.TS_CHOICES),
            width=w,
            name="ts",
        )
        self.method = Select(
            title="discretisation",
            value=inp.method,
            options=_options(METHODS),
            width=w,
            name="method",
        )
        self.interval = RangeSlider(
            title="uncertainty: den(Pn) × [lo, hi]",
            start=0.5,
            end=1.5,
            step=0.05,
            value=inp.interval,
            width=w,
            name="interval",
        )
        self.save_json = Button(label="save design (JSON)", width=w, name="save_json")
        self.save_toml = Button(label="save scenario (TOML)", width=w, name="save_toml")
        self.save_c = Button(label="export C", width=w, name="save_c", visible=M.export_available())
        self.info = Div(text="", width=w, name="info")
        self.status = Div(text="", width=w, name="status")
        self.verdict = Div(text="", width=w, name="verdict")
        self.errors = {
            k: Div(
                text="",
                width=w,
                name=f"{k}_error",
                visible=False,
                styles={"color": "#a4161a", "font-size": "0.9em", "margin-top": "0"},
            )
            for k in FIELDS
        }
        for wdg in (self.num, self.den, self.upload, self.data_file):
            wdg.visible = False

        self.bode_src = ColumnDataSource(
            {k: [] for k in ("f", "q_db", "s_db", "q_deg")}, name="bode_src"
        )
        self.bodez_src = ColumnDataSource(
            {k: [] for k in ("f", "q_db", "s_db", "q_deg")}, name="bodez_src"
        )
        self.dob_src = ColumnDataSource(
            {k: [] for k in ("t", "theta", "theta_n", "q", "u", "load", "d_hat")}, name="dob_src"
        )
        self.pd_src = ColumnDataSource({k: [] for k in ("t", "q", "u")}, name="pd_src")
        self.w_src = ColumnDataSource({"f": [], "db": []}, name="w_src")
        self._loop_view(figure, ColumnDataSource, Title, Span)

        bode, bodez, dob, pd = self.bode_src, self.bodez_src, self.dob_src, self.pd_src
        self.nyq_span = Span(dimension="height", location=1.0, line_color="black", line_alpha=0.5)
        # continuous filters solid and wide, discrete ones dashed: source, legend suffix, style
        kinds = ((bode, "", {"line_width": 2}), (bodez, "(z)", {"line_dash": "dashed"}))
        mag = _plot(
            figure, "bode_mag", "Bode: |Q|, |1 − Q| (solid), discrete (dashed)",
            ("frequency [Hz]", "magnitude [dB]"), (760, 260),
            [
                *(
                    _glyph("line", "f", column, source=src, color=color,
                           legend_label=label + suffix, **style)
                    for src, suffix, style in kinds
                    for column, color, label in (("q_db", BLUE, "Q"), ("s_db", ORANGE, "1 − Q"))
                ),
                _glyph("add_layout", self.nyq_span),
                _glyph("line", "f", "db", source=self.w_src, color=RED, line_dash="dotted",
                       line_width=2, legend_label="1/|W| (robust: |Q| below)"),
            ],
            {"click_policy": "hide", "right": True},
            x_axis_type="log", y_range=DataRange1d(start=-80),
        )  # fmt: skip
        phase = _plot(
            figure, "bode_phase", "phase of Q", ("frequency [Hz]", "phase [deg]"), (760, 200),
            [
                _glyph("line", "f", "q_deg", source=src, color=BLUE, **style)
                for src, _, style in kinds
            ],
            x_axis_type="log", x_range=mag.x_range,
        )  # fmt: skip
        self.angles_title = Title(text="closed loop: angles")
        self.angles = _plot(
            figure, "angles", self.angles_title, ("t [s]", "angle [rad]"), (760, 240),
            [
                _glyph("line", "t", "q", source=pd, color=GREY, legend_label="q, PD alone"),
                _glyph("line", "t", "theta", source=dob, color=BLUE, line_width=2,
                       legend_label="θ"),
                _glyph("line", "t", "theta_n", source=dob, color=RED, line_dash="dashed",
                       line_width=2, legend_label="θ_n"),
                _glyph("line", "t", "q", source=dob, color=GREEN, legend_label="q"),
            ],
            {"click_policy": "hide", "right": True},
        )  # fmt: skip
        torques = _plot(
            figure, "torques", "closed loop: torques", ("t [s]", "torque [Nm]"), (760, 220),
            [
                _glyph("line", "t", "u", source=pd, color=GREY, legend_label="u, PD alone"),
                _glyph("line", "t", "u", source=dob, color=BLUE, line_width=2, legend_label="u"),
                _glyph("line", "t", "load", source=dob, color="#000000", line_dash="dashed",
                       legend_label="load"),
                _glyph("line", "t", "d_hat", source=dob, color=PURPLE, line_dash="dotted",
                       legend_label="d̂ (classic DOB)"),
            ],
            {"click_policy": "hide", "right": True},
            x_range=self.angles.x_range,
        )  # fmt: skip

        choosers: tuple[Any, ...] = (self.plant, self.q, self.ts, self.method)
        for wdg in choosers + (self.num, self.den):
            wdg.on_change("value", self._changed)
        self.upload.on_change("value", self._upload_changed)
        self.data_file.on_change("value", self._data_chosen)
        self.tau.on_change("value_throttled", self._changed)
        self.tau_text.on_change("value", self._tau_typed)
        self.interval.on_change("value_throttled", self._changed)
        self.save_json.on_click(self._save_json)
        self.save_toml.on_click(self._save_toml)
        self.save_c.on_click(self._save_c)

        e = self.errors
        controls = column(
            Div(text="<h2 style='margin:0'>flexjoint DOB designer</h2>"),
            self.plant,
            e["plant"],
            self.num,
            e["num"],
            self.den,
            e["den"],
            self.upload,
            self.data_file,
            e["identified"],
            self.q,
            e["q"],
            self.tau,
            self.tau_text,
            e["tau"],
            self.ts,
            e["ts"],
            self.method,
            e["method"],
            self.interval,
            e["interval"],
            self.verdict,
            self.info,
            self.save_json,
            self.save_toml,
            self.save_c,
            self.status,
        )
        from bokeh.models.layouts import TabPanel, Tabs

        lmag, lphase, zp, ny = self.loop_figures
        self.views = Tabs(
            tabs=[
                TabPanel(
                    child=column(mag, phase, self.angles, torques), title="DOB and closed loop"
                ),
                TabPanel(child=column(lmag, lphase, row(zp, ny)), title="loop view (sampled)"),
            ],
            name="views",
        )
        # the loop view's data travel when its tab is shown: a hidden figure needs none,
        # and the shown figures repaint sooner without them (the verdict is always sent)
        self._loop_shown: Any = None
        self._loop_pending: Any = None
        self.views.on_change("active", lambda attr, old, new: self._show_loop())
        doc.add_root(row(controls, self.views))
        doc.title = TITLE
        if executor is None:
            self.refresh()
        else:  # the first computation once the session runs (its results come back to it)
            self.status.text = "<span style='color:#8a6d00'>computing…</span>"
            doc.add_next_tick_callback(self.refresh)

    # --- the loop view ------------------------------------------------------------------
    def _loop_view(self, figure, ColumnDataSource, Title, Span) -> None:
        """The figures of the sampled loop (like a control-system designer's): the open
        loop's Bode plot with its margins, the closed-loop poles in the z plane with the
        unit circle, and the Nyquist plot on the indented contour with the -1 region."""
        cols = ("f", "l_db", "l_deg", "lo_db", "lo_deg", "pd_db", "pd_deg")
        self.loop_src = loop = ColumnDataSource({k: [] for k in cols}, name="loop_src")
        self.gm_src = ColumnDataSource({k: [] for k in ("x0", "y0", "x1", "y1")}, name="gm_src")
        self.pm_src = ColumnDataSource({k: [] for k in ("x0", "y0", "x1", "y1")}, name="pm_src")
        self.poles_src = ColumnDataSource({"x": [], "y": []}, name="poles_src")
        self.vpoles_src = ColumnDataSource({"x": [], "y": []}, name="vpoles_src")
        nq = ("re", "im", "re_neg", "im_neg", "re_far", "im_far")
        self.nyq_src = nyq = ColumnDataSource({k: [] for k in nq}, name="nyq_src")
        self.loop_title = Title(
            text="open loop L = C·P at the plant input (sampled)", name="loop_title"
        )
        self.loop_nyq_span = Span(
            dimension="height", location=1.0, line_color="black", line_alpha=0.5
        )
        # the three loops of both Bode axes: key of the columns, colour, dash, legend
        loops = (
            ("l", BLUE, "solid", "L = C·P (PD + DOB)"),
            ("lo", GREEN, "dashed", "outer loop (PD; DOB closed)"),
            ("pd", GREY, "dotted", "PD alone"),
        )
        mag = _plot(
            figure, "loop_mag", self.loop_title, ("frequency [Hz]", "|L| [dB]"), (880, 260),
            [
                *(
                    _glyph("line", "f", f"{key}_db", source=loop, color=color, line_dash=dash,
                           line_width=2, legend_label=label)
                    for key, color, dash, label in loops
                ),
                _glyph("add_layout",
                       Span(dimension="width", location=0.0, line_color="black", line_alpha=0.4)),
                _glyph("segment", "x0", "y0", "x1", "y1", source=self.gm_src, color=RED,
                       line_width=3, legend_label="gain margin"),
                _glyph("add_layout", self.loop_nyq_span),
            ],
            {"click_policy": "hide", "label_text_font_size": "8pt", "right": True},
            x_axis_type="log",
        )  # fmt: skip
        self.loop_phase_title = Title(text="phase of L", name="loop_phase_title")
        phase = _plot(
            figure, "loop_phase", self.loop_phase_title, ("frequency [Hz]", "phase [deg]"),
            (880, 220),
            [
                *(
                    _glyph("line", "f", f"{key}_deg", source=loop, color=color, line_dash=dash,
                           line_width=2)
                    for key, color, dash, _ in loops
                ),
                _glyph("segment", "x0", "y0", "x1", "y1", source=self.pm_src, color=RED,
                       line_width=3, legend_label="phase margin"),
            ],
            {"location": "bottom_left", "label_text_font_size": "8pt"},
            x_axis_type="log", x_range=mag.x_range,
        )  # fmt: skip
        self.zplane_title = Title(text="closed-loop poles (z plane)", name="zplane_title")
        t = np.linspace(0.0, 2 * math.pi, 241)
        zp = _plot(
            figure, "zplane", self.zplane_title, ("Re z", "Im z"), (430, 420),
            [
                _glyph("line", np.cos(t), np.sin(t), color="black", line_alpha=0.6,
                       legend_label="|z| = 1"),
                _glyph("scatter", "x", "y", source=self.vpoles_src, marker="circle", size=4,
                       color=GREY, legend_label="vertices of the uncertainty box"),
                _glyph("scatter", "x", "y", source=self.poles_src, marker="x", size=11,
                       line_width=2, color=BLUE, legend_label="nominal plant"),
            ],
            {"location": "top_left", "label_text_font_size": "8pt", "background_fill_alpha": 0.6},
            match_aspect=True,
        )  # fmt: skip
        self.nyquist_title = Title(text="Nyquist of L (indented contour)", name="nyquist_title")
        ny = _plot(
            figure, "nyquist", self.nyquist_title, ("Re L", "Im L"), (450, 420),
            [
                _glyph("ellipse", x=-1.0, y=0.0, width=1.0, height=1.0, fill_color=RED,
                       fill_alpha=0.12, line_color=RED, line_alpha=0.5,
                       legend_label="|1 + L| < 0.5 (|S| > 6 dB)"),
                _glyph("line", "re", "im", source=nyq, color=BLUE, line_width=2,
                       legend_label="ω > 0"),
                _glyph("line", "re_neg", "im_neg", source=nyq, color=BLUE, line_dash="dotted",
                       legend_label="ω < 0"),
                _glyph("line", "re_far", "im_far", source=nyq, color=ORANGE, line_dash="dashed",
                       legend_label="|L| > 10, drawn compressed"),
                _glyph("scatter", [-1.0], [0.0], marker="cross", size=14, line_width=2,
                       color=RED, legend_label="−1"),
            ],
            {"location": "top_left", "label_text_font_size": "8pt", "click_policy": "hide",
             "background_fill_alpha": 0.6},
            match_aspect=True,
        )  # fmt: skip
        self.loop_figures = (mag, phase, zp, ny)

    def _push_loop(self, lv: dict, verdict: dict) -> None:
        colour = {"red": "#a4161a", "amber": "#8a6d00", "green": "#146c2e"}[verdict["level"]]
        back = {"red": "#fde2e1", "amber": "#fff3cd", "green": "#e3f4e6"}[verdict["level"]]
        self.verdict.text = (
            f"<div style='color:{colour};background:{back};border:1px solid {colour};"
            f"padding:4px 6px;border-radius:4px'><b>{html.escape(verdict['text'])}</b></div>"
        )
        self._loop_pending = lv
        if self.views.active == 1:
            self._show_loop()

    def _show_loop(self) -> None:
        """Send the newest loop view to its figures, when its tab is shown."""
        lv = self._loop_pending
        if self.views.active != 1 or lv is None or lv is self._loop_shown:
            return
        self._loop_shown = lv
        self._draw_loop(lv)

    def _draw_loop(self, lv: dict) -> None:
        empty4: dict[str, list] = {k: [] for k in ("x0", "y0", "x1", "y1")}
        if "error" in lv:
            self._send(self.loop_src, {k: [] for k in self.loop_src.data})
            self._send(self.gm_src, empty4)
            self._send(self.pm_src, dict(empty4))
            self._send(self.poles_src, {"x": [], "y": []})
            self._send(self.vpoles_src, {"x": [], "y": []})
            self._send(self.nyq_src, {k: [] for k in self.nyq_src.data})
            self.loop_title.text = "open loop: not analysed"
            return
        self._send(self.loop_src, {k: lv[k] for k in self.loop_src.data})
        self.loop_nyq_span.location = lv["nyquist_hz"]
        m = lv["margins"]
        gm_ok = math.isfinite(m["gm_db"])
        pm_ok = math.isfinite(m["pm_deg"])
        self._send(
            self.gm_src,
            (
                {"x0": [m["f_pc_hz"]], "y0": [-m["gm_db"]], "x1": [m["f_pc_hz"]], "y1": [0.0]}
                if gm_ok
                else empty4
            ),
        )
        if pm_ok:
            lf = np.log(lv["f"])
            p = float(np.interp(math.log(m["f_gc_hz"]), lf, lv["l_deg"]))
            self._send(
                self.pm_src,
                {
                    "x0": [m["f_gc_hz"]],
                    "y0": [p],
                    "x1": [m["f_gc_hz"]],
                    "y1": [p - m["pm_deg"]],
                },
            )
        else:
            self._send(self.pm_src, dict(empty4))
        gm = f"GM {m['gm_db']:.3g} dB at {m['f_pc_hz']:.3g} Hz" if gm_ok else "GM ∞"
        pm = f"PM {m['pm_deg']:.3g}° at {m['f_gc_hz']:.3g} Hz" if pm_ok else "PM ∞"
        self.loop_title.text = f"open loop L = C·P at the plant input (sampled): {gm}, {pm}"
        o = lv["outer_margins"]
        opm = f"{o['pm_deg']:.3g}°" if math.isfinite(o["pm_deg"]) else "∞"
        ogm = f"{o['gm_db']:.3g} dB" if math.isfinite(o["gm_db"]) else "∞"
        self.loop_phase_title.text = (
            f"phase of L; outer loop: GM {ogm}, PM {opm}; min |1 + L| = {m['sm']:.3g}"
        )
        poles, vp = lv["poles"], lv["vertex_poles"]
        self._send(self.poles_src, {"x": poles.real, "y": poles.imag})
        self._send(self.vpoles_src, {"x": vp.real, "y": vp.imag})
        r = max(abs(p) for p in poles) if len(poles) else 0.0
        self.zplane_title.text = f"closed-loop poles: max |z| = {r:.5g} " + (
            "(stable)" if lv["stable"] else "(UNSTABLE here or at a vertex)"
        )
        d = lv["nyquist"]
        nan = np.nan
        pos = (d.omega >= 0) & ~d.far
        neg = (d.omega <= 0) & ~d.far
        self._send(
            self.nyq_src,
            {
                "re": np.where(pos, d.scaled.real, nan),
                "im": np.where(pos, d.scaled.imag, nan),
                "re_neg": np.where(neg, d.scaled.real, nan),
                "im_neg": np.where(neg, d.scaled.imag, nan),
                "re_far": np.where(d.far, d.scaled.real, nan),
                "im_far": np.where(d.far, d.scaled.imag, nan),
            },
        )
        self.nyquist_title.text = (
            f"Nyquist of L: N = {d.count} (clockwise around −1), "
            f"P = {d.open_loop_unstable}, Z = N + P = {d.closed_loop_unstable}"
        )

    # --- inputs -----------------------------------------------------------------------
    def _read(self) -> M.Inputs:
        """The inputs of the widgets (:func:`flexjoint.app.model.inputs_from_fields`);
        a new plant or DOB puts its defaults into the widgets."""
        plant = self.plant.value
        self._visibility(plant)
        new = M.inputs_from_fields(
            self._shown,
            plant=plant,
            q=self.q.value,
            tau=self.tau.value,
            ts=self.ts.value,
            method=self.method.value,
            interval=self.interval.value,
            num=self.num.value,
            den=self.den.value,
            identified=self._identified,
        )
        M.check(new)
        if (new.plant, new.q, new.tau, new.Ts, new.method) != (
            self._shown.plant,
            self.q.value,
            self.tau.value,
            M.TS_LABELS.get(self.ts.value),
            self.method.value,
        ):
            self._show(new)
        self._shown = new
        self._sync_tau(new)
        return new

    def _sync_tau(self, inp: M.Inputs) -> None:
        """The slider's range for the inputs' DOB and period, the typed field's value."""
        lo, hi, step = M.tau_range(inp.dob, inp.Ts)
        self._quiet = True
        try:
            if (self.tau.start, self.tau.end, self.tau.step) != (lo, hi, step):
                self.tau.update(start=lo, end=hi, step=step)
            if self.tau_text.value != f"{inp.tau:g}":
                self.tau_text.value = f"{inp.tau:g}"
        finally:
            self._quiet = False

    def _tau_typed(self, attr, old, new) -> None:
        """A typed tau: checked against the slider's range (the sampling rule), then put
        into the slider and computed."""
        if self._quiet:
            return
        try:
            Ts = M.TS_LABELS.get(self.ts.value, self._shown.Ts)
            x = M.parse_tau(new, self._shown.dob, Ts)
        except Exception as e:
            return self._error(e)
        self._quiet = True
        try:
            self.tau.value = x
        finally:
            self._quiet = False
        self.refresh()

    def _visibility(self, plant: Any) -> None:
        self.num.visible = self.den.visible = plant == "custom"
        self.upload.visible = plant == "identified"
        self.data_file.visible = plant == "identified" and self.data is not None

    def _show(self, inp: M.Inputs) -> None:
        """Put ``inp`` into the widgets without triggering updates."""
        self._quiet = True
        try:
            self._visibility(inp.plant)
            if inp.plant == "custom":
                self.num.value = " ".join(f"{x:g}" for x in inp.num)
                self.den.value = " ".join(f"{x:g}" for x in inp.den)
            self.q.options = _options(M.Q_CHOICES[inp.dob])
            self.q.value = inp.q
            lo, hi, step = M.tau_range(inp.dob, inp.Ts)
            self.tau.update(start=lo, end=hi, step=step, value=inp.tau)
            self.ts.value = _ms(inp.Ts)
            self.method.value = inp.method
        finally:
            self._quiet = False

    def _changed(self, attr, old, new) -> None:
        if not self._quiet:
            self.refresh()

    def _upload_changed(self, attr, old, new) -> None:
        # the browser sends the contents before the file's name: read both on the next
        # tick, when the whole message is applied
        if self.doc.session_context is not None:
            self.doc.add_next_tick_callback(self._take_upload)
        else:
            self._take_upload()

    def _take_upload(self) -> None:
        try:
            num, den = M.identified_from_upload(self.upload.value, self.upload.filename)
        except Exception as e:
            return self._error(e)
        self._choose_identified(num, den, str(self.upload.filename))

    def _data_chosen(self, attr, old, new) -> None:
        if self._quiet or not new:
            return
        try:
            if self.data is None:
                raise ParameterError("identified model", new, "an uploaded file (no --data)")
            num, den = self.data.model(new)
        except Exception as e:
            return self._error(e)
        self._choose_identified(num, den, new)

    def _choose_identified(self, num: tuple, den: tuple, name: str) -> None:
        self._identified = (num, den, os.path.basename(name))
        self._quiet = True
        try:
            self.plant.value = "identified"
            if name != self.data_file.value:  # an upload: the list shows no file
                self.data_file.value = ""
        finally:
            self._quiet = False
        self.refresh()

    # --- updates ----------------------------------------------------------------------
    def refresh(self) -> None:
        """Recompute everything from the widgets (on a worker thread under the server;
        the plots change when the results arrive).  Under the server one computation
        runs at a time: changes that arrive meanwhile (a held arrow key, a slider
        dragged with the keyboard) are coalesced into one more computation, of the
        newest values, when it ends; the first change of a pause starts at once."""
        if self._busy:
            self._dirty = True
            return
        try:
            inp = self._read()
        except Exception as e:
            return self._error(e)
        self._generation += 1
        gen = self._generation
        self._busy = self.executor is not None
        self._dirty = False

        def work():
            if gen != self._generation:
                return None  # superseded before it started
            t0 = time.perf_counter()
            fv = M.frequency_view(inp)
            lv = M.loop_view(inp)
            t1 = time.perf_counter()
            cl = M.run_closed_loop(inp)
            fv = dict(fv, loop=lv, verdict=M.verdict(inp, fv, lv, cl))
            return fv, cl, t1 - t0, time.perf_counter() - t1

        self._run(work, lambda r, e: self._computed(gen, inp, r, e))

    def _run(
        self, work: Callable[[], Any], done: Callable[[Any, Any], None], busy: str = "computing…"
    ) -> None:
        """``done(result, error)`` of ``work()``: both in the caller without an executor,
        else ``work`` on a worker thread and ``done`` on the document's event loop."""
        if self.executor is None:
            try:
                r = work()
            except Exception as e:
                return done(None, e)
            return done(r, None)
        self.status.text = f"<span style='color:#8a6d00'>{busy}</span>"
        doc = self.doc

        def back(fut: Future) -> None:
            if fut.cancelled():  # the server is stopping
                return
            e = fut.exception()
            r = None if e is not None else fut.result()
            try:
                doc.add_next_tick_callback(lambda: done(r, e))
            except Exception:  # the session is gone (the tab was closed)
                log.debug("flexjoint app: result of a closed session dropped", exc_info=True)

        try:
            fut = self.executor.submit(work)
        except RuntimeError as e:  # the executor is shut down: the server is stopping
            return done(None, e)
        fut.add_done_callback(back)

    def _computed(self, gen: int, inp: M.Inputs, r: Any, e: Any) -> None:
        self._busy = False
        if self._dirty:  # the widgets changed meanwhile: compute their values instead
            self._dirty = False
            return self.refresh()
        if gen != self._generation:
            return  # a newer change is on its way
        if e is not None:
            return self._error(e)
        fv, cl, t_design, t_sim = r
        try:
            self._push(inp, fv, cl)
        except Exception as ex:
            return self._error(ex)
        self.inputs = inp
        self._clear_errors()
        self.updates += 1
        dt = t_design + t_sim
        self.status.text = (
            f"<span style='color:#146c2e'>update {self.updates}: {dt * 1e3:.0f} ms</span> "
            f"(design {1e3 * t_design:.0f} ms, simulation {1e3 * t_sim:.0f} ms)"
        )
        self.doc.title = f"{TITLE} · update {self.updates}"

    def _clear_errors(self) -> None:
        for d in self.errors.values():
            d.text, d.visible = "", False

    def _field(self, e: BaseException) -> str | None:
        """The field an error is about (None: the status line)."""
        name = getattr(e, "name", None)
        if not isinstance(e, ParameterError) or not isinstance(name, str):
            return None
        last = re.split(r"[.\[\]]+", name.strip("]"))[-1]
        for key in (name, last):
            if key in _FIELD_OF:
                return _FIELD_OF[key]
            if key in ("Pn", "Bn", "Dn", "num", "den"):
                plant = self.plant.value
                return {"custom": "den", "identified": "identified"}.get(plant, "plant")
        return None

    def _error(self, e: BaseException) -> None:
        """Show ``e`` in one line beside its field (or in the status line)."""
        if isinstance(e, (FlexjointError, ValueError, OSError, ArithmeticError)):
            text = public_text(str(e) or type(e).__name__)
        else:  # a bug: the page gets one line, the server's log the traceback
            log.error("flexjoint app: unexpected error", exc_info=e)
            text = public_text(f"internal error ({type(e).__name__}): {e}")
        field = self._field(e)
        self._clear_errors()
        if field is not None:
            self.errors[field].update(text=html.escape(text), visible=True)
            self.status.text = (
                f"<span style='color:#a4161a'>not updated: see the message under "
                f"{html.escape(_LABELS[field])}</span>"
            )
        else:
            self.status.text = f"<span style='color:#a4161a'>error: {html.escape(text)}</span>"

    def _send(self, src: Any, cols: dict[str, Any]) -> None:
        """Put ``cols`` into ``src`` sending only what changed: nothing when every column
        equals the one shown (the cached PD run), else the changed columns alone (the
        time axis stays), or the whole table when the number of rows changes."""
        new = {k: np.asarray(v) for k, v in cols.items()}
        old = src.data
        same_rows = set(new) == set(old) and all(len(old[k]) == len(v) for k, v in new.items())
        if not same_rows:
            src.data = new
            return
        changed = {k: v for k, v in new.items() if not _same(old[k], v)}
        if changed:
            src.data.update(changed)

    def _push(self, inp: M.Inputs, fv: dict, cl: dict) -> None:
        self._send(
            self.bode_src,
            {"f": fv["f"], "q_db": fv["q_db"], "s_db": fv["s_db"], "q_deg": fv["q_deg"]},
        )
        self._send(
            self.bodez_src,
            {"f": fv["fz"], "q_db": fv["qz_db"], "s_db": fv["sz_db"], "q_deg": fv["qz_deg"]},
        )
        w_db = fv["w_inv_db"] if math.isfinite(fv["w_inv_db"]) else float("nan")
        self._send(self.w_src, {"f": [fv["f"][0], fv["f"][-1]], "db": [w_db, w_db]})
        self.nyq_span.location = fv["nyquist_hz"]
        dob, pd = cl["results"]["dob"], cl["results"]["pd"]
        sl = _decimate(len(dob))
        nan = np.full(len(dob.t[sl]), np.nan)
        motor = inp.dob == "motor"
        self._send(
            self.dob_src,
            {
                "t": dob.t[sl],
                "theta": dob.theta[sl, 0],
                "theta_n": dob.signal("theta_n")[sl, 0] if motor else nan,
                "q": dob.q[sl, 0],
                "u": dob.u[sl, 0],
                "load": dob.tau_ext_link[sl, 0],
                "d_hat": nan if motor else dob.signal("d_hat")[sl, 0],
            },
        )
        sp = _decimate(len(pd))
        self._send(self.pd_src, {"t": pd.t[sp], "q": pd.q[sp, 0], "u": pd.u[sp, 0]})
        self.angles_title.text = (
            "closed loop: Kim & Chung's testbed, ±15 Nm link loads"
            if motor
            else "closed loop: Lee & Jung's stick, 5 Nm 0.5 Hz disturbance"
        )
        self.info.text = _info_html(inp, fv, cl)
        self._push_loop(fv["loop"], fv["verdict"])

    # --- saving -----------------------------------------------------------------------
    # Each save writes a new file (numbered when the name is taken: design-2.json, ...),
    # never replacing one, off the event loop under the server, and names its absolute path.
    def _save(self, what: str, work: Callable[[], str]) -> None:
        from flexjoint._io import add_marker_entry, check_output_dir

        out, force = self.out_dir, self.force

        def save() -> str:
            # the output-folder rule: a folder of the user's only with --force; the
            # saved entry joins the folder's marker, so a later run may reuse it
            check_output_dir(out, force=force, option="the save folder (--out)")
            path = work()
            add_marker_entry(out, os.path.basename(path), "app")
            return path

        def done(path: Any, e: Any) -> None:
            if e is not None:
                return self._error(e)
            self.status.text = (
                f"<span style='color:#146c2e'>{what} saved: {html.escape(str(path))}</span>"
            )

        self._run(save, done, busy="saving…")

    def _save_json(self) -> None:
        inp, out = self.inputs, self.out_dir

        def work() -> str:
            text = M.design_document(inp).to_json(indent=2)
            return M.save_new(out, "design.json", text)

        self._save("design (JSON)", work)

    def _save_toml(self) -> None:
        inp, out = self.inputs, self.out_dir
        self._save(
            "scenario (TOML)", lambda: M.save_new(out, "scenario.toml", M.scenario_toml(inp))
        )

    def _save_c(self) -> None:
        inp, out = self.inputs, self.out_dir

        def work() -> str:
            path = M.new_folder(out, "c")
            try:
                M.export_c_code(inp, path)
            except BaseException:
                if not os.listdir(path):
                    os.rmdir(path)  # the empty folder made above
                raise
            return path

        self._save("C code", work)


def _same(a: Any, b: np.ndarray) -> bool:
    """Does the column ``a`` shown hold exactly the values ``b`` (NaN equal to NaN)?"""
    a = np.asarray(a)
    if a.shape != b.shape:
        return False
    if a.dtype.kind in "fc" and b.dtype.kind in "fc":
        return bool(np.array_equal(a, b, equal_nan=True))
    return bool(np.array_equal(a, b))


def _fmt(x: float, unit: str = "") -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    if isinstance(x, float) and math.isinf(x):
        return "none (∞)"
    return f"{x:.4g}{(' ' + unit) if unit else ''}"


def _info_html(inp: M.Inputs, fv: dict, cl: dict) -> str:
    lo, hi = fv["tau_bounds"]
    ok = lo < inp.tau < hi
    rows = [
        (
            "τ bounds (Lee & Jung)",
            (f"{lo:g} s < τ < {hi:.4g} s" if math.isfinite(hi) else f"{lo:g} s < τ (no upper)")
            + ("" if ok else " ✗ violated"),
        ),
        (
            f"τ max for den(Pn) ×[{inp.interval[0]:g}, {inp.interval[1]:g}]",
            _fmt(fv["tau_max"], "s"),
        ),
        (
            "small-gain margin 1/‖WQ‖∞",
            _fmt(fv["margin"]) + (" (test passes)" if fv["robust"] else " (test fails)"),
        ),
        ("rejection bandwidth", _fmt(fv["bandwidth_hz"], "Hz")),
    ]
    m = cl["metrics"]
    if inp.dob == "motor":
        rows += [
            ("realised stiffness, DOB", _fmt(m.get("dob.realised_stiffness"), "Nm/rad")),
            ("realised stiffness, PD alone", _fmt(m.get("pd.realised_stiffness"), "Nm/rad")),
            ("rms θ_n − θ", _fmt(m.get("dob.follow_error_rms"), "rad")),
        ]
    else:
        rows += [
            ("peak tilt, DOB", _fmt(m.get("dob.peak_q"), "rad")),
            ("peak tilt, PD alone", _fmt(m.get("pd.peak_q"), "rad")),
        ]
    div = cl["results"]["dob"].diverged
    body = "".join(
        f"<tr><td>{html.escape(k)}</td><td><b>{html.escape(v)}</b></td></tr>" for k, v in rows
    )
    warn = "<p style='color:#a4161a'>the DOB run diverged</p>" if div else ""
    return f"<table style='font-size:0.9em'>{body}</table>{warn}"


def make_document(
    out_dir: str | os.PathLike = "flexjoint-app",
    data: M.DataFolder | None = None,
    executor: Executor | None = None,
    force: bool = False,
):
    """The Bokeh ``modify_doc`` function of the app (files are saved in ``out_dir``; the
    identified models of ``data`` are offered; the work runs on ``executor``)."""
    folder = Path(out_dir)

    def modify(doc) -> None:
        Designer(doc, folder, data, executor, force)

    return modify


def free_port() -> int:
    """A free TCP port on 127.0.0.1."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def serve(
    port: int = 5006,
    *,
    open_browser: bool = True,
    out_dir: str | os.PathLike = "flexjoint-app",
    data_dir: str | os.PathLike | None = None,
    force: bool = False,
) -> int:
    """Serve the app on ``http://127.0.0.1:<port>/`` until interrupted (port 0: a free
    one); prints the address on stdout.  ``data_dir``: the folder whose files the page
    offers as identified models.  Returns 0; a port in use or not allowed, or a
    ``data_dir`` that is not a folder, raise :class:`ParameterError`."""
    from bokeh.application import Application
    from bokeh.application.handlers.function import FunctionHandler
    from bokeh.server.server import Server

    data = M.DataFolder(data_dir) if data_dir is not None else None
    port = free_port() if port == 0 else int(port)
    executor = ThreadPoolExecutor(max_workers=WORKERS, thread_name_prefix="flexjoint-app")
    try:
        server = Server(
            {"/": Application(FunctionHandler(make_document(out_dir, data, executor, force)))},
            address="127.0.0.1",
            port=port,
            allow_websocket_origin=[f"127.0.0.1:{port}", f"localhost:{port}"],
            num_procs=1,
            websocket_max_message_size=WEBSOCKET_MAX_BYTES,
        )
    except OSError as e:
        executor.shutdown(wait=False)
        if e.errno == errno.EADDRINUSE:
            raise ParameterError(
                "--port", port, f"a free port (127.0.0.1:{port} is already in use)"
            ) from None
        if e.errno in (errno.EACCES, errno.EPERM):
            raise ParameterError(
                "--port", port, f"a port this user may open (127.0.0.1:{port}: permission denied)"
            ) from None
        raise ParameterError("--port", port, f"a port to listen on ({e.strerror})") from None
    try:
        M.frequency_view(M.defaults("kim"))  # import python-control and warm the caches once
        server.start()
        url = f"http://127.0.0.1:{port}/"
        sys.stdout.write(f"flexjoint app: serving {url} (Ctrl-C stops)\n")
        sys.stdout.flush()
        if open_browser:
            server.io_loop.add_callback(lambda: __import__("webbrowser").open(url))
        try:
            server.io_loop.start()
        except KeyboardInterrupt:
            pass
    finally:
        server.stop()
        executor.shutdown(wait=False, cancel_futures=True)
    return 0
