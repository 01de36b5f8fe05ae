"""Sweep files are checked before any run: an unknown map colour is an error at load time
(not a warning after every run), a number is a number (``runs = "5"`` is refused, not
coerced), and a file that is not UTF-8 or nests too deep is one line naming the file."""

import pytest

from flexjoint.scenarios import load
from flexjoint.sweep import SweepError, load_sweep, run_sweep
from flexjoint.sweep.study import check_maps, map_colors

SPEC = {
    "name": "maps",
    "scenario": "kim2014-testbed",
    "runs": 4,
    "vary": [
        {"field": "drive.B", "grid": [2.0, 2.3]},
        {"field": "friction.f_c", "grid": [10.0, 12.0]},
    ],
}


def _with_map(color):
    return load_sweep({**SPEC, "maps": [{"x": "drive.B", "y": "friction.f_c", "color": color}]})


def test_an_unknown_map_colour_is_refused_before_any_run(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(SweepError) as e:
        run_sweep(_with_map("dob.realised_stifness"), out, workers=1, progress=False)
    msg = str(e.value)
    assert msg.startswith("maps.0.color: got 'dob.realised_stifness', expected a metric or claim")
    assert "did you mean 'dob.realised_stiffness'?" in msg and "\n" not in msg, msg
    assert not out.exists()  # refused before the results folder was made


def test_the_colours_a_map_may_name():
    sc = load("kim2014-testbed")
    spec = _with_map("dob.realised_stiffness")
    allowed = map_colors(spec, sc)
    for ok in ("dob.realised_stiffness", "metric:dob.realised_stiffness", "dob-stiffness"):
        assert ok in allowed
        check_maps(_with_map(ok), sc)
    assert "claim:dob-stiffness" in allowed and "param:drive.B" in allowed
    assert "draw:friction.f_c" in allowed and "drive.K" not in allowed


def test_the_shipped_sweep_maps_are_valid():
    spec = load_sweep("kim2014-friction")
    check_maps(spec, load(spec.scenario_ref()))


@pytest.mark.parametrize(
    "key, value, field",
    [
        ("runs", "5", "runs"),
        ("runs", True, "runs"),
        ("seed", True, "seed"),
        ("seed", 1.0, "seed"),
        ("seed", 2**63, "seed"),
        ("title", 3, "title"),
    ],
)
def test_sweep_numbers_are_numbers(key, value, field):
    with pytest.raises(SweepError, match=rf"^sweep: {field}: got "):
        load_sweep({**SPEC, key: value})


def test_vary_and_maps_numbers_are_numbers():
    bad_vary = {"field": "drive.B", "dist": "uniform", "low": "0.1", "high": 0.3}
    with pytest.raises(SweepError, match=r"^sweep: vary.0"):
        load_sweep({**SPEC, "runs": 3, "vary": [bad_vary]})
    bad_map = {"x": "drive.B", "y": "friction.f_c", "color": "dob-stiffness", "bins": 4.0}
    with pytest.raises(SweepError, match=r"^sweep: maps.0.bins: got 4.0"):
        load_sweep({**SPEC, "maps": [bad_map]})
    # ints are fine where floats are
    ok = {"field": "drive.B", "dist": "uniform", "low": 0, "high": 1}
    assert load_sweep({**SPEC, "runs": 3, "vary": [ok]}).vary[0].high == 1.0


def test_a_sweep_file_not_utf8_or_too_deep_is_one_line(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_bytes(b'name = "b\xff"\nscenario = "kim2014-testbed"\n')
    with pytest.raises(SweepError, match=r"^bad.toml: \(encoding\): got 'byte 0xff at offset 9"):
        load_sweep(str(p))
    p.write_text('scenario = "kim2014-testbed"\nx = ' + "[" * 50_000 + "]" * 50_000 + "\n")
    with pytest.raises(SweepError, match=r"^bad.toml: \(nesting\): .*expected at most 32 levels"):
        load_sweep(str(p))
    p.write_text("scenario = = 1\n")
    with pytest.raises(SweepError, match=r"^bad.toml: \(syntax\): got 'invalid TOML"):
        load_sweep(str(p))


def test_numpy_scalars_are_numbers_in_a_sweep_table():
    import numpy as np

    vary = {"field": "drive.B", "dist": "uniform", "low": np.float64(0.1), "high": np.int64(1)}
    spec = load_sweep({**SPEC, "runs": np.int64(3), "seed": np.int32(5), "vary": [vary]})
    assert (spec.runs, spec.seed, spec.vary[0].high) == (3, 5, 1.0)
    assert type(spec.runs) is int
