"""A scenario naming a compiled controller loads its shared object (native code: its
constructor runs at once) only when a run of that variant is asked for with the opt-in:
never to load or validate the file, to run another variant, or without --allow-native /
allow_native=True, which is refused with one line naming the library and the flag."""

from __future__ import annotations

import pytest

from fj_native import PREFIX, RATE_HZ, marker, marker_library
from flexjoint.cli import main as cli_main
from flexjoint.scenarios import ScenarioError, load, run
from flexjoint.scenarios.runner import run_variant

SCENARIO = f"""
name = "native-opt-in"
title = "a motor PD and the same PD compiled"
duration = 0.6
[robot]
kind = "inertia"
J = [1.0]
[drive]
B = 2.3
K = 2e4
[[signals.reference]]
kind = "step"
amplitude = 0.1
[[variants]]
name = "pd"
[[variants.controllers]]
kind = "motor_pd"
[[variants]]
name = "compiled"
[[variants.controllers]]
kind = "compiled"
library = "libmk.so"
prefix = "{PREFIX}"
[[variants]]
name = "dob-compiled"
[[variants.controllers]]
kind = "motor_dob"
Bn = 2.3
tau = 0.01
inner = {{ kind = "compiled", library = "libmk.so", prefix = "{PREFIX}", rate_hz = {RATE_HZ} }}
[[metrics]]
name = "final_q"
kind = "final"
series = "q"
[[metrics]]
name = "tau_c_rms"
kind = "rms"
series = "tau_c"
variants = ["dob-compiled"]
"""

REFUSED = (
    r"variants\.1\.controllers\.0\.library: got '.*libmk\.so', expected an explicit "
    r"opt-in .*--allow-native"
)


@pytest.fixture
def study(tmp_path):
    """(scenario file, library): a fresh library copy, so its constructor can run again."""
    so = marker_library(tmp_path)
    path = tmp_path / "native.toml"
    path.write_text(SCENARIO)
    return path, so


def test_load_and_validate_never_load_the_library(study):
    path, so = study
    sc = load(str(path))
    assert sc.variants == ["pd", "compiled", "dob-compiled"]
    sc.with_overrides({"duration": 0.8, "variants.compiled.controllers.0.prefix": PREFIX})
    # the wrapper's own signals are known without loading its compiled block
    assert sc.derived["logged"]["dob-compiled"][-1] == "0.motor_dob.tau_k"
    assert not marker(so).exists()


def test_a_run_without_the_opt_in_is_refused_before_anything_runs(study):
    path, so = study
    sc = load(str(path))
    with pytest.raises(ScenarioError, match=REFUSED):
        run(sc)
    with pytest.raises(ScenarioError, match=r"variants\.2\.controllers\.0\.inner\.library: "):
        run(sc, variants=["pd", "dob-compiled"])
    with pytest.raises(ScenarioError, match=REFUSED):
        run_variant(sc, "compiled")
    assert not marker(so).exists()


def test_another_variant_runs_without_loading_it(study):
    path, so = study
    res = run(load(str(path)), variants=["pd"])
    assert res.metrics["pd.final_q"] > 0.03  # it ran: the link moves towards 0.1 rad
    assert not marker(so).exists()


def test_with_the_opt_in_the_compiled_variants_run(study):
    path, so = study
    res = run(load(str(path)), allow_native=True)
    assert marker(so).exists()
    assert res.results["compiled"].meta["rates_hz"] == [RATE_HZ]
    # the compiled PD is the motor PD (defaults Kc = 50, Kd = 5) at the same rate
    assert res.metrics["compiled.final_q"] == pytest.approx(res.metrics["pd.final_q"], rel=1e-9)
    assert res.metrics["dob-compiled.tau_c_rms"] > 0.0


def test_the_librarys_own_rate_is_checked_at_the_run(study, tmp_path):
    path, so = study
    text = SCENARIO.replace(f"rate_hz = {RATE_HZ}", "rate_hz = 1000.0")
    (tmp_path / "fast.toml").write_text(text)
    sc = load(str(tmp_path / "fast.toml"))  # loads: the rate is checked at the run
    assert not marker(so).exists()
    with pytest.raises(
        ScenarioError, match=r"variants\.2\.controllers\.0\.inner\.rate_hz: .*own rate 500 Hz"
    ):
        run(sc, variants=["dob-compiled"], allow_native=True)


def test_a_wrapped_compiled_controller_needs_its_rate_written(study, tmp_path):
    path, so = study
    (tmp_path / "norate.toml").write_text(SCENARIO.replace(f", rate_hz = {RATE_HZ}", ""))
    with pytest.raises(
        ScenarioError, match=r"variants\.2\.controllers\.0\.inner\.rate_hz: got None, expected "
    ):
        load(str(tmp_path / "norate.toml"))
    assert not marker(so).exists()


def _cli(capsys, *args) -> tuple[int, str]:
    code = cli_main(list(args))
    err = capsys.readouterr().err.strip()
    return code, err


def test_cli_run_needs_allow_native(study, tmp_path, capsys):
    path, so = study
    out = tmp_path / "out"
    code, err = _cli(capsys, "run", str(path), "--out", str(out))
    assert code == 2 and "\n" not in err and "Traceback" not in err, err
    assert err.startswith(f"flexjoint run: error: {path}: variants.1.controllers.0.library: ")
    assert "--allow-native" in err and str(so) in err
    assert not marker(so).exists() and not out.exists()

    code, err = _cli(capsys, "run", str(path), "--variant", "pd", "--out", str(out))
    assert code == 0 and not marker(so).exists() and (out / "metrics.json").exists()

    code, err = _cli(capsys, "run", str(path), "--allow-native", "--out", str(tmp_path / "o2"))
    assert code == 0, err
    assert marker(so).exists()


def test_cli_reproduce_needs_allow_native(study, tmp_path, capsys):
    path, so = study
    out = tmp_path / "report"
    code, err = _cli(capsys, "reproduce", str(path), "--out", str(out), "--jobs", "1")
    assert code == 2 and "\n" not in err and "--allow-native" in err, err
    assert not marker(so).exists() and not out.exists()
    code, err = _cli(
        capsys, "reproduce", str(path), "--out", str(out), "--jobs", "1", "--allow-native"
    )
    assert code == 0, err
    assert marker(so).exists() and (out / "report.html").exists()
