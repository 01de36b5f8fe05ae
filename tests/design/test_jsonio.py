"""A design JSON from outside is read with size and depth limits (one line, no
RecursionError), by the Python readers of designs."""

from __future__ import annotations

import json

import pytest

from flexjoint.design.jsonio import MAX_JSON_BYTES, MAX_JSON_DEPTH, json_depth, load_design_json
from flexjoint.errors import ParameterError


def test_depth_counts_brackets_outside_strings():
    assert json_depth("1") == 0
    assert json_depth('{"a": [1, {"b": []}]}') == 4
    assert json_depth('{"a": "[[[[\\"[[["}') == 1


def test_a_deep_file_is_one_parameter_error(tmp_path):
    p = tmp_path / "deep.json"
    p.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(ParameterError, match=r"^--from-json: got .*nested at most 32 deep"):
        load_design_json(p, "--from-json")


def test_the_depth_limit_itself_parses(tmp_path):
    p = tmp_path / "ok.json"
    p.write_text("[" * MAX_JSON_DEPTH + "]" * MAX_JSON_DEPTH)
    assert json_depth(p.read_text()) == MAX_JSON_DEPTH
    load_design_json(p)
    p.write_text("[" * (MAX_JSON_DEPTH + 1) + "]" * (MAX_JSON_DEPTH + 1))
    with pytest.raises(ParameterError):
        load_design_json(p)


def test_a_large_file_and_bad_text_are_refused(tmp_path):
    big = tmp_path / "big.json"
    big.write_text("[" + "0," * (MAX_JSON_BYTES // 2) + "0]")
    with pytest.raises(ParameterError, match="at most 4194304 bytes"):
        load_design_json(big)
    bad = tmp_path / "bad.json"
    bad.write_text('{"q_z": ')
    with pytest.raises(ParameterError, match="the JSON of 'flexjoint design"):
        load_design_json(bad)
    with pytest.raises(OSError):
        load_design_json(tmp_path / "missing.json")


def test_a_real_design_round_trips(tmp_path):
    d = {"ts": 0.01, "q_z": {"num": [0.1], "den": [1.0, -0.9]}, "ss": {"q": {"A": [[0.9]]}}}
    p = tmp_path / "d.json"
    p.write_text(json.dumps(d))
    assert load_design_json(p) == d


def test_export_from_json_of_a_deep_file_exits_2_with_one_line(tmp_path, capsys):
    from flexjoint.cli import main

    p = tmp_path / "deep.json"
    p.write_text('{"q_z": ' + "[" * 100_000 + "]" * 100_000 + "}")
    rc = main(["export", "filter", "--from-json", str(p), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "nested at most 32 deep" in err
