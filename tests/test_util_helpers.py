"""The shared helpers of flexjoint._util, and that the package uses them (one JSON
cleaner, one lazy loader, one one-line argparse error) instead of copies."""

from __future__ import annotations

import argparse
import importlib
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from flexjoint._util import ContentCache, OneLineParser, jsonable, lazy_attributes, one_line_error


# --------------------------------------------------------------------------- jsonable
def test_jsonable_makes_strict_json():
    data = {
        "a": np.array([[1.0, np.nan], [np.inf, -2.5]]),
        3: (np.int64(7), np.float32(0.5), np.bool_(True), None, "x"),
        "nested": [{"f": float("-inf")}, np.float64(1.25)],
    }
    out = jsonable(data)
    assert out == {
        "a": [[1.0, None], [None, -2.5]],
        "3": [7, 0.5, True, None, "x"],
        "nested": [{"f": None}, 1.25],
    }
    assert type(out["3"][0]) is int and type(out["3"][2]) is bool
    assert type(out["nested"][1]) is float
    json.dumps(out, allow_nan=False)  # strict JSON


def test_jsonable_options():
    kept = jsonable({"v": [np.float64("nan"), math.inf]}, finite=False)
    assert math.isnan(kept["v"][0]) and kept["v"][1] == math.inf
    marker = object()
    assert jsonable([marker]) == [marker]  # left for json.dumps to refuse
    assert jsonable([marker], other=lambda o: "obj") == ["obj"]
    with pytest.raises(TypeError):
        json.dumps(jsonable({"x": marker}))


def test_the_json_writers_share_jsonable():
    """The writers of results clean their data with the one helper (a NaN metric, a
    numpy value): identification, robust design, sweep records, bench reports."""
    from flexjoint.bench import _clean
    from flexjoint.identify.result import Identification
    from flexjoint.sweep.study import _plain

    ident = Identification("motor", {"Bn": 2.3}, {}, [], info={"x": np.array([np.nan, 1.0])})
    assert ident.as_dict()["info"] == {"x": [None, 1.0]}
    assert _clean({"k": np.float64(np.nan), "a": np.arange(2)}) == {"k": None, "a": [0, 1]}
    assert math.isnan(_plain(np.float64(np.nan)))  # a drawn value keeps its NaN
    for mod in ("flexjoint.report.rundir", "flexjoint.identify.result", "flexjoint.sweep.store"):
        m = importlib.import_module(mod)
        assert not hasattr(m, "_clean") and not hasattr(m, "_json_default"), mod
    assert importlib.import_module("flexjoint.report.rundir").jsonable is jsonable


# ----------------------------------------------------------------------- lazy loading
@pytest.mark.parametrize(
    ("package", "name"),
    [
        ("flexjoint", "simulate"),
        ("flexjoint.design", "tau_bounds"),
        ("flexjoint.identify", "MeasuredData"),
        ("flexjoint.export", "export_c"),
    ],
)
def test_packages_load_lazily_through_the_one_helper(package, name):
    mod = importlib.import_module(package)
    assert mod.__getattr__.__module__ == "flexjoint._util"
    assert name in dir(mod)
    with pytest.raises(AttributeError, match=rf"^module '{package}' has no attribute 'nope'$"):
        mod.nope  # noqa: B018


def test_importing_flexjoint_loads_nothing_lazy():
    code = (
        "import sys, flexjoint\n"
        "assert 'flexjoint.sim' not in sys.modules\n"
        "f = flexjoint.simulate\n"
        "assert 'flexjoint.sim' in sys.modules and flexjoint.__dict__['simulate'] is f\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_lazy_attributes_on_a_namespace():
    ns: dict = {"__all__": ["dumps"]}
    getattr_, dir_ = lazy_attributes("json", {"dumps": "encoder"}, ns)
    with pytest.raises(AttributeError):
        getattr_("dumps")  # json.encoder has no dumps: the error is the module's
    getattr_, dir_ = lazy_attributes("json", {"JSONEncoder": "encoder"}, ns)
    assert getattr_("JSONEncoder") is json.JSONEncoder and ns["JSONEncoder"] is json.JSONEncoder
    assert dir_() == sorted({"__all__", "JSONEncoder", "dumps"})


# ------------------------------------------------------------------ one-line errors
def test_one_line_errors(capsys):
    p = OneLineParser(prog="flexjoint thing")
    p.add_argument("--n", type=int)
    sub = p.add_subparsers(dest="cmd")
    child = sub.add_parser("go")
    assert isinstance(child, OneLineParser)
    with pytest.raises(SystemExit) as e:
        p.parse_args(["--n", "x"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("flexjoint thing: error: argument --n: invalid int value")
    assert err.count("\n") == 1
    with pytest.raises(SystemExit):
        one_line_error("flexjoint design", "bad")
    assert capsys.readouterr().err == "flexjoint design: error: bad\n"


def test_the_command_lines_use_the_one_parser():
    from flexjoint.cli import build_parser

    top = build_parser()
    assert isinstance(top, OneLineParser)
    subs = next(a for a in top._actions if isinstance(a, argparse._SubParsersAction))
    assert subs.choices and all(isinstance(p, OneLineParser) for p in subs.choices.values())


# ------------------------------------------------------------------ sub-commands
def test_add_command_splits_its_text_and_sets_the_handler():
    from flexjoint._util import add_command

    top = OneLineParser(prog="tool")
    sub = top.add_subparsers(dest="cmd", parser_class=OneLineParser)
    doc = """do a thing
    quickly

    The description: wrapped over
    two lines.

    And a second paragraph.
    """
    p = add_command(sub, "go", len, doc, usage="tool go [-h]")
    assert p.description == "The description: wrapped over two lines. And a second paragraph."
    assert p.usage == "tool go [-h]"
    assert top.parse_args(["go"]).func is len
    assert sub._choices_actions[0].help == "do a thing quickly"
    q = add_command(sub, "stay", None, "only a summary")
    assert q.description is None and "func" not in vars(top.parse_args(["stay"]))


def test_the_commands_keep_their_help_texts():
    """The sub-commands' texts come from one string each (summary, then description);
    what ``flexjoint -h`` and ``flexjoint CMD -h`` show is the text they always had."""
    from flexjoint.cli import build_parser

    top = build_parser()
    subs = next(a for a in top._actions if isinstance(a, argparse._SubParsersAction))
    helps = {a.dest: a.help for a in subs._choices_actions}
    assert helps["bench"] == "run the performance benchmarks"
    assert helps["export"] == "generate C code for a controller or a discrete filter"
    assert helps["design"] == "disturbance-observer design (Q-filters, DOB filters)"
    assert subs.choices["sweep"].description.startswith(
        "Run a sweep file or a shipped sweep (see `flexjoint list`). Finished runs are "
        "persisted one by one in OUT/runs/;"
    )
    assert subs.choices["app"].description.endswith("save the design as JSON, scenario TOML or C.")
    export = subs.choices["export"]
    export_subs = next(a for a in export._actions if isinstance(a, argparse._SubParsersAction))
    assert export_subs.choices["filter"].description == (
        "Generate a discrete filter (Q(z), (Pn^-1 Q)(z), C0(z), ...) as a cascade of "
        "second-order sections in C99."
    )
    for name in ("app", "bench", "sweep"):
        assert callable(subs.choices[name].get_default("func")), name


def test_export_without_what_prints_its_help_and_exits_2(capsys):
    from flexjoint.cli import main

    assert main(["export"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: flexjoint export") and "Generate C99 code" in err


def test_content_cache_is_bounded_and_keeps_only_successes():
    cache = ContentCache(2)
    calls = []

    def value(k):
        calls.append(k)
        return k * 10

    assert [cache.get(k, lambda k=k: value(k)) for k in (1, 2, 1, 3, 1, 2)] == [
        10,
        20,
        10,
        30,
        10,
        20,
    ]
    assert calls == [1, 2, 3, 2]  # 2 was the least recently used when 3 came in
    assert (cache.hits, cache.misses) == (2, 4)

    def fails():
        raise ValueError("no")

    for _ in range(2):
        with pytest.raises(ValueError):
            cache.get("bad", fails)
    assert cache.misses == 6  # a failure is computed again
    cache.clear()
    assert (cache.hits, cache.misses) == (0, 0)
    assert cache.get(1, lambda: 7) == 7
