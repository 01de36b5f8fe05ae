"""The designer's computations (flexjoint.app.model): design figures, the closed loop,
and the saved files (the scenario TOML runs with `flexjoint run` and gives what the app
showed; the JSON is `flexjoint design dob --json`)."""

import json
import math
from dataclasses import replace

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
        "Q": "Q31",
        "tau": 0.1,
        "Pn": {"num": [0.095], "den": [1.0, 0.0, -5.57]},
        "method": "zoh",
        "outer": {"kind": "motor_pd", "Kc": 70.0, "Kd": 10.0, "rate_hz": 100.0},
    }


def test_design_json_is_the_design_command_output():
    d = M.design_json(M.defaults("stick"))
    assert d["q_spec"] == "Q20" and d["ts"] == 0.01 and d["method"] == "zoh"
    assert [round(x, 1) for x in d["pn_inv_q_z"]["num"]] == [263.2, -526.1, 262.8]
    k = M.design_json(M.defaults("kim"))
    assert k["c_z_method"] == "tustin" and k["c1"] > 0


def test_identified_model_files(tmp_path):
    cases = {
        "motor.json": ({"estimates": {"Bn": 2.1, "Dn": 0.02}}, ((1.0,), (2.1, 0.02, 0.0))),
        "stick.json": ({"b": 0.1, "a": 5.0, "ci": {}}, ((0.1,), (1.0, 0.0, -5.0))),
        "tf.json": ({"pn": {"num": [1.0], "den": [1.0, 2.0, 1.0]}}, ((1.0,), (1.0, 2.0, 1.0))),
    }
    for name, (data, expect) in cases.items():
        (tmp_path / name).write_text(json.dumps(data))
        assert M.read_identified(tmp_path / name) == expect
    (tmp_path / "bad.json").write_text('{"K": 1}')
    with pytest.raises(ParameterError, match="Bn and Dn"):
        M.read_identified(tmp_path / "bad.json")
    with pytest.raises(ParameterError, match="readable JSON"):
        M.read_identified(tmp_path / "missing.json")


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
    assert "fj_app_dob_step" in header.read_text()
