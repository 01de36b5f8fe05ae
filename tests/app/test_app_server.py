"""The app's document without a browser: every input updates the views, a bad input
shows one error line beside its field and keeps the last good plots, the plant decides
the DOB; the identified model comes from an upload or the data folder only; the work runs
off the event loop; the command's start-up errors are one line."""

import base64
import json
import os
import time

import pytest
from bokeh.document import Document

from flexjoint.app import model as M
from flexjoint.app.server import Designer


@pytest.fixture
def designer(tmp_path):
    return Designer(Document(), tmp_path / "saved")


def test_first_document_and_plant_switches(designer):
    assert designer.updates == 1 and designer.doc.title == "flexjoint app · update 1"
    assert designer.q.options[0] == "kim:1" and designer.inputs.dob == "motor"
    designer.plant.value = "stick"  # Lee & Jung: classic DOB, its Q family and tau
    assert designer.updates == 2 and designer.inputs.dob == "classic"
    assert designer.q.value == "Q20" and designer.tau.value == 0.2 and designer.ts.value == "10 ms"
    assert "peak tilt, DOB" in designer.info.text
    assert all(x != x for x in designer.dob_src.data["theta_n"])  # no theta_n: NaN
    assert len(designer.dob_src.data["d_hat"]) > 100


def test_custom_plant_in_motor_form_runs_the_motor_dob(designer):
    designer.plant.value = "custom"
    assert designer.num.visible and designer.den.visible
    designer.den.value = "2.0 0.02 0"
    designer.num.value = "1"
    assert designer.inputs.dob == "motor" and designer.inputs.den == (2.0, 0.02, 0.0)
    assert designer.q.value.startswith("kim:")
    assert "realised stiffness, DOB" in designer.info.text


def _upload(designer, data: bytes, filename: str) -> None:
    """What the browser does when a file is chosen (FileInput's value is read-only in
    Python: the page sets it)."""
    designer.upload.set_from_json("filename", filename)
    designer.upload.set_from_json("value", base64.b64encode(data).decode())


def _error_lines(designer) -> dict:
    return {k: d.text for k, d in designer.errors.items() if d.visible}


def test_identified_model_uploaded_through_the_page(designer):
    designer.plant.value = "identified"
    assert designer.upload.visible and not designer.data_file.visible  # no --data
    assert _error_lines(designer) == {
        "identified": "identified model: got &#x27;no file&#x27;, expected a JSON file "
        "uploaded or from the data folder"
    }
    _upload(designer, json.dumps({"estimates": {"b": 0.1, "a": 5.0}}).encode(), "model.json")
    assert designer.inputs.num == (0.1,) and designer.inputs.den == (1.0, 0.0, -5.0)
    assert designer.inputs.identified == "model.json" and not _error_lines(designer)
    n = designer.updates
    _upload(designer, b"not json", "other.json")  # refused beside the field; plots kept
    assert _error_lines(designer) == {
        "identified": "identified model: got &#x27;other.json&#x27;, expected a JSON file (UTF-8)"
    }
    assert designer.updates == n and designer.inputs.identified == "model.json"


@pytest.fixture
def data_designer(tmp_path):
    d = tmp_path / "data"
    d.mkdir()
    (d / "motor.json").write_text(json.dumps({"Bn": 2.0, "Dn": 0.02}))
    (tmp_path / "secret.json").write_text(json.dumps({"b": 0.1, "a": 5.0}))
    (d / "link-out.json").symlink_to(tmp_path / "secret.json")
    os.mkfifo(d / "fifo.json")
    return Designer(Document(), tmp_path / "saved", data=M.DataFolder(d))


def test_identified_model_from_the_data_folder(data_designer):
    designer = data_designer
    assert designer.data_file.options == [("", "(choose a file)"), ("motor.json", "motor.json")]
    designer.plant.value = "identified"
    assert designer.upload.visible and designer.data_file.visible
    designer.data_file.value = "motor.json"
    assert designer.inputs.den == (2.0, 0.02, 0.0) and designer.inputs.dob == "motor"
    assert designer.q.value.startswith("kim:") and not _error_lines(designer)
    _upload(designer, json.dumps({"b": 0.1, "a": 5.0}).encode(), "stick.json")
    assert designer.inputs.identified == "stick.json" and designer.data_file.value == ""
    assert designer.inputs.dob == "classic"


@pytest.mark.parametrize(
    "name", ["fifo.json", "link-out.json", "../secret.json", "/etc/shadow", "/etc/nothing"]
)
def test_a_value_not_offered_is_refused_beside_the_field(data_designer, name):
    # a page can send any value: each gets the same line, without a path of the server
    designer = data_designer
    designer.plant.value = "identified"
    n = designer.updates
    designer.data_file.value = name
    shown = name.rsplit("/", 1)[-1] if name.startswith("/") else name  # no absolute path
    assert _error_lines(designer) == {
        "identified": f"identified model: got &#x27;{shown}&#x27;, expected one of the data "
        "folder&#x27;s regular files"
    }
    assert designer.updates == n and "not updated" in designer.status.text


@pytest.mark.parametrize(
    "widget, value, field, message",
    [
        ("ts", "", "ts", "Ts: got &#x27;&#x27;, expected one of 0.5 ms"),
        ("ts", "garbage", "ts", "Ts: got &#x27;garbage&#x27;"),
        ("q", "", "q", "Q: got &#x27;&#x27;, expected one of kim:1"),
        ("method", "", "method", "method: got &#x27;&#x27;"),
        ("plant", "", "plant", "plant: got &#x27;&#x27;"),
        ("tau", float("nan"), "tau", "tau: got nan, expected a finite number [s]"),
        ("tau", 0.0001, "tau", "tau: got 0.0001, expected a time constant above Ts"),
        ("interval", (float("nan"), 1.2), "interval", "interval: got nan"),
        ("interval", (1.3, 1.4), "interval", "interval: got (1.3, 1.4)"),
    ],
)
def test_every_field_error_is_one_line_beside_it(designer, widget, value, field, message):
    def put(v) -> None:  # as the browser sends it (a slider: value, then value_throttled)
        w = getattr(designer, widget)
        w.set_from_json("value", v)
        if widget in ("tau", "interval"):
            w.set_from_json("value_throttled", v)

    before = designer.bode_src.data["f"]
    n = designer.updates
    put(value)  # no exception reaches Bokeh
    lines = _error_lines(designer)
    assert list(lines) == [field] and lines[field].startswith(message), lines
    assert "\n" not in lines[field] and "not updated" in designer.status.text
    assert designer.updates == n and designer.bode_src.data["f"] is before
    put(GOOD[widget])  # the next good value clears it
    assert not _error_lines(designer) and designer.updates == n + 1


GOOD = {"ts": "2 ms", "q": "kim:3-2", "method": "tustin", "plant": "kim", "tau": 0.01}
GOOD["interval"] = (0.8, 1.2)


def test_bad_input_is_one_error_line_and_keeps_the_plots(designer):
    designer.plant.value = "custom"
    before = dict(designer.bode_src.data)
    n = designer.updates
    designer.den.value = "1 zero 2"
    assert list(_error_lines(designer)) == ["den"]
    assert "Pn denominator" in designer.errors["den"].text
    assert designer.updates == n and designer.bode_src.data["f"] is before["f"]
    designer.tau.value = 0.001  # below Ts = 10 ms: refused with the bound
    designer.den.value = "1 0 -5.57"
    assert _error_lines(designer) == {
        "tau": "tau: got 0.001, expected a time constant above Ts = 0.01 s"
    }


def test_an_unexpected_error_is_one_line_without_paths(designer, monkeypatch, caplog):
    def broken(inp):
        raise KeyError("/home/someone/flexjoint/src/x.py")

    monkeypatch.setattr(M, "run_closed_loop", broken)
    designer.method.value = "zoh"  # KeyError in the computation: not raised to Bokeh
    assert "internal error (KeyError)" in designer.status.text
    assert "/home" not in designer.status.text and "x.py" in designer.status.text
    assert any(r.exc_info for r in caplog.records)  # the server's log has the traceback


def test_work_runs_off_the_event_loop_and_the_newest_change_wins(tmp_path):
    from concurrent.futures import ThreadPoolExecutor

    doc = Document()
    ticks: list = []
    doc.add_next_tick_callback = ticks.append  # type: ignore[method-assign]
    with ThreadPoolExecutor(2) as pool:
        designer = Designer(doc, tmp_path, executor=pool)
        assert designer.updates == 0 and "computing" in designer.status.text

        def settle(updates: int) -> None:
            """Run the event loop's ticks until ``updates`` updates are shown."""
            deadline = time.monotonic() + 120
            while designer.updates < updates and time.monotonic() < deadline:
                if ticks:
                    ticks.pop(0)()
                else:
                    time.sleep(0.02)
            assert designer.updates == updates

        settle(1)
        assert "update 1" in designer.status.text
        designer.method.value = "zoh"
        designer.method.value = "backward_euler"  # before the first one arrived
        assert "computing" in designer.status.text and designer.updates == 1
        settle(2)
        assert designer.inputs.method == "backward_euler"  # the zoh result was dropped
        pool.shutdown(wait=True)  # every job done: its result, if any, is in ticks
        while ticks:
            ticks.pop(0)()
        assert designer.updates == 2 and designer.inputs.method == "backward_euler"


def test_save_buttons_never_replace_a_file_and_name_the_absolute_path(designer):
    out = designer.out_dir
    out.mkdir(parents=True)
    (out / "scenario.toml").write_text("someone's file\n")
    designer._save_toml()  # a folder of someone's: refused without --force
    assert "--force" in designer.status.text and not (out / "scenario-2.toml").exists()
    designer.force = True  # with it, still nothing is replaced
    designer._save_toml()
    assert (out / "scenario.toml").read_text() == "someone's file\n"
    assert (out / "scenario-2.toml").is_file()
    assert designer.status.text.endswith(f"scenario (TOML) saved: {out / 'scenario-2.toml'}</span>")
    designer._save_json()
    designer._save_json()
    assert json.loads((out / "design.json").read_text())["q_spec"] == "kim:3-2"
    assert (out / "design-2.json").is_file()
    assert f"design (JSON) saved: {(out / 'design-2.json').resolve()}" in designer.status.text
    designer._save_c()
    designer._save_c()
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["c", "c-2"]
    assert any(p.suffix == ".c" for p in (out / "c-2").iterdir())
    # no temporary left; the one hidden file is the folder's output marker
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == [".flexjoint"]


def test_the_saved_design_is_the_document_the_design_command_prints(designer, monkeypatch):
    """The JSON save runs in this process (no subprocess) and writes the design document:
    it loads with DesignDocument.from_json and equals what `flexjoint design dob ...
    --json` prints for the same inputs."""
    import contextlib
    import io
    import subprocess

    from flexjoint.design.cli import main
    from flexjoint.design.document import DesignDocument

    def no_subprocess(*a, **k):
        raise AssertionError("the save started a process")

    monkeypatch.setattr(subprocess, "run", no_subprocess)
    monkeypatch.setattr(subprocess, "Popen", no_subprocess)
    for plant in ("kim", "stick"):
        designer.plant.value = plant
        inp = designer.inputs
        designer._save_json()
        path = designer.status.text.split("saved: ")[1].split("</span>")[0]
        assert os.path.isabs(path)
        with open(path, encoding="utf-8") as f:
            saved = DesignDocument.from_json(f.read(), path)
        argv = ["dob", "--num", *map(repr, M._trim(inp.num)), "--den"]
        argv += [*map(repr, M._trim(inp.den)), "--q", inp.q, "--tau", repr(float(inp.tau))]
        argv += ["--ts", repr(float(inp.Ts)), "--method", inp.method]
        argv += ["--omega-convention", "physical", "--json"]
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(io.StringIO()):
            assert main(argv) == 0
        assert saved == DesignDocument.from_json(buf.getvalue()), plant
        assert saved["q_spec"] == inp.q and saved.kind == "dob"


def test_export_button_hidden_without_the_export_package(tmp_path, monkeypatch):
    from flexjoint.app import model

    monkeypatch.setattr(model, "export_available", lambda: False)
    assert not Designer(Document(), tmp_path).save_c.visible
    monkeypatch.setattr(model, "export_available", lambda: True)
    assert Designer(Document(), tmp_path).save_c.visible


@pytest.mark.parametrize("port", ["70000", "-1", "http"])
def test_bad_port_is_one_line_and_status_2(port, capsys):
    from flexjoint.cli import main

    with pytest.raises(SystemExit) as e:
        main(["app", "--port", port, "--no-browser"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--port" in err and "expected a port 0..65535" in err


def test_port_in_use_is_one_line_naming_it_and_status_2(capsys):
    import socket

    from flexjoint.cli import main

    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        assert main(["app", "--port", str(port), "--no-browser"]) == 2
    err = capsys.readouterr().err
    assert err == (
        f"flexjoint app: error: --port: got {port}, expected a free port "
        f"(127.0.0.1:{port} is already in use)\n"
    )


@pytest.mark.parametrize("kind", ["missing", "file"])
def test_data_must_be_a_folder(tmp_path, capsys, kind):
    from flexjoint.cli import main

    path = tmp_path / "x"
    if kind == "file":
        path.write_text("{}")
    assert main(["app", "--port", "0", "--no-browser", "--data", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--data: got" in err and "expected an existing folder" in err


def test_tau_typed_or_slid_within_the_sampling_rule(designer):
    n = designer.updates
    assert (designer.tau.start, designer.tau.end) == (0.0025, 0.1)  # tau > Ts = 2 ms
    designer.tau_text.value = "0.02"
    assert designer.updates == n + 1 and designer.tau.value == 0.02
    assert designer.inputs.tau == 0.02
    designer.tau_text.value = "0.001"  # below Ts: refused beside the field, in its terms
    assert _error_lines(designer) == {
        "tau": "tau: got 0.001, expected a time constant above Ts = 2 ms (the sampling rule "
        "tau &gt; Ts): from 0.0025 to 0.1 s"
    }
    assert designer.updates == n + 1 and designer.tau.value == 0.02
    designer.tau.set_from_json("value", 0.03)  # the slider: the typed field follows
    designer.tau.set_from_json("value_throttled", 0.03)
    assert designer.updates == n + 2 and designer.tau_text.value == "0.03"
    assert not _error_lines(designer)
    designer.ts.value = "5 ms"  # a longer period raises the slider's start
    assert designer.tau.start == pytest.approx(0.0055) and designer.updates == n + 3


def test_the_loop_view_travels_when_its_tab_is_shown(designer):
    assert "robust: sampled loop stable" in designer.verdict.text  # always sent
    assert len(designer.loop_src.data["f"]) == 0 and len(designer.nyq_src.data["re"]) == 0
    designer.views.active = 1
    assert len(designer.loop_src.data["f"]) > 100 and "GM" in designer.loop_title.text
    events: list = []
    _data_events(designer.doc, events)
    designer.views.active = 0
    designer.views.active = 1  # shown again, nothing new: nothing is sent
    assert not [e for e in events if e[0] in ("loop_src", "nyq_src", "poles_src")]
    designer.tau_text.value = "0.02"  # a new design while shown: sent at once
    assert any(e[0] == "nyq_src" for e in events)


def test_verdict_and_loop_view_follow_the_sampled_loop(designer):
    designer.views.active = 1  # the loop view's tab
    assert "robust: sampled loop stable" in designer.verdict.text
    assert len(designer.nyq_src.data["re"]) > 100 and len(designer.poles_src.data["x"]) > 3
    assert "GM" in designer.loop_title.text and "PM" in designer.loop_title.text
    assert "N = 0 (clockwise around −1), P = 0, Z = N + P = 0" in designer.nyquist_title.text
    designer.tau_text.value = "0.0025"  # the testbed's DOB diverges at tau = 2.5 ms
    assert (
        "#a4161a" in designer.verdict.text
        and "the DOB run diverged at t =" in designer.verdict.text
    )
    assert "(test passes)" in designer.info.text and "(robust)" not in designer.info.text
    assert "UNSTABLE" in designer.zplane_title.text
    assert max(abs(complex(x, y)) for x, y in zip(*designer.poles_src.data.values())) > 1.0


# --- issue 20: only changed data travels; changes during a computation coalesce -------
def _data_events(doc, record: list) -> None:
    """Record ``(source name, columns)`` of every change of a data source's columns (what
    the server sends the page): all columns for a replaced table, the changed ones for
    an update of some."""
    from bokeh.document.events import ColumnDataChangedEvent, ModelChangedEvent

    def cb(event) -> None:
        for e in getattr(event, "events", [event]):
            if isinstance(e, ColumnDataChangedEvent):
                record.append((e.model.name, sorted(e.cols or e.model.data)))
            elif isinstance(e, ModelChangedEvent) and e.attr == "data":
                record.append((e.model.name, sorted(e.model.data)))

    doc.on_change(cb)


def _slide(designer, tau: float) -> None:  # as the browser sends a released slider
    designer.tau.set_from_json("value", tau)
    designer.tau.set_from_json("value_throttled", tau)


def test_a_new_tau_sends_only_the_columns_that_changed(designer):
    events: list = []
    _data_events(designer.doc, events)
    n = designer.updates
    _slide(designer, 0.015)
    assert designer.updates == n + 1
    sent = dict(events)
    assert len(sent) == len(events)  # one message a source at most
    # the PD alone does not depend on the DOB's tau: its run is not sent again
    assert "pd_src" not in sent
    # the closed loop: the new angles and torque, not the time axis, the load, nor the
    # classic DOB's d_hat (NaN for the motor DOB)
    assert sent["dob_src"] == ["q", "theta", "theta_n", "u"]
    assert sent["w_src"] == ["f"]  # the ends of the new grid; 1/|W| is the same
    assert {"f", "q_db"} <= set(sent["bode_src"])
    # the same values again: nothing at all is sent
    events.clear()
    designer.refresh()
    assert designer.updates == n + 2 and events == []


def test_changes_during_a_computation_coalesce_into_one(tmp_path):
    """A held arrow key: five new tau values while the first computation runs give one
    more computation (of the last value), not five."""

    class Manual:  # an executor whose jobs run when the test says
        def __init__(self) -> None:
            self.jobs: list = []

        def submit(self, fn):
            from concurrent.futures import Future

            fut: Future = Future()
            self.jobs.append((fn, fut))
            return fut

        def run_next(self) -> None:
            fn, fut = self.jobs.pop(0)
            fut.set_result(fn())

    doc = Document()
    ticks: list = []
    doc.add_next_tick_callback = ticks.append  # type: ignore[method-assign]
    pool = Manual()
    designer = Designer(doc, tmp_path, executor=pool)  # type: ignore[arg-type]
    ticks.pop(0)()  # the first computation starts
    assert len(pool.jobs) == 1
    for tau in (0.011, 0.012, 0.013, 0.014, 0.015):
        _slide(designer, tau)
    assert len(pool.jobs) == 1  # coalesced while the first one runs
    pool.run_next()
    ticks.pop(0)()  # its result arrives: the newest values are computed instead
    assert designer.updates == 0 and len(pool.jobs) == 1
    pool.run_next()
    ticks.pop(0)()
    assert designer.updates == 1 and designer.inputs.tau == 0.015
    assert not pool.jobs and not ticks
    _slide(designer, 0.02)  # a change after a pause starts at once
    assert len(pool.jobs) == 1


def test_a_figure_is_built_from_its_spec():
    """_plot makes a figure from a small spec: axes, size, the glyphs in their order and
    the legend's attributes (beside the plot when asked)."""
    from bokeh.models import Span
    from bokeh.plotting import figure

    from flexjoint.app.server import _glyph, _plot

    span = Span(dimension="height", location=1.0)
    fig = _plot(
        figure,
        "spec",
        "a title",
        ("x [s]", "y [m]"),
        (320, 200),
        [
            _glyph("line", [0.0, 1.0], [1.0, 2.0], color="#1f77b4", legend_label="one"),
            _glyph("add_layout", span),
            _glyph("scatter", [0.5], [1.5], marker="x", legend_label="two"),
        ],
        {"click_policy": "hide", "label_text_font_size": "8pt", "right": True},
        x_axis_type="log",
    )
    assert (fig.name, fig.title.text, fig.width, fig.height) == ("spec", "a title", 320, 200)
    assert (fig.xaxis[0].axis_label, fig.yaxis[0].axis_label) == ("x [s]", "y [m]")
    assert type(fig.x_scale).__name__ == "LogScale"
    assert [type(r.glyph).__name__ for r in fig.renderers] == ["Line", "Scatter"]
    assert span in fig.center
    legend = fig.legend[0]
    assert [item.label.value for item in legend.items] == ["one", "two"]
    assert (legend.click_policy, legend.label_text_font_size) == ("hide", "8pt")
    assert legend in fig.right and legend not in fig.center
