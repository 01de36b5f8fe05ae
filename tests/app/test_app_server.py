"""The app's document without a browser: every input updates the views, a bad input
shows one error line and keeps the last good plots, the plant decides the DOB."""

import json

import pytest
from bokeh.document import Document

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


def test_identified_model_from_a_file(designer, tmp_path):
    path = tmp_path / "model.json"
    path.write_text(json.dumps({"estimates": {"b": 0.1, "a": 5.0}}))
    designer.plant.value = "identified"
    assert designer.path.visible
    designer.path.value = str(path)
    assert designer.inputs.num == (0.1,) and designer.inputs.den == (1.0, 0.0, -5.0)
    assert "error" not in designer.status.text


def test_bad_input_is_one_error_line_and_keeps_the_plots(designer):
    designer.plant.value = "custom"
    before = dict(designer.bode_src.data)
    n = designer.updates
    designer.den.value = "1 zero 2"
    assert designer.status.text.count("error:") == 1 and "Pn denominator" in designer.status.text
    assert designer.updates == n and designer.bode_src.data["f"] is before["f"]
    designer.tau.value = 0.001  # below Ts = 10 ms: refused with the bound
    designer.den.value = "1 0 -5.57"
    assert "tau: got 0.001, expected a time constant above Ts = 0.01 s" in designer.status.text


def test_save_buttons(designer):
    designer._save_toml()
    designer._save_json()
    out = designer.out_dir
    assert (out / "scenario.toml").is_file() and (out / "design.json").is_file()
    assert "design (JSON) saved" in designer.status.text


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
