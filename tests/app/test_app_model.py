"""The designer's computations (flexjoint.app.model): design figures, the closed loop,
and the saved files (the scenario TOML runs with `flexjoint run` and gives what the app
showed; the JSON is `flexjoint design dob --json`)."""

import json
import math
import os
import re
from dataclasses import replace
from pathlib import Path

import pytest

from flexjoint.app import model as M
from flexjoint.errors import ParameterError


def test_defaults_pick_the_dob_from_the_plant_form():
    kim, stick = M.defaults("kim"), M.defaults("stick")
    assert kim.dob == "motor" and stick.dob == "classic"
    assert M.defaults("custom").dob == "classic"
    assert replace(stick, num=(2.0,), den=(4.6, 0.02, 0.0)).dob == "motor"
    assert M.motor_form((2.0,), (4.6, 0.02, 0.0)) == (2.3, 0.01)


def test_frequency_view_numbers():
    fv = M.frequency_view(M.defaults("stick"))
    # Q20 at tau = 0.2 s: rejection bandwidth 2.014 rad/s (docs/design.md)
    assert fv["bandwidth_hz"] == pytest.approx(2.01419 / (2 * math.pi), rel=1e-4)
    assert fv["tau_bounds"][0] == 0.01
    assert fv["tau_bounds"][1] == pytest.approx(2 * math.pi / math.sqrt(5.57), rel=1e-6)
    assert fv["nyquist_hz"] == pytest.approx(50.0) and max(fv["fz"]) < 50.0
    # coefficients in [0.8, 1.2] x nominal: W = 1/0.8 - 1 = 0.25; |Q20| <= 1: margin 4
    assert fv["w_inv_db"] == pytest.approx(20 * math.log10(4.0))
    assert fv["margin"] == pytest.approx(4.0, rel=1e-3) and fv["robust"]
    assert 0.3 < fv["tau_max"] < 1.0  # the stick with its PD: a finite bound (0.52 s)
    # the grid starts at 0.01/tau: |1 - Q20(j 0.01/tau)| = |(0.01j)^2 + 0.02j| / |1 + 0.01j|^2
    s0 = abs(-1e-4 + 0.02j) / abs(1 + 0.01j) ** 2
    assert fv["f"][0] == pytest.approx(0.05 / (2 * math.pi))
    assert fv["s_db"][0] == pytest.approx(20 * math.log10(s0), abs=1e-9)


@pytest.mark.parametrize(
    "change, name",
    [
        ({"tau": 0.001}, "tau"),
        ({"q": "Q20"}, "Q"),
        ({"Ts": 0.003}, "Ts"),
        ({"interval": (1.2, 1.5)}, "interval"),
        ({"den": (0.0,)}, "Pn"),
    ],
)
def test_bad_inputs_are_parameter_errors(change, name):
    with pytest.raises(ParameterError, match=name):
        M.frequency_view(replace(M.defaults("kim"), **change))


def test_closed_loop_of_the_testbed_realises_the_stiffness():
    cl = M.run_closed_loop(M.defaults("kim"))
    assert cl["metrics"]["dob.realised_stiffness"] == pytest.approx(50.0, rel=0.03)
    assert cl["metrics"]["pd.realised_stiffness"] > 150.0
    dob = cl["results"]["dob"]
    assert dob.duration == pytest.approx(30.0) and "0.motor_dob.theta_n" in dob.signals
    # the PD run does not depend on the Q design: a second design reuses it
    again = M.run_closed_loop(replace(M.defaults("kim"), tau=0.02))
    assert again["wall_s"]["pd"] == 0.0 and again["results"]["pd"] is cl["results"]["pd"]


def test_saved_scenario_runs_and_gives_what_the_app_showed(tmp_path):
    from flexjoint.scenarios import load, run

    inp = replace(M.defaults("kim"), tau=0.015, q="kim:3-1")
    path = tmp_path / "scenario.toml"
    path.write_text(M.scenario_toml(inp))
    sc = load(str(path))
    assert sc.variants == ["pd", "dob"]
    res = run(sc, variants=["dob"])
    shown = M.run_closed_loop(inp)["metrics"]["dob.realised_stiffness"]
    assert res.metrics["dob.realised_stiffness"] == pytest.approx(shown, rel=1e-12)
    stick = replace(M.defaults("stick"), q="Q31", tau=0.1)
    (tmp_path / "stick.toml").write_text(M.scenario_toml(stick))
    table = load(str(tmp_path / "stick.toml")).raw["variants"][1]["controllers"][0]
    assert table == {
        "kind": "classic_dob",
        "outer": {
            "kind": "motor_pd",
            "Kc": 70.0,
            "Kd": 10.0,
            "rate_hz": 100.0,
            "track_velocity": False,
        },
        "Pn": {"num": [0.095], "den": [1.0, 0.0, -5.57]},
        "Q": "Q31",
        "tau": 0.1,
        "rate_hz": 100.0,
        "method": "zoh",
        "output": "q",
        "realization": "ss",
    }


def test_tables_are_the_descriptions_and_the_pd_is_the_shipped_one(monkeypatch):
    """The app's controller tables are the descriptions' to_table(); the PD gains are
    those of the shipped scenario's pd variant, not a copy in the app."""
    from flexjoint.scenarios.build import controller_specs
    from flexjoint.sim.blocks import from_table

    for plant, base in (("kim", "kim2014-testbed"), ("stick", "leejung-onewheel")):
        inp = M.defaults(plant)
        raw = M.scenario_raw(inp)
        pd_table = raw["variants"][0]["controllers"][0]
        dob_table = raw["variants"][1]["controllers"][0]
        sc = M._base(base)
        (shipped,) = controller_specs(sc, sc.model.variants[sc.variants.index("pd")])
        pd = from_table(pd_table)
        assert (pd.Kc, pd.Kd) == (shipped.Kc, shipped.Kd)
        assert pd.rate_hz == 1.0 / inp.Ts
        assert from_table(dob_table).to_table() == dob_table
    # a shipped file with other gains gives other tables: nothing is copied by hand
    real = M._base

    def other_gains(name):
        gains = {"variants.pd.controllers.0.Kc": 33.0, "variants.pd.controllers.0.Kd": 3.0}
        return real(name).with_overrides(gains)

    monkeypatch.setattr(M, "_base", other_gains)
    raw = M.scenario_raw(M.defaults("kim"))
    assert raw["variants"][0]["controllers"][0]["Kc"] == 33.0
    assert raw["variants"][1]["controllers"][0]["inner"]["Kd"] == 3.0


def test_design_json_is_the_design_command_output():
    d = M.design_json(M.defaults("stick"))
    assert (d["schema"], d["version"], d["kind"]) == ("flexjoint.design", 2, "dob")
    assert d["q_spec"] == "Q20" and d["ts"] == 0.01 and d["method"] == "zoh"
    assert [round(x, 1) for x in d["pn_inv_q_z"]["num"]] == [263.2, -526.1, 262.8]
    k = M.design_json(M.defaults("kim"))
    assert k["c_z_method"] == "tustin" and k["c1"] > 0


def test_identified_model_contents():
    cases = [
        ({"estimates": {"Bn": 2.1, "Dn": 0.02}}, ((1.0,), (2.1, 0.02, 0.0))),
        ({"b": 0.1, "a": 5.0, "ci": {}}, ((0.1,), (1.0, 0.0, -5.0))),
        ({"pn": {"num": [1.0], "den": [1.0, 2.0, 1.0]}}, ((1.0,), (1.0, 2.0, 1.0))),
    ]
    for data, expect in cases:
        assert M.identified_from_json(json.dumps(data).encode(), "m.json") == expect
    with pytest.raises(ParameterError, match="'bad.json', expected a JSON object with Bn"):
        M.identified_from_json(b'{"K": 1}', "bad.json")
    with pytest.raises(ParameterError, match="'x.json', expected a JSON file"):
        M.identified_from_json(b"\xff\xfe not json", "x.json")
    with pytest.raises(ParameterError, match="expected a JSON file"):
        M.identified_from_json(b"[" * 100000, "deep.json")  # nesting: no RecursionError
    with pytest.raises(ParameterError, match="at most 1 MiB"):
        M.identified_from_json(b" " * (M.MAX_MODEL_BYTES + 1), "big.json")


def test_uploaded_model_is_bounded_before_decoding():
    import base64

    text = base64.b64encode(json.dumps({"b": 0.1, "a": 5.0}).encode()).decode()
    assert M.identified_from_upload(text, "m.json") == ((0.1,), (1.0, 0.0, -5.0))
    # far too long: refused by its length (invalid base64, which is never decoded)
    with pytest.raises(ParameterError, match="'big.json', expected a file of at most 1 MiB"):
        M.identified_from_upload("!" * (2 * M.MAX_MODEL_BYTES), "big.json")
    with pytest.raises(ParameterError, match="base64"):
        M.identified_from_upload("not base64!", "m.json")
    with pytest.raises(ParameterError, match="one uploaded JSON file"):
        M.identified_from_upload(["a", "b"], ["a.json", "b.json"])
    # the browser sends a file name, never a path; a path would show as its last part
    with pytest.raises(ParameterError) as e:
        M.identified_from_upload(base64.b64encode(b"{}").decode(), "/srv/secret/m.json")
    assert "srv" not in str(e.value) and "'m.json'" in str(e.value)


@pytest.fixture
def data_dir(tmp_path):
    """A data folder: a model, a link to it, a link out, a FIFO, a sub-folder, a big
    file and a hidden one; ``outside.json`` lies outside it."""
    d = tmp_path / "data"
    d.mkdir()
    (d / "model.json").write_text(json.dumps({"estimates": {"Bn": 2.1, "Dn": 0.02}}))
    (d / "inside-link.json").symlink_to("model.json")
    (tmp_path / "outside.json").write_text(json.dumps({"b": 0.1, "a": 5.0}))
    (d / "out-link.json").symlink_to(tmp_path / "outside.json")
    (d / "etc-link").symlink_to("/etc/passwd")
    os.mkfifo(d / "fifo.json")
    (d / "sub").mkdir()
    (d / "big.json").write_bytes(b" " * (M.MAX_MODEL_BYTES + 1))
    (d / ".hidden.json").write_text("{}")
    return d


def test_data_folder_offers_its_regular_files_only(data_dir):
    folder = M.DataFolder(data_dir)
    assert folder.names() == ["big.json", "inside-link.json", "model.json"]
    assert folder.model("model.json") == ((1.0,), (2.1, 0.02, 0.0))
    assert folder.model("inside-link.json") == ((1.0,), (2.1, 0.02, 0.0))
    with pytest.raises(ParameterError, match="'big.json', expected a file of at most 1 MiB"):
        folder.read("big.json")


@pytest.mark.parametrize(
    "name",
    [
        "out-link.json",  # a link out of the folder
        "etc-link",
        "../outside.json",  # a path, not a name of the folder
        "/etc/shadow",
        "/etc/no-such-file",
        "sub",
        "missing.json",
        "",
        "model.json\0",
        None,
        ["model.json"],
    ],
)
def test_data_folder_refuses_all_else_alike(data_dir, name):
    with pytest.raises(ParameterError) as e:
        M.DataFolder(data_dir).read(name)
    # the same words whether or not something of that name exists somewhere
    assert str(e.value).startswith("identified model: got ")
    assert str(e.value).endswith("expected one of the data folder's regular files")
    assert str(data_dir) not in str(e.value)


def test_a_fifo_in_the_data_folder_does_not_block(data_dir):
    import threading

    outcome: list = []

    def read():
        try:
            M.DataFolder(data_dir).read("fifo.json")
        except ParameterError as e:
            outcome.append(str(e))

    t = threading.Thread(target=read, daemon=True)
    t.start()
    t.join(10)
    assert not t.is_alive(), "reading a FIFO blocked"
    assert outcome == [
        "identified model: got 'fifo.json', expected one of the data folder's regular files"
    ]


def test_a_device_in_the_data_folder_is_refused(data_dir):
    import stat

    try:
        os.mknod(data_dir / "null", stat.S_IFCHR | 0o600, os.makedev(1, 3))
    except (PermissionError, OSError):
        pytest.skip("cannot make a device node here")
    folder = M.DataFolder(data_dir)
    assert "null" not in folder.names()
    with pytest.raises(ParameterError, match="data folder's regular files"):
        folder.read("null")


def test_data_folder_must_be_a_folder(tmp_path):
    with pytest.raises(ParameterError, match="--data: got .*, expected an existing folder"):
        M.DataFolder(tmp_path / "missing")
    (tmp_path / "file").write_text("")
    with pytest.raises(ParameterError, match="--data"):
        M.DataFolder(tmp_path / "file")


FIELDS = {"plant": "kim", "q": "kim:3-2", "tau": 0.01, "ts": "2 ms", "method": "tustin"}


@pytest.mark.parametrize(
    "change, message",
    [
        ({"ts": ""}, "Ts: got '', expected one of 0.5 ms, 1 ms, 2 ms"),
        ({"ts": "2"}, "Ts: got '2', expected one of"),
        ({"ts": None}, "Ts: got None"),
        ({"tau": "abc"}, "tau: got 'abc', expected a number [s]"),
        ({"tau": float("nan")}, "tau: got nan, expected a finite number [s]"),
        ({"tau": None}, "tau: got None"),
        ({"interval": ()}, "interval: got (), expected two factors"),
        ({"interval": (float("nan"), 1.2)}, "interval: got nan, expected a finite number"),
        ({"interval": "0.8 1.2"}, "interval: got '0.8 1.2'"),
        ({"q": ""}, "Q: got '', expected one of kim:1"),
        ({"q": "Q20"}, "Q: got 'Q20', expected one of kim:1"),
        ({"method": ""}, "method: got '', expected one of"),
        ({"plant": ""}, "plant: got '', expected one of kim, stick"),
        ({"plant": "custom", "num": "1 x"}, None),  # a new plant starts with its defaults
    ],
)
def test_fields_of_the_page_are_checked(change, message):
    fields = {"interval": (0.8, 1.2), **FIELDS, **change}
    base = M.defaults("kim")
    if message is None:
        assert M.inputs_from_fields(base, **fields).num == (0.095,)
        return
    with pytest.raises(ParameterError) as e:
        M.inputs_from_fields(base, **fields)
    assert str(e.value).startswith(message), str(e.value)


@pytest.mark.parametrize(
    "num, den, message",
    [
        ("", "1 0", "Pn numerator: got '', expected at least one coefficient"),
        ("1", "1 zero", "Pn denominator: got '1 zero', expected numbers"),
        ("1", "1 inf", "Pn denominator: got '1 inf', expected finite numbers"),
        ("1", "1" * 2000, "Pn denominator: got '111"),
    ],
)
def test_custom_coefficients_are_checked(num, den, message):
    base = M.defaults("custom")
    fields = {**FIELDS, "plant": "custom", "q": "Q20", "ts": "10 ms", "method": "zoh"}
    with pytest.raises(ParameterError, match=re.escape(message)):
        M.inputs_from_fields(base, **fields, interval=(0.8, 1.2), num=num, den=den)


def test_identified_plant_needs_a_file():
    base = M.defaults("kim")
    fields = {**FIELDS, "plant": "identified", "interval": (0.8, 1.2)}
    with pytest.raises(ParameterError, match="identified model: got 'no file'"):
        M.inputs_from_fields(base, **fields)
    inp = M.inputs_from_fields(base, **fields, identified=((1.0,), (2.1, 0.02, 0.0), "m.json"))
    assert inp.dob == "motor" and inp.identified == "m.json" and inp.q == "kim:3-2"


def test_toml_writer_round_trips(tmp_path):
    from flexjoint.scenarios import load

    raw = M.scenario_raw(M.defaults("stick"))
    (tmp_path / "s.toml").write_text(M.toml_text(raw))
    assert load(str(tmp_path / "s.toml")).raw == raw


def test_export_button_writes_the_generated_c(tmp_path):
    assert M.export_available()  # flexjoint.export ships with the package
    files = M.export_c_code(M.defaults("kim"), tmp_path)
    assert files and any(str(f).endswith(".c") for f in files)
    header = next(f for f in files if str(f).endswith(".h"))
    assert "app_dob_step" in header.read_text()


def test_the_exported_c_is_the_saved_scenarios_dob(tmp_path):
    """The app exports its DOB description directly (tau: a float, the description, its
    lower(), the C tables); the saved scenario's variant, read back, gives the same files."""
    from flexjoint.export import export_c
    from flexjoint.scenarios import build, load

    inp = M.defaults("kim")
    direct = M.export_c_code(inp, tmp_path / "app")
    (tmp_path / "saved.toml").write_text(M.scenario_toml(inp))
    sc = load(str(tmp_path / "saved.toml"))
    (ctrl,) = build.controllers(sc, sc.model.variants[sc.variants.index("dob")])
    saved = export_c(ctrl, build.robot(sc), tmp_path / "run", prefix="app_dob")
    assert sorted(p.name for p in map(Path, direct)) == sorted(p.name for p in map(Path, saved))
    for a in direct:
        b = tmp_path / "run" / Path(a).name
        assert Path(a).read_bytes() == b.read_bytes(), Path(a).name


def test_saves_take_a_new_numbered_name(tmp_path):
    from concurrent.futures import ThreadPoolExecutor

    out = tmp_path / "out"
    first = M.save_new(out, "design.json", "one\n")
    assert first == str(out / "design.json") and os.path.isabs(first)
    (out / "design-2.json").write_text("not ours\n")
    assert M.save_new(out, "design.json", "two\n") == str(out / "design-3.json")
    assert (out / "design.json").read_text() == "one\n"
    assert (out / "design-2.json").read_text() == "not ours\n"
    # sessions saving at once each get their own file
    with ThreadPoolExecutor(8) as pool:
        paths = list(pool.map(lambda k: M.save_new(out, "s.toml", f"{k}\n"), range(40)))
    assert len(set(paths)) == 40
    assert sorted(open(p).read() for p in paths) == sorted(f"{k}\n" for k in range(40))
    assert sorted(os.listdir(out))[:3] == ["design-2.json", "design-3.json", "design.json"]
    assert not [n for n in os.listdir(out) if n.startswith(".")]
    assert M.new_folder(out, "c") == str(out / "c") and M.new_folder(out, "c").endswith("c-2")


@pytest.mark.parametrize("plant", ["kim", "custom-motor"])
def test_the_pd_baseline_is_the_saved_scenarios_pd_variant(tmp_path, plant):
    """Issue 20: the grey 'PD alone' curve is simulated from the very scenario the app
    saves (its robot, sensors and signals), to 1e-9 of `flexjoint run` of that file."""
    import numpy as np

    from flexjoint.scenarios import load
    from flexjoint.scenarios.runner import run_variant

    inp = M.defaults("kim")
    if plant == "custom-motor":  # a motor-form custom plant: the testbed's base too
        inp = replace(inp, plant="custom")
    cl = M.run_closed_loop(inp)
    p = tmp_path / "app-design.toml"
    p.write_text(M.scenario_toml(inp))
    sc = load(p)
    for v in ("pd", "dob"):
        ref, _ = run_variant(sc, v)
        got = cl["results"][v]
        assert got.t.shape == ref.t.shape
        assert np.max(np.abs(got.q - ref.q)) <= 1e-9
        assert np.max(np.abs(got.u - ref.u)) <= 1e-9


def test_motor_nominal_is_the_motor_form_or_a_one_line_error():
    assert M.motor_nominal([1.0], [2.3, 0.01, 0.0]) == (2.3, 0.01)
    assert M.motor_nominal([2.0], [4.6, 0.02, 0.0]) == (2.3, 0.01)
    with pytest.raises(ParameterError, match=r"^Pn: got .*, expected a motor form c/\(a s\^2"):
        M.motor_nominal([0.095], [1.0, 0.0, -5.57])  # the stick: Lee & Jung's classic DOB
