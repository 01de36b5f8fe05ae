"""The DOB designer as a Bokeh server application on 127.0.0.1.

One document per browser tab: the inputs on the left, the Bode plots of ``Q``, ``1 - Q``
and the discrete ``Q(z)`` (with ``1/|W|`` of the uncertainty interval and the Nyquist
frequency), the closed-loop run (angles with ``theta_n``, torques with the load) on the
right.  Every change recomputes in the server process (:mod:`flexjoint.app.model`) and
pushes the new data; the document title counts the updates (``flexjoint app · update
N``), which the browser test watches.
"""

from __future__ import annotations

import html
import math
import os
import socket
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from flexjoint.app import model as M
from flexjoint.design.specs import METHODS
from flexjoint.errors import FlexjointError, ParameterError

__all__ = ["make_document", "serve", "free_port", "TITLE"]

TITLE = "flexjoint app"
#: at most this many samples of a time series are sent to the browser
MAX_POINTS = 3000
#: tau slider range [s] and step by DOB
TAU_RANGE = {"motor": (0.001, 0.1, 0.0005), "classic": (0.01, 1.0, 0.005)}


def _ms(ts: float) -> str:
    return f"{ts * 1e3:g} ms"


def _options(items) -> list[Any]:
    """A Select's options (values, or (value, label) pairs)."""
    return list(items)


def _decimate(n: int) -> slice:
    return slice(None, None, max(1, math.ceil(n / MAX_POINTS)))


class Designer:
    """The widgets, figures and data sources of one document, and their updates."""

    def __init__(self, doc, out_dir: Path, force: bool = False):
        from bokeh.layouts import column, row
        from bokeh.models.annotations.geometry import Span
        from bokeh.models.annotations.labels import Title
        from bokeh.models.ranges import DataRange1d
        from bokeh.models.sources import ColumnDataSource
        from bokeh.models.widgets.buttons import Button
        from bokeh.models.widgets.inputs import Select, TextInput
        from bokeh.models.widgets.markups import Div
        from bokeh.models.widgets.sliders import RangeSlider, Slider
        from bokeh.plotting import figure

        self.doc = doc
        self.out_dir = out_dir
        self.force = force  # --force: the folder may hold files flexjoint did not write
        self.updates = 0
        self._quiet = False
        self.inputs = M.defaults("kim")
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
        self.path = TextInput(
            title="identified model (JSON file)", value="", width=w, name="identified"
        )
        self.q = Select(
            title="Q family", value=inp.q, options=_options(M.Q_CHOICES[inp.dob]), width=w, name="q"
        )
        lo, hi, step = TAU_RANGE[inp.dob]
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
        for wdg in (self.num, self.den, self.path):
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

        tools = "pan,wheel_zoom,box_zoom,reset,save"
        mag = figure(
            title="Bode: |Q|, |1 − Q| (solid), discrete (dashed)",
            x_axis_type="log",
            x_axis_label="frequency [Hz]",
            y_axis_label="magnitude [dB]",
            y_range=DataRange1d(start=-80),
            width=760,
            height=260,
            tools=tools,
            name="bode_mag",
        )
        mag.line("f", "q_db", source=self.bode_src, color="#1f77b4", line_width=2, legend_label="Q")
        mag.line(
            "f", "s_db", source=self.bode_src, color="#ff7f0e", line_width=2, legend_label="1 − Q"
        )
        mag.line(
            "f",
            "q_db",
            source=self.bodez_src,
            color="#1f77b4",
            line_dash="dashed",
            legend_label="Q(z)",
        )
        mag.line(
            "f",
            "s_db",
            source=self.bodez_src,
            color="#ff7f0e",
            line_dash="dashed",
            legend_label="1 − Q(z)",
        )
        self.nyq_span = Span(dimension="height", location=1.0, line_color="black", line_alpha=0.5)
        mag.add_layout(self.nyq_span)
        mag.line(
            "f",
            "db",
            source=self.w_src,
            color="#d62728",
            line_dash="dotted",
            line_width=2,
            legend_label="1/|W| (robust: |Q| below)",
        )
        for fig in (mag,):
            fig.legend.click_policy = "hide"
            fig.add_layout(fig.legend[0], "right")
        phase = figure(
            title="phase of Q",
            x_axis_type="log",
            x_range=mag.x_range,
            x_axis_label="frequency [Hz]",
            y_axis_label="phase [deg]",
            width=760,
            height=200,
            tools=tools,
            name="bode_phase",
        )
        phase.line("f", "q_deg", source=self.bode_src, color="#1f77b4", line_width=2)
        phase.line("f", "q_deg", source=self.bodez_src, color="#1f77b4", line_dash="dashed")
        self.angles_title = Title(text="closed loop: angles")
        self.angles = figure(
            title=self.angles_title,
            x_axis_label="t [s]",
            y_axis_label="angle [rad]",
            width=760,
            height=240,
            tools=tools,
            name="angles",
        )
        self.angles.line("t", "q", source=self.pd_src, color="#999999", legend_label="q, PD alone")
        self.angles.line(
            "t", "theta", source=self.dob_src, color="#1f77b4", line_width=2, legend_label="θ"
        )
        self.angles.line(
            "t",
            "theta_n",
            source=self.dob_src,
            color="#d62728",
            line_dash="dashed",
            line_width=2,
            legend_label="θ_n",
        )
        self.angles.line("t", "q", source=self.dob_src, color="#2ca02c", legend_label="q")
        self.angles.legend.click_policy = "hide"
        self.angles.add_layout(self.angles.legend[0], "right")
        torques = figure(
            title="closed loop: torques",
            x_range=self.angles.x_range,
            x_axis_label="t [s]",
            y_axis_label="torque [Nm]",
            width=760,
            height=220,
            tools=tools,
            name="torques",
        )
        torques.line("t", "u", source=self.pd_src, color="#999999", legend_label="u, PD alone")
        torques.line("t", "u", source=self.dob_src, color="#1f77b4", line_width=2, legend_label="u")
        torques.line(
            "t",
            "load",
            source=self.dob_src,
            color="#000000",
            line_dash="dashed",
            legend_label="load",
        )
        torques.line(
            "t",
            "d_hat",
            source=self.dob_src,
            color="#9467bd",
            line_dash="dotted",
            legend_label="d̂ (classic DOB)",
        )
        torques.legend.click_policy = "hide"
        torques.add_layout(torques.legend[0], "right")

        choosers: tuple[Any, ...] = (self.plant, self.q, self.ts, self.method)
        for wdg in choosers + (self.num, self.den, self.path):
            wdg.on_change("value", self._changed)
        self.tau.on_change("value_throttled", self._changed)
        self.interval.on_change("value_throttled", self._changed)
        self.save_json.on_click(self._save_json)
        self.save_toml.on_click(self._save_toml)
        self.save_c.on_click(self._save_c)

        controls = column(
            Div(text="<h2 style='margin:0'>flexjoint DOB designer</h2>"),
            self.plant,
            self.num,
            self.den,
            self.path,
            self.q,
            self.tau,
            self.ts,
            self.method,
            self.interval,
            self.info,
            self.save_json,
            self.save_toml,
            self.save_c,
            self.status,
        )
        doc.add_root(row(controls, column(mag, phase, self.angles, torques)))
        doc.title = TITLE
        self.refresh()

    # --- inputs -----------------------------------------------------------------------
    def _floats(self, text: str, name: str) -> tuple:
        try:
            vals = tuple(float(x) for x in text.replace(",", " ").split())
        except ValueError:
            raise ParameterError(name, text, "numbers separated by spaces") from None
        if not vals:
            raise ParameterError(name, text, "at least one coefficient")
        return vals

    def _read(self) -> M.Inputs:
        plant = self.plant.value
        inp = self.inputs
        if plant != inp.plant:  # new plant: its defaults
            inp = M.defaults(plant)
            self._show(inp)
        num, den = inp.num, inp.den
        if plant == "custom":
            num, den = (
                self._floats(self.num.value, "Pn numerator"),
                self._floats(self.den.value, "Pn denominator"),
            )
        elif plant == "identified" and self.path.value.strip():
            num, den = M.read_identified(self.path.value.strip())
        new = replace(
            inp,
            plant=plant,
            num=num,
            den=den,
            q=self.q.value,
            tau=float(self.tau.value),
            Ts=float(self.ts.value.split()[0]) * 1e-3,
            method=self.method.value,
            interval=(float(self.interval.value[0]), float(self.interval.value[1])),
            identified_path=self.path.value.strip(),
        )
        if new.dob != inp.dob or new.q not in M.Q_CHOICES[new.dob]:
            ref = M.defaults("kim" if new.dob == "motor" else "stick")
            new = replace(new, q=ref.q, tau=ref.tau, method=ref.method, Ts=ref.Ts)
            self._show(new)
        return new

    def _show(self, inp: M.Inputs) -> None:
        """Put ``inp`` into the widgets without triggering updates."""
        self._quiet = True
        try:
            self.num.visible = self.den.visible = inp.plant == "custom"
            self.path.visible = inp.plant == "identified"
            if inp.plant == "custom":
                self.num.value = " ".join(f"{x:g}" for x in inp.num)
                self.den.value = " ".join(f"{x:g}" for x in inp.den)
            self.q.options = _options(M.Q_CHOICES[inp.dob])
            self.q.value = inp.q
            lo, hi, step = TAU_RANGE[inp.dob]
            self.tau.update(start=lo, end=hi, step=step, value=inp.tau)
            self.ts.value = _ms(inp.Ts)
            self.method.value = inp.method
        finally:
            self._quiet = False

    def _changed(self, attr, old, new) -> None:
        if not self._quiet:
            self.refresh()

    # --- updates ----------------------------------------------------------------------
    def refresh(self) -> float:
        """Recompute everything from the widgets; returns the time taken [s]."""
        t0 = time.perf_counter()
        try:
            inp = self._read()
            fv = M.frequency_view(inp)
            t1 = time.perf_counter()
            cl = M.run_closed_loop(inp)
        except (FlexjointError, ValueError, OSError) as e:
            self._error(e)
            return time.perf_counter() - t0
        self.inputs = inp
        self._push(inp, fv, cl)
        dt = time.perf_counter() - t0
        self.updates += 1
        self.status.text = (
            f"<span style='color:#146c2e'>update {self.updates}: {dt * 1e3:.0f} ms</span> "
            f"(design {1e3 * (t1 - t0):.0f} ms, simulation {1e3 * (time.perf_counter() - t1):.0f} ms)"
        )
        self.doc.title = f"{TITLE} · update {self.updates}"
        return dt

    def _error(self, e: BaseException) -> None:
        text = " ".join(str(e).split()) or type(e).__name__
        self.status.text = f"<span style='color:#a4161a'>error: {html.escape(text)}</span>"

    def _push(self, inp: M.Inputs, fv: dict, cl: dict) -> None:
        self.bode_src.data = {
            "f": fv["f"],
            "q_db": fv["q_db"],
            "s_db": fv["s_db"],
            "q_deg": fv["q_deg"],
        }
        self.bodez_src.data = {
            "f": fv["fz"],
            "q_db": fv["qz_db"],
            "s_db": fv["sz_db"],
            "q_deg": fv["qz_deg"],
        }
        w_db = fv["w_inv_db"] if math.isfinite(fv["w_inv_db"]) else float("nan")
        self.w_src.data = {"f": [fv["f"][0], fv["f"][-1]], "db": [w_db, w_db]}
        self.nyq_span.location = fv["nyquist_hz"]
        dob, pd = cl["results"]["dob"], cl["results"]["pd"]
        sl = _decimate(len(dob))
        nan = np.full(len(dob.t[sl]), np.nan)
        motor = inp.dob == "motor"
        self.dob_src.data = {
            "t": dob.t[sl],
            "theta": dob.theta[sl, 0],
            "theta_n": dob.signal("theta_n")[sl, 0] if motor else nan,
            "q": dob.q[sl, 0],
            "u": dob.u[sl, 0],
            "load": dob.tau_ext_link[sl, 0],
            "d_hat": nan if motor else dob.signal("d_hat")[sl, 0],
        }
        sp = _decimate(len(pd))
        self.pd_src.data = {"t": pd.t[sp], "q": pd.q[sp, 0], "u": pd.u[sp, 0]}
        self.angles_title.text = (
            "closed loop: Kim & Chung's testbed, ±15 Nm link loads"
            if motor
            else "closed loop: Lee & Jung's stick, 5 Nm 0.5 Hz disturbance"
        )
        self.info.text = _info_html(inp, fv, cl)

    # --- saving -----------------------------------------------------------------------
    def _save_entry(self, name: str, write) -> Path:
        """``write(path)`` the entry ``name`` of the folder, by the output-folder rule
        (:func:`flexjoint._io.output_dir`: a folder of the user's is refused unless
        ``--force``; the entry replaces its namesake whole, nothing else changes)."""
        from flexjoint._io import output_dir

        with output_dir(self.out_dir, command="app", force=self.force, add=True) as stage:
            write(Path(stage) / name)
        return self.out_dir / name

    def _saved(self, what: str, path: Path) -> None:
        self.status.text = (
            f"<span style='color:#146c2e'>{what} saved: {html.escape(str(path))}</span>"
        )

    def _save_json(self) -> None:
        import json

        try:
            text = json.dumps(M.design_json(self.inputs), indent=2) + "\n"
            path = self._save_entry("design.json", lambda p: p.write_text(text))
        except (FlexjointError, ValueError, OSError) as e:
            return self._error(e)
        self._saved("design (JSON)", path)

    def _save_toml(self) -> None:
        try:
            text = M.scenario_toml(self.inputs)
            path = self._save_entry("scenario.toml", lambda p: p.write_text(text))
        except (FlexjointError, ValueError, OSError) as e:
            return self._error(e)
        self._saved("scenario (TOML)", path)

    def _save_c(self) -> None:
        try:
            path = self._save_entry("c", lambda p: M.export_c_code(self.inputs, p))
        except (FlexjointError, ValueError, OSError) as e:
            return self._error(e)
        self._saved("C code", path)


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
            "robust margin 1/‖WQ‖∞",
            _fmt(fv["margin"]) + (" (robust)" if fv["robust"] else " (not robust)"),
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


def make_document(out_dir: str | os.PathLike = "flexjoint-app", force: bool = False):
    """The Bokeh ``modify_doc`` function of the app (files are saved in ``out_dir``)."""
    folder = Path(out_dir)

    def modify(doc) -> None:
        Designer(doc, folder, force)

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
    force: bool = False,
) -> int:
    """Serve the app on ``http://127.0.0.1:<port>/`` until interrupted (port 0: a free
    one); prints the address on stdout.  Returns 0."""
    from bokeh.application import Application
    from bokeh.application.handlers.function import FunctionHandler
    from bokeh.server.server import Server

    port = free_port() if port == 0 else int(port)
    M.frequency_view(M.defaults("kim"))  # import python-control and warm the caches once
    server = Server(
        {"/": Application(FunctionHandler(make_document(out_dir, force)))},
        address="127.0.0.1",
        port=port,
        allow_websocket_origin=[f"127.0.0.1:{port}", f"localhost:{port}"],
        num_procs=1,
    )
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
    return 0
