"""The command line never prints a traceback: whatever a sub-command raises ends as one
line on stderr, status 2 for bad input (USER_ERRORS: also TypeError, OverflowError,
RecursionError), status 1 for a run that failed otherwise (out of memory, a dead worker
process, an internal error)."""

import argparse
import os
from concurrent.futures.process import BrokenProcessPool

import numpy as np
import pytest

import flexjoint.cli as fcli
from fj_toml import tiny_scenario
from flexjoint.cli import main

TINY = tiny_scenario(metric=False)


def _raiser(exc):
    def func(args):
        raise exc

    return func


@pytest.fixture
def fake_command(monkeypatch):
    """``flexjoint boom`` runs ``func`` (set by the test) instead of a real sub-command."""
    holder = {}
    real = fcli.build_parser

    def build():
        parser = real()
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        p = sub.add_parser("boom")
        p.set_defaults(func=lambda args: holder["func"](args))
        return parser

    monkeypatch.setattr(fcli, "build_parser", build)
    return holder


def _one_line(capsys):
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.endswith("\n") and err.count("\n") == 1, err
    return err.strip()


@pytest.mark.parametrize(
    "exc, status, text",
    [
        (TypeError("seed: incompatible function arguments\n  (int) -> None"), 2, "seed: incompat"),
        (OverflowError("int too large to convert to float"), 2, "int too large"),
        (RecursionError("maximum recursion depth exceeded"), 2, "maximum recursion depth"),
        (MemoryError(), 1, "out of memory (MemoryError)"),
        (BrokenProcessPool("A process in the pool was terminated abruptly"), 1, "worker process"),
        (KeyError("x"), 1, "internal error, please report it (KeyError: 'x')"),
        (RuntimeError(""), 1, "internal error, please report it (RuntimeError)"),
    ],
)
def test_whatever_escapes_is_one_line(fake_command, capsys, exc, status, text):
    fake_command["func"] = _raiser(exc)
    assert main(["boom"]) == status
    err = _one_line(capsys)
    assert err.startswith("flexjoint boom: error: ") and text in err, err


def test_numpy_allocation_error_is_out_of_memory(fake_command, capsys):
    def alloc(args):
        np.empty(2**45, dtype=np.float64)  # 256 TB, beyond any address space: MemoryError

    fake_command["func"] = alloc
    assert main(["boom"]) == 1
    err = _one_line(capsys)
    assert "out of memory" in err and "Unable to allocate" in err, err


def test_a_message_that_cannot_be_printed_still_gives_a_line(fake_command, capsys):
    class Odd(Exception):
        def __str__(self):
            raise ValueError("no text")

    fake_command["func"] = _raiser(Odd())
    assert main(["boom"]) == 1
    assert _one_line(capsys) == "flexjoint boom: error: internal error, please report it (Odd)"


@pytest.mark.parametrize(
    "old, new, field",
    [
        ("h = 1e-4", "h = 1e-4\nseed = 18446744073709551616", "seed"),
        ("h = 1e-4", "h = 1e-300", "h"),
        ('name = "pd"', 'name = "pd"\nsensors = {delay = 2147483648}', "variants.0.sensors.delay"),
        ("Kd = 5.0", 'Kd = "5"', "variants.0.controllers.0.Kd"),
    ],
)
def test_run_of_a_bad_file_is_one_line_and_writes_nothing(tmp_path, capsys, old, new, field):
    p = tmp_path / "s.toml"
    p.write_text(TINY.replace(old, new, 1))
    out = tmp_path / "out"
    assert main(["run", str(p), "--out", str(out)]) == 2
    err = _one_line(capsys)
    assert err.startswith(f"flexjoint run: error: {p}: {field}: got "), err
    assert sorted(os.listdir(tmp_path)) == ["s.toml"]


def test_run_of_a_deep_file_is_one_line(tmp_path, capsys):
    p = tmp_path / "deep.toml"
    p.write_text(TINY + "x = " + "[" * 100_000 + "]" * 100_000 + "\n")
    assert main(["run", str(p), "--out", str(tmp_path / "out")]) == 2
    assert _one_line(capsys).startswith(f"flexjoint run: error: {p}: (nesting): ")


def crash_work(*args):  # module level: run by the forked pool (the worker's arguments)
    os._exit(3)  # the worker dies (as if killed or out of memory)


def test_reproduce_with_a_crashing_worker_is_one_line(tmp_path, capsys, monkeypatch):
    import flexjoint.scenarios.cli as scli

    monkeypatch.setattr(scli, "_work", crash_work)
    out = tmp_path / "r"
    status = main(
        ["reproduce", "--out", str(out), "--jobs", "2", "leejung-onewheel", "kim2014-testbed"]
    )
    err = capsys.readouterr().err
    assert "Traceback" not in err, err
    last = err.strip().splitlines()[-1]
    assert status == 1 and last.startswith("flexjoint reproduce: error: "), err
    assert os.listdir(tmp_path) == []  # neither the output nor its temporary folder


def test_an_os_error_names_the_final_path_not_a_temporary_one():
    from flexjoint.cli import error_line, user_path

    e = OSError(28, "No space left on device", "/r/.out.tmp-1234-0a1b2c/leejung/series.parquet")
    assert error_line("flexjoint run", e) == (
        "flexjoint run: error: /r/out/leejung/series.parquet: No space left on device\n"
    )
    assert user_path("/r/.results.parquet.77.abcdef012345.tmp") == "/r/results.parquet"
    assert user_path("/r/.hidden/plain.tmp") == "/r/.hidden/plain.tmp"  # not one of ours
