"""Every TOML flexjoint writes goes through one writer (flexjoint._io.toml_value, on
tomli-w): hostile strings stay strings, the files parse back to what was written."""

import math
import tomllib

import pytest

from flexjoint._io import toml_key, toml_value

HOSTILE = [
    'a"b',
    "back\\slash",
    "line\nbreak\r\n",
    "tab\tand\x7fdel\x00nul",
    '"]\n[evil]\nx = 1\n#',
    "ünïcödé ✓",
    "",
]


@pytest.mark.parametrize("text", HOSTILE)
def test_strings_round_trip(text):
    assert tomllib.loads(f"v = {toml_value(text)}\n")["v"] == text
    assert tomllib.loads(f"{toml_key(text or 'k')} = 1\n") == {text or "k": 1}


def test_numbers_arrays_and_inline_tables():
    v = {"num": [1.0, 2.5e-300], "den": [1, -3], "ok": True, "name": 'x"y'}
    back = tomllib.loads(f"v = {toml_value(v)}\n")["v"]
    assert back == v
    assert toml_value(0.1234567891, number=lambda x: f"{x:.3g}") == "0.123"
    inf = tomllib.loads(f"v = {toml_value(math.inf)}\n")["v"]
    assert inf == math.inf
    with pytest.raises(ValueError, match="TOML value"):
        toml_value(object())


def test_identification_fragment_with_a_hostile_string_parses():
    from flexjoint.identify.result import Identification

    r = Identification("friction", {"f_c": 1.0}, {}, [], toml_table="friction")
    r.info["toml_extra"] = {"kind": 'coulomb"\n[x]\ny = 1'}
    table = tomllib.loads(r.to_toml())
    assert set(table) == {"friction"}
    assert table["friction"]["kind"] == 'coulomb"\n[x]\ny = 1'


def test_app_scenario_text_with_a_hostile_name_parses():
    from flexjoint.app.model import toml_text

    raw = {"name": 'a"\n[b]', "variants": [{"name": "x\\y", "Pn": {"num": [1.0]}}]}
    assert tomllib.loads(toml_text(raw)) == raw
