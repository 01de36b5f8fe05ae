"""The check helpers of flexjoint.errors: a number is a number (Python or numpy, int or
float), never a string nor a bool; integers beyond the float range and deeply nested lists
are refused with one line, not an OverflowError or RecursionError."""

import numpy as np
import pytest

from flexjoint.errors import (
    ParameterError,
    as_numbers,
    check_finite,
    check_int,
    check_nonnegative,
    check_positive,
    check_vector,
    is_finite_number,
    is_number,
    parse_coefficients,
)

NOT_NUMBERS = ["5", "nan", b"1", True, False, np.bool_(True), None, [1.0], {"a": 1}, 1j]
NUMBERS = [5, 5.0, np.float32(5.0), np.float64(5.0), np.int64(5), np.uint8(5)]


@pytest.mark.parametrize("bad", NOT_NUMBERS, ids=repr)
@pytest.mark.parametrize("check", [check_finite, check_positive, check_nonnegative])
def test_a_scalar_check_refuses_what_is_not_a_number(check, bad):
    with pytest.raises(ParameterError) as e:
        check("drive.B", bad, "kg m^2")
    msg = str(e.value)
    assert msg.startswith("drive.B: got ") and "[kg m^2]" in msg and "\n" not in msg, msg
    assert not is_number(bad)


@pytest.mark.parametrize("good", NUMBERS, ids=repr)
def test_python_and_numpy_numbers_are_numbers(good):
    for check in (check_finite, check_positive, check_nonnegative):
        x = check("x", good)
        assert x == 5.0 and type(x) is float
    assert is_number(good) and is_finite_number(good)


def test_an_integer_beyond_the_float_range_is_one_line():
    big = 10**400
    assert is_number(big) and not is_finite_number(big)
    with pytest.raises(ParameterError, match=r"^h: got 1000.*expected a positive number \[s\]$"):
        check_positive("h", big, "s")
    # a number too long to print (Python limits int -> str) is still one line
    with pytest.raises(ParameterError, match=r"^h: got <int too large to print>, expected"):
        check_positive("h", 10**5000, "s")


def test_check_int_takes_integers_only():
    assert check_int("seed", np.uint64(2**64 - 1), 0, 2**64 - 1) == 2**64 - 1
    assert check_int("log_every", 3, 1) == 3
    for bad in (True, 2.0, "2", None, np.float64(2.0), 0, 2**64):
        with pytest.raises(ParameterError, match=r"^seed: got .*, expected an integer in \[1, "):
            check_int("seed", bad, 1, 2**64 - 1)


@pytest.mark.parametrize(
    "bad",
    [["0.1", 0.2], [True, 0.2], (0.1, None), np.array(["1", "2"]), np.array([True, False]), "0.1"],
    ids=repr,
)
def test_a_vector_of_strings_or_bools_is_refused(bad):
    with pytest.raises(ParameterError, match=r"^q0: got .*, expected 2 numbers \[rad\]$"):
        check_vector("q0", bad, 2, "rad")


def test_vectors_of_numbers_and_numpy_arrays_are_accepted():
    assert check_vector("q0", [1, np.float32(0.5)], 2).tolist() == [1.0, 0.5]
    assert check_vector("q0", np.array([1, 2], dtype=np.int32), 2).tolist() == [1.0, 2.0]
    assert check_vector("q0", np.int64(3), 2).tolist() == [3.0, 3.0]


def test_a_deeply_nested_list_is_one_line():
    deep: list = [1.0]
    for _ in range(100_000):
        deep = [deep]
    with pytest.raises(ParameterError) as e:
        as_numbers("Kc", deep, "numbers")
    assert str(e.value).startswith("Kc: got ") and "\n" not in str(e.value)


def test_an_integer_beyond_the_float_range_is_not_a_gain():
    from flexjoint.sim import MotorPD

    with pytest.raises(ParameterError, match=r"^Kc: got 1000"):
        as_numbers("Kc", 10**400, "numbers")
    with pytest.raises(ParameterError, match=r"^motor_pd.Kc: got 1000"):
        MotorPD(Kc=10**400)
    with pytest.raises(ParameterError, match=r"^motor_pd.Kd: got \[1000"):
        MotorPD(Kd=[10**400])


# ---- coefficients typed as text: the command line's words and the app's fields ----------


@pytest.mark.parametrize(
    "text, expected",
    [
        ("1 0 -5.57", [1.0, 0.0, -5.57]),
        ("2.3, 0.01 0", [2.3, 0.01, 0.0]),
        (["1", "0", "-5.57"], [1.0, 0.0, -5.57]),
        (["1,0;", " -5.57 "], [1.0, 0.0, -5.57]),
    ],
)
def test_coefficients_are_read_from_words_or_one_text(text, expected):
    assert parse_coefficients("--den", text, "numbers") == expected


@pytest.mark.parametrize(
    "text, message",
    [
        (["1", "zero"], "--den: got 'zero', expected numbers, highest power first"),
        ("1 inf", "--den: got '1 inf', expected finite numbers"),
        (["1", "nan"], "--den: got 'nan', expected finite numbers"),
        ([" ", ","], "--den: got [' ', ','], expected at least one coefficient"),
        ("", "--den: got '', expected at least one coefficient"),
        ("1 1_000", "--den: got '1 1_000', expected numbers, highest power first"),
    ],
)
def test_bad_coefficients_are_one_line_naming_the_option(text, message):
    with pytest.raises(ParameterError) as e:
        parse_coefficients("--den", text, "numbers, highest power first")
    assert str(e.value) == message


def test_the_design_command_and_the_app_read_coefficients_alike():
    """design dob --num/--den and the app's Pn fields share the one parser."""
    from flexjoint.app.model import coefficients
    from flexjoint.design import cli

    assert coefficients("1, 0 -5.57", "Pn denominator") == (1.0, 0.0, -5.57)
    assert not hasattr(cli, "_floats")
    with pytest.raises(ParameterError, match=r"^Pn numerator: got '1 x', expected numbers"):
        coefficients("1 x", "Pn numerator")
