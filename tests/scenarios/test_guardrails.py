"""Guardrails of the scenario layer: plot series are checked when the file is loaded,
and the with_overrides example of docs/scenarios.md runs as written."""

import re
from pathlib import Path

import pytest

from flexjoint.scenarios import ScenarioError, load

DOC = Path(__file__).resolve().parents[2] / "docs" / "scenarios.md"


def test_plot_series_names_are_checked_at_load():
    sc = load("kim2014-testbed")
    with pytest.raises(ScenarioError) as e:
        sc.with_overrides({"plots.0.series": ["theta", "theta_nn"]})
    msg = str(e.value)
    assert "plots.0.series.1" in msg and "unknown name 'theta_nn'" in msg
    assert "theta_n" in msg  # the logged signals are listed
    # a signal that only some variants log is fine (the others draw no line)
    assert sc.with_overrides({"plots.0.series": ["theta", "theta_n", "q_d - q"]})
    # restricted to variants that do not log it: refused
    with pytest.raises(ScenarioError, match="plots.0.series.1"):
        sc.with_overrides({"plots.0.series": ["theta", "theta_n"], "plots.0.variants": ["pd"]})


def test_every_shipped_plot_names_logged_series():
    from flexjoint.scenarios import list_scenarios

    for name, _ in list_scenarios():
        load(name)  # would raise on an unknown plot series


def _python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_the_with_overrides_example_of_the_docs_runs():
    (block,) = [b for b in _python_blocks(DOC.read_text()) if "with_overrides" in b]
    ns: dict = {}
    exec(compile(block, str(DOC), "exec"), ns)
    sc2, res = ns["sc2"], ns["res"]
    assert sc2.raw["friction"]["f_c"] == 18.0
    assert sc2.raw["variants"][2]["controllers"][0]["tau"] == 0.02
    # the last line of the example: the DOB variant alone, no time series kept
    assert res.results == {} and not res.diverged
    assert {k.split(".")[0] for k in res.metrics} == {"dob"}
    assert res.metrics["dob.realised_stiffness"] == pytest.approx(50.0, rel=0.05)


CONVENTIONS = DOC.parent / "conventions.md"


def test_rate_wording_states_the_period_rule_and_its_example_holds():
    from flexjoint.errors import ParameterError
    from flexjoint.sim.blocks import period_steps

    for doc in (DOC, CONVENTIONS):
        text = doc.read_text()
        assert "integer multiple of `1/h`" not in text, doc.name
        assert "whole number of physics steps" in text and "1/(k h)" in text, doc.name
    assert period_steps(500.0, 1e-4, "b") == 20 and period_steps(1e4, 1e-4, "b") == 1
    with pytest.raises(ParameterError, match="integer multiple of the physics step"):
        period_steps(300.0, 1e-4, "b")


def test_one_import_path_per_block():
    import importlib

    from flexjoint.sim.blocks import BLOCK_KINDS

    text = CONVENTIONS.read_text()
    rows = re.findall(r"^\| `(flexjoint[a-z.]*)` \| (.*) \|$", text, flags=re.M)
    documented = {}
    for module, names in rows:
        for name in re.findall(r"`([A-Za-z]+)`", names):
            documented[name] = module
    # every registered block kind, and the friction blocks that have no kind, once
    expected = {cls.__name__ for cls in BLOCK_KINDS.values()} | {
        "PythonController",
        "FrictionObserver",
        "LuGreCompensation",
    }
    assert set(documented) == expected
    for name, module in documented.items():
        mod = importlib.import_module(module)
        assert name in mod.__all__, (name, module)
        others = {"flexjoint.sim", "flexjoint.sim.controllers"} - {module}
        for other in others:  # and not re-exported by the other public path
            assert name not in importlib.import_module(other).__all__, (name, other)
