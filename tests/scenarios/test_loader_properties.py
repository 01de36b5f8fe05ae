"""Property: whatever a scenario file holds, ``load`` returns a Scenario or raises one
ScenarioError line naming the file (``<path>: <field>: ...``), never another exception.

Generated inputs (Hypothesis, derandomized, bounded): the keys of a valid scenario set to
arbitrary TOML values (huge and negative integers, nan, inf, 1e-300, strings, bools,
lists, tables, deep nesting), unknown keys, and raw text edits (bytes that are not UTF-8,
truncation, deleted characters)."""

import tomllib

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fj_toml import dumps, edited, edits
from flexjoint.scenarios import Scenario, ScenarioError, load

BASE = """name = "prop"
title = "generated"
duration = 0.05
h = 1e-4
seed = 1
log_every = 1
[robot]
kind = "inertia"
J = [1.0]
[drive]
B = 2.3
K = 2e4
D = 1.0
[friction]
kind = "coulomb"
f_c = 1.0
[sensors]
delay = 1
tau_noise = 0.01
[[signals.reference]]
kind = "step"
amplitude = 0.1
[[variants]]
name = "pd"
[[variants.controllers]]
kind = "motor_pd"
Kc = 50.0
Kd = 5.0
rate_hz = 500.0
[[variants]]
name = "dob"
[[variants.controllers]]
kind = "motor_dob"
tau = 0.01
Bn = 2.3
[variants.controllers.inner]
kind = "motor_pd"
Kc = 50.0
Kd = 5.0
rate_hz = 1000.0
[[metrics]]
name = "err"
kind = "rms"
series = "q - q_d"
[[claims]]
id = "c"
text = "t"
metric = "pd.err"
op = "<"
value = 1.0
"""
RAW = tomllib.loads(BASE)
SETTINGS = settings(
    max_examples=200,
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


def _check(path):
    try:
        sc = load(str(path))
    except ScenarioError as e:
        msg = str(e)
        assert msg.startswith(f"{path}: ") and "\n" not in msg and len(msg) < 2000, msg
        return None
    assert isinstance(sc, Scenario) and sc.source == str(path)
    return sc


def test_the_base_file_loads(tmp_path):
    p = tmp_path / "base.toml"
    p.write_text(BASE)
    assert _check(p) is not None
    p.write_text(dumps(RAW))
    assert _check(p) is not None  # the generator's writer round-trips


@SETTINGS
@given(edit_list=st.lists(edits(RAW), min_size=1, max_size=3))
def test_generated_values_load_or_are_one_line(tmp_path, edit_list):
    doc = edited(RAW, edit_list)
    p = tmp_path / "gen.toml"
    p.write_text(dumps(doc))
    _check(p)


@SETTINGS
@given(
    cut=st.integers(min_value=0, max_value=len(BASE)),
    junk=st.binary(max_size=6),
    drop=st.integers(min_value=0, max_value=3),
)
def test_raw_text_edits_load_or_are_one_line(tmp_path, cut, junk, drop):
    data = BASE.encode()
    data = data[:cut] + junk + data[cut + drop :]
    p = tmp_path / "raw.toml"
    p.write_bytes(data)
    _check(p)


def test_with_overrides_never_changes_the_scenario_it_copies():
    from flexjoint.scenarios import load

    sc = load("kim2014-testbed")
    before = repr(sc.raw)
    other = sc.with_overrides(
        {"friction.f_c": 8.0, "robot.J": [2.0], "variants.dob.controllers.0.tau": 0.02}
    )
    again = other.with_overrides({"robot.J": [3.0]})
    assert repr(sc.raw) == before
    assert other.raw["robot"]["J"] == [2.0] and again.raw["robot"]["J"] == [3.0]
    assert other.raw["friction"]["f_c"] == 8.0 and sc.raw["friction"]["f_c"] == 12.0
    assert other.raw["variants"][2]["controllers"][0]["tau"] == 0.02
    assert sc.raw["variants"][2]["controllers"][0]["tau"] == 0.01
