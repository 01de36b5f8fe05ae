"""Property: every generated command line of ``flexjoint run | sweep | design | identify |
export`` ends as a result (status 0) or as one line on stderr with status 2: never a
traceback, nothing written on failure, nothing written outside the output paths given.

The argv is generated from the parser itself (every sub-command, every option, values
from a pool of hostile strings: negative, huge, nan, 1e-300, 2^64, text, paths), with the
output paths (``--out``, ``--plot``, ``--report``) inside one folder; the inputs are tiny
generated scenario, sweep and data files.  Hypothesis, derandomized, in-process
(``flexjoint.cli.main``).  Options that only make a valid run longer (run counts,
workers, engines) take small values so the whole file runs in well under a minute."""

import argparse
import os
import tomllib

import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from fj_toml import dumps, edited, edits, tiny_scenario
from flexjoint.cli import build_parser, main

COMMANDS = ("run", "sweep", "design", "identify", "export")
TINY = tiny_scenario(top="seed = 0\nlog_every = 1\n", sections="[sensors]\ndelay = 0\n")
SWEEP = """name = "tiny-sweep"
scenario = "tiny.toml"
[[vary]]
field = "drive.B"
grid = [2.0]
"""
CSV = "t,theta,u\n0.0,0.0,0.0\n0.001,0.0,1.0\n0.002,0.001,1.0\n"
INPUTS = {"tiny.toml": TINY, "sweep.toml": SWEEP, "log.csv": CSV, "bin.toml": b"\xff\xfe\x00"}
OUTPUTS = ("--out", "--plot", "--report")

HOSTILE = [
    "0",
    "-1",
    "1",
    "2",
    "0.5",
    "1e-300",
    "1e300",
    "1e400",
    "nan",
    "inf",
    "-inf",
    "2147483648",
    "18446744073709551616",
    "abc",
    "",
    " ",
    "1,2",
    "1,2,3",
    "[1]",
    "3-2",
    "true",
    "--",
    "-x",
    "%s",
    "../x",
    "\u00e9",
    "1e-4",
    "0.001",
    "50",
    "theta=deg",
    "tiny.toml",
    "sweep.toml",
    "log.csv",
    "bin.toml",
    "missing.toml",
    ".",
]
#: options whose large values only make a valid run long, and values that start services
SMALL = {"--runs": ["1", "0", "-1", "x"], "--workers": ["1", "0", "x"], "--jobs": ["1", "0"]}
NO_VALUES = {"--engine": ["dask"], "--scheduler": None}
#: plausible values (by option or positional name), so that many generated lines succeed
VALID = {
    "--q": ["kim:3-2", "kim:2-1", "binomial:2,1", "butterworth:2"],
    "--tau": ["0.01", "0.02"],
    "--ts": ["0.002", "0.001"],
    "--method": ["tustin", "zoh", "exact"],
    "--prewarp-hz": ["20"],
    "--bn": ["2.3"],
    "--dn": ["0.0", "1.0"],
    "--num": ["1"],
    "--den": ["2.3", "0"],
    "--dt": ["0.001"],
    "--data": ["log.csv"],
    "--units": ["theta=rad"],
    "--noise": ["1e-5"],
    "--noise-limit": ["1.0"],
    "--delay": ["0", "1"],
    "--kc": ["50"],
    "--kd": ["5"],
    "--tau-limit": ["0.05"],
    "--bn-range": ["0.1"],
    "--dn-range": ["0.1"],
    "--variant": ["pd"],
    "--precision": ["double", "float"],
    "--prefix": ["ctl"],
    "--name": ["flt"],
    "--amplitude": ["0.5"],
    "--f-min": ["1"],
    "--f-max": ["10"],
    "--duration": ["0.5"],
    "--period": ["0.2"],
    "--joint": ["0"],
    "scenario": ["tiny.toml"],
    "sweep": ["sweep.toml"],
    "files": ["log.csv"],
}


def _walk(parser, prefix=()):
    """``(command path, parser)`` of every leaf sub-command under ``parser``."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        yield prefix, parser
        return
    for name, p in subs[0].choices.items():
        yield from _walk(p, (*prefix, name))


def _leaves():
    from flexjoint.identify.cli import _fit_parser, _plan_parser  # `identify` parses its rest

    root = build_parser()
    out = [(path, p) for path, p in _walk(root) if path and path[0] in COMMANDS]
    out = [(path, p) for path, p in out if path != ("identify",)]
    return out + [(("identify", "plan"), _plan_parser()), (("identify",), _fit_parser())]


LEAVES = _leaves()


def _value(action):
    name = action.option_strings[-1] if action.option_strings else action.dest
    if name in SMALL:
        return st.sampled_from(SMALL[name])
    bad = NO_VALUES.get(name) or []
    choices = [c for c in action.choices or () if c not in bad]
    hostile = st.sampled_from(HOSTILE + choices * 3)
    valid = VALID.get(name) or choices
    return st.one_of(st.sampled_from(valid), st.sampled_from(valid), hostile) if valid else hostile


@st.composite
def command_lines(draw):
    path, parser = draw(st.sampled_from(LEAVES))
    argv = list(path)
    for a in parser._actions:
        if a.option_strings or isinstance(a, argparse._SubParsersAction):
            continue
        if a.dest in ("help",):
            continue
        count = 1 if a.nargs in (None, 1, "+") else draw(st.integers(0, 2))
        if a.nargs == argparse.REMAINDER:
            count = draw(st.integers(0, 3))
        argv += [draw(_value(a)) for _ in range(count)]
    options = [
        a
        for a in parser._actions
        if a.option_strings
        and not {"-h", "--help", "--version"} & set(a.option_strings)
        and "--scheduler" not in a.option_strings
    ]
    chosen = draw(st.lists(st.sampled_from(options), max_size=4, unique_by=id)) if options else []
    # outputs always go below one folder (a default folder in the working directory
    # would be "outside --out")
    required = [
        a
        for a in options
        if (a.required or "--out" in a.option_strings) and all(a is not c for c in chosen)
    ]
    for a in chosen + required:
        flag = a.option_strings[-1]
        if a.nargs == 0:
            argv.append(flag)
        elif flag in OUTPUTS:
            argv += [flag, "@OUT"]
        else:
            count = 1 if a.nargs in (None, 1, "?") else draw(st.integers(1, 3))
            argv += [flag, *[draw(_value(a)) for _ in range(count)]]
    return argv


def _snapshot(folder):
    return sorted(
        os.path.relpath(os.path.join(d, f), folder)
        for d, dirs, files in os.walk(folder)
        for f in dirs + files
    )


@pytest.fixture
def fresh_dir(tmp_path, monkeypatch):
    """``fresh()``: a new folder holding the inputs, made the working directory (one per
    generated example, so that no example sees another's outputs)."""
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.chdir(tmp_path)
    count = iter(range(10**6))

    def fresh():
        d = tmp_path / f"ex{next(count)}"
        d.mkdir()
        for name, content in INPUTS.items():
            p = d / name
            p.write_bytes(content) if isinstance(content, bytes) else p.write_text(content)
        os.chdir(d)
        return d

    return fresh


@settings(
    max_examples=80,
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(argv=command_lines())
def test_generated_command_lines_end_as_a_result_or_one_line(fresh_dir, capsys, argv):
    work = fresh_dir()
    out = work / "gen-out"
    argv = [
        str(out / "x.png") if a == "@OUT" and i and argv[i - 1] == "--plot" else a
        for i, a in enumerate(argv)
    ]
    argv = [str(out) if a == "@OUT" else a for a in argv]
    before = _snapshot(work)
    try:
        status = main(argv)
    except SystemExit as e:  # argparse: usage errors (2), --help (0)
        status = e.code
    err = capsys.readouterr().err
    assert "Traceback" not in err, (argv, err)
    assert status in ((0, 1, 2) if "--strict" in argv else (0, 2)), (argv, status, err)
    after = [p for p in _snapshot(work) if not p.startswith("gen-out")]
    assert after == before, (argv, sorted(set(after) ^ set(before)))
    if status == 2:
        lines = [x for x in err.splitlines() if x.strip()]
        bare = len(argv) == 1 and err.startswith("usage:")  # a bare command: its usage
        assert bare or (len(lines) == 1 and "error: " in lines[0]), (argv, err)
        assert not out.exists(), (argv, _snapshot(out))


def _cheap(doc) -> bool:
    """A generated scenario that, if valid, runs in milliseconds (no long simulation)."""
    d, h = doc.get("duration"), doc.get("h", 1e-4)
    if isinstance(d, bool) or isinstance(h, bool):
        return True
    if not (isinstance(d, (int, float)) and isinstance(h, (int, float))):
        return True
    try:
        steps = d / h if h > 0 else 0.0
    except (OverflowError, ZeroDivisionError):
        return True
    return not 5e5 < steps <= 2**31  # longer runs than the engine counts are refused at once


SCENARIO_RAW = tomllib.loads(TINY)
SWEEP_RAW = tomllib.loads(SWEEP)


@settings(
    max_examples=60,
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
# the cases of issue 16, always among the examples
@example(command="run", scenario_edits=[("set", ("seed",), 2**64)], sweep_edits=[])
@example(command="run", scenario_edits=[("set", ("sensors", "delay"), 2**31)], sweep_edits=[])
@example(command="run", scenario_edits=[("set", ("h",), 1e-300)], sweep_edits=[])
@example(command="run", scenario_edits=[("set", ("log_every",), True)], sweep_edits=[])
@example(command="export", scenario_edits=[("set", ("duration",), 10**400)], sweep_edits=[])
@example(command="sweep", scenario_edits=[("set", ("seed",), 2**64)], sweep_edits=[])
@given(
    command=st.sampled_from(["run", "export", "sweep"]),
    scenario_edits=st.lists(edits(SCENARIO_RAW), max_size=2),
    sweep_edits=st.lists(edits(SWEEP_RAW), max_size=2),
)
def test_generated_files_through_run_export_sweep(
    fresh_dir, capsys, command, scenario_edits, sweep_edits
):
    doc = edited(SCENARIO_RAW, scenario_edits)
    assume(_cheap(doc))
    work = fresh_dir()
    (work / "gen.toml").write_text(dumps(doc))
    sweep = edited(SWEEP_RAW, sweep_edits)
    if isinstance(sweep.get("scenario"), str):
        sweep["scenario"] = "gen.toml"
    runs = sweep.get("runs")
    assume(not isinstance(runs, int) or isinstance(runs, bool) or runs <= 2)
    grids = [v.get("grid") for v in sweep.get("vary", []) if isinstance(v, dict)]
    assume(all(not isinstance(g, list) or len(g) <= 2 for g in grids))
    (work / "gen-sweep.toml").write_text(dumps(sweep))
    out = work / "gen-out"
    argv = {
        "run": ["run", "gen.toml", "--out", str(out)],
        "export": ["export", "c", "gen.toml", "--out", str(out)],
        "sweep": ["sweep", "gen-sweep.toml", "--out", str(out), "--quiet", "--workers", "1"],
    }[command]
    before = _snapshot(work)
    status = main(argv)
    err = capsys.readouterr().err
    assert "Traceback" not in err, (argv, err)
    assert status in (0, 2), (argv, status, err)
    assert [p for p in _snapshot(work) if not p.startswith("gen-out")] == before
    if status == 2:
        lines = [x for x in err.splitlines() if x.strip()]
        assert len(lines) == 1 and lines[0].startswith(f"flexjoint {command}: error: "), err
        assert not out.exists(), (argv, _snapshot(out))
