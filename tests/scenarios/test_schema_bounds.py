"""Scenario files: the schema bounds what the engine counts or allocates (seed, log_every,
sensors.delay, the run's size), numbers are numbers (a controller ``Kd = "5"`` too), and a
file that is not UTF-8 or nests 10^5 deep is one line naming the file, at load time."""

import pytest

from fj_toml import tiny_scenario
from flexjoint.scenarios import ScenarioError, load

BASE = tiny_scenario(name="bounds", title="bounds of a scenario", duration="0.1", metric=False)


def _load(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text) if isinstance(text, str) else p.write_bytes(text)
    return load(str(p)), str(p)


def _refused(tmp_path, text, field, expected=""):
    p = tmp_path / "s.toml"
    p.write_text(text) if isinstance(text, str) else p.write_bytes(text)
    with pytest.raises(ScenarioError) as e:
        load(str(p))
    msg = str(e.value)
    assert msg.startswith(f"{p}: {field}: "), msg
    assert expected in msg and "\n" not in msg, msg
    return msg


def sub(old, new):
    assert old in BASE, old
    return BASE.replace(old, new, 1)


def test_the_base_loads(tmp_path):
    sc, _ = _load(tmp_path, BASE)
    assert sc.n == 1 and sc.variants == ["pd"]


@pytest.mark.parametrize(
    "text, field, expected",
    [
        (sub("h = 1e-4", "h = 1e-4\nseed = 18446744073709551616"), "seed", "[0, 2^64)"),
        (sub("h = 1e-4", "h = 1e-4\nseed = -1"), "seed", "[0, 2^64)"),
        (sub("h = 1e-4", "h = 1e-4\nlog_every = 2147483648"), "log_every", "[1, 2147483647]"),
        (BASE + "[sensors]\ndelay = 2147483648\n", "sensors.delay", "[0, 2147483647]"),
        # 0.1 s at 500 Hz: 50 sensor samples
        (BASE + "[sensors]\ndelay = 51\n", "sensors.delay", "at most the run's 50 sensor"),
        (
            BASE.replace('name = "pd"\n', 'name = "pd"\nsensors = {delay = 60}\n'),
            "variants.0.sensors.delay",
            "at most the run's 50 sensor",
        ),
        (
            BASE.replace('name = "pd"\n', 'name = "pd"\nseed = 18446744073709551616\n'),
            "variants.0.seed",
            "[0, 2^64)",
        ),
        (sub("h = 1e-4", "h = 1e-300"), "h", f"at most {2**62} steps"),
        (sub("duration = 0.1", "duration = 1" + "0" * 400), "duration", "a positive number [s]"),
        (sub("Kd = 5.0", 'Kd = "5"'), "variants.0.controllers.0.Kd", "a number or one per"),
        (sub("Kc = 50.0", 'Kc = ["50"]'), "variants.0.controllers.0.Kc", "a number or one per"),
        (sub("rate_hz = 500.0", 'rate_hz = "500"'), "variants.0.controllers.0.rate_hz", ""),
        (sub("rate_hz = 500.0", "rate_hz = 1e-300"), "variants.0.controllers.0.rate_hz", ""),
        (sub("B = 2.3", 'B = "2.3"'), "drive.B", "a positive number"),
        (sub("J = [1.0]", "J = [1" + "0" * 400 + "]"), "robot.J", ""),
    ],
    ids=lambda x: x if isinstance(x, str) and len(x) < 30 else None,
)
def test_bounds_and_types(tmp_path, text, field, expected):
    _refused(tmp_path, text, field, expected)


def test_the_largest_seed_and_delay_within_the_run_load(tmp_path):
    text = sub("h = 1e-4", "h = 1e-4\nseed = 18446744073709551615") + "[sensors]\ndelay = 50\n"
    sc, _ = _load(tmp_path, text)
    assert sc.model.seed == 2**64 - 1 and sc.model.sensors.delay == 50


def test_a_file_nested_100000_deep_is_one_line(tmp_path):
    deep = "x = " + "[" * 100_000 + "]" * 100_000 + "\n"
    _refused(tmp_path, BASE + deep, "(nesting)", "at most 32 levels")
    # nested tables by dotted keys: parsed without recursion, refused before validation
    dotted = "[" + ".".join(["t"] * 5000) + "]\nx = 1\n"
    _refused(tmp_path, BASE + dotted, "(nesting)", "at most 32 levels")
    inline = "x = " + "{a = " * 2000 + "1" + "}" * 2000 + "\n"
    _refused(tmp_path, BASE + inline, "(nesting)", "at most 32 levels")


def test_bytes_that_are_not_utf8_name_the_file_and_the_offset(tmp_path):
    data = BASE.encode().replace(b"a scenario", b"a sc\xe9nario")
    msg = _refused(tmp_path, data, "(encoding)", "expected a UTF-8 text file")
    assert "byte 0xe9 at offset" in msg, msg


def test_an_integer_of_5000_digits_is_a_syntax_line(tmp_path):
    _refused(tmp_path, sub("duration = 0.1", "duration = 1" + "0" * 5000), "(syntax)", "valid TOML")


def test_overrides_take_numpy_numbers(tmp_path):
    import numpy as np

    sc, _ = _load(tmp_path, BASE)
    sc2 = sc.with_overrides(
        {"seed": np.uint64(2**64 - 1), "log_every": np.int32(2), "h": np.float32(1e-4)}
    )
    assert sc2.model.seed == 2**64 - 1 and sc2.model.log_every == 2
    with pytest.raises(
        ScenarioError, match=r": seed: got True, expected an integer in \[0, 2\^64\)$"
    ):
        sc.with_overrides({"seed": True})
