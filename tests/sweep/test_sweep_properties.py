"""Property: whatever a sweep file holds, ``load_sweep`` returns a SweepSpec or raises one
SweepError line naming the file (``<file>: <field>: got ..., expected ...``), and a
loaded sweep's scenario checks (fields, maps) end the same way before any run.

Generated inputs (Hypothesis, derandomized, bounded): edits of a valid sweep file (edge
values, any scalar or TOML value, keys added or removed) and raw byte edits."""

import os
import tomllib

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fj_toml import dumps, edited, edits
from flexjoint.sweep import SweepError, SweepSpec, load_sweep
from flexjoint.sweep.study import _prepare

SWEEP = """name = "prop-sweep"
title = "generated"
scenario = "kim2014-testbed"
runs = 4
seed = 7
[overrides]
"friction.f_v" = 0.0
[[vary]]
field = "variants.dob.controllers.0.tau"
grid = [0.005, 0.01]
[[vary]]
field = "friction.f_c"
also = ["friction.f_s"]
dist = "uniform"
low = -0.5
high = 1.0
mode = "relative"
[[vary]]
field = "drive.B"
dist = "normal"
mean = 2.3
std = 0.1
low = 2.0
[[maps]]
x = "draw:friction.f_c"
y = "variants.dob.controllers.0.tau"
color = "dob.realised_stiffness"
bins = 4
"""
RAW = tomllib.loads(SWEEP)
SETTINGS = settings(
    max_examples=150,
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


def _check(path, prepare=False):
    try:
        spec = load_sweep(str(path))
        assert isinstance(spec, SweepSpec)
        if prepare:  # the scenario checks of run_sweep, before any run
            _prepare(spec, None, None, spec.runs)
    except SweepError as e:
        msg = str(e)
        assert "\n" not in msg and len(msg) < 2000, msg
        if not prepare:
            assert msg.startswith(f"{os.path.basename(path)}: ") or msg.startswith("sweep: "), msg


def test_the_base_sweep_loads(tmp_path):
    p = tmp_path / "base.toml"
    p.write_text(dumps(RAW))
    spec = load_sweep(str(p))
    assert spec.runs == 4 and len(spec.vary) == 3
    _prepare(spec, None, None, spec.runs)


@SETTINGS
@given(edit_list=st.lists(edits(RAW), min_size=1, max_size=3))
def test_generated_sweeps_load_or_are_one_line(tmp_path, edit_list):
    p = tmp_path / "gen.toml"
    p.write_text(dumps(edited(RAW, edit_list)))
    _check(p, prepare=True)


@SETTINGS
@given(
    cut=st.integers(min_value=0, max_value=len(SWEEP)),
    junk=st.binary(max_size=6),
    drop=st.integers(min_value=0, max_value=3),
)
def test_raw_sweep_edits_load_or_are_one_line(tmp_path, cut, junk, drop):
    data = SWEEP.encode()
    p = tmp_path / "raw.toml"
    p.write_bytes(data[:cut] + junk + data[cut + drop :])
    _check(p)
