"""The design layer's vocabulary (flexjoint.design.specs): constants and the Q-spec parser."""

import pytest

import flexjoint.design as design
from flexjoint.design import discretization, dob, qfilter, specs
from flexjoint.design.specs import (
    C_METHODS,
    DOB_METHODS,
    KIM_ORDERS,
    METHODS,
    Q_FAMILIES,
    parse_q_spec,
)
from flexjoint.errors import ParameterError


def test_one_owner_for_every_constant():
    from flexjoint.sim.controllers import dob as sim_dob

    assert KIM_ORDERS == ("1", "2-1", "3-1", "3-2")
    assert DOB_METHODS == METHODS + ("exact",) and set(C_METHODS) == set(METHODS)
    assert "foh" in DOB_METHODS
    for mod in (design, qfilter):
        assert mod.KIM_ORDERS is KIM_ORDERS
    assert (
        design.METHODS is METHODS
        and design.C_METHODS is C_METHODS
        and design.DOB_METHODS is DOB_METHODS
    )
    assert discretization.METHODS is METHODS
    assert dob.C_METHODS is C_METHODS and dob.DOB_METHODS is DOB_METHODS
    assert sim_dob.ORDERS is KIM_ORDERS
    assert sim_dob.C_METHODS is C_METHODS and sim_dob.DOB_METHODS is DOB_METHODS
    assert qfilter.parse_q_spec is design.parse_q_spec is parse_q_spec


@pytest.mark.parametrize(
    "text,expected",
    [
        ("Q20", ("binomial", (2, 0))),
        ("q31", ("binomial", (3, 1))),
        ("binomial:3,1", ("binomial", (3, 1))),
        ("Binomial: 5, 3", ("binomial", (5, 3))),
        ("butterworth:4", ("butterworth", (4,))),
        ("butter:2", ("butterworth", (2,))),
        (" kim:3-2 ", ("kim", ("3-2",))),
        ("KIM: 1", ("kim", ("1",))),
    ],
)
def test_parse_q_spec(text, expected):
    assert parse_q_spec(text) == expected
    family, params = expected
    assert family in Q_FAMILIES and all(
        type(p) is (str if family == "kim" else int) for p in params
    )


@pytest.mark.parametrize(
    "text,needle",
    [
        ("binomial:3", "q: got 'binomial:3', expected 'binomial:M,N' with integers M > N >= 0"),
        ("binomial:a,b", "expected 'binomial:M,N' with integers"),
        (
            "butterworth:x",
            "q: got 'butterworth:x', expected 'butterworth:N' with an integer N >= 1",
        ),
        ("butterworth:-2", "expected 'butterworth:N' with an integer N >= 1"),
        (
            "foo:1",
            "q: got 'foo:1', expected 'binomial:M,N', 'butterworth:N', 'kim:1|2-1|3-1|3-2' or 'QMN'",
        ),
        ("Q2", "expected 'binomial:M,N'"),
        ("Q100", "expected 'binomial:M,N'"),
        ("kim", "expected"),
        ("", "q: got ''"),
        (
            "binomial:2,2",
            "m: got 2, expected an integer > n = 2",
        ),  # range: named as binomial_q names it
        ("binomial:-1,0", "m: got -1, expected an integer in 1..10"),
        ("butterworth:0", "order: got 0, expected an integer in 1..10"),
        ("kim:4-1", "order: got '4-1', expected one of '1', '2-1', '3-1', '3-2'"),
    ],
)
def test_parse_q_spec_errors(text, needle):
    with pytest.raises(ParameterError) as err:
        parse_q_spec(text)
    assert needle in str(err.value)
    with pytest.raises(ParameterError) as err2:  # q_from_spec says the same
        qfilter.q_from_spec(text, 0.1, 2.3, 0.01)
    assert str(err2.value) == str(err.value)


def test_parse_q_spec_families_and_name():
    classic = ("binomial", "butterworth")
    assert parse_q_spec("Q31", classic) == ("binomial", (3, 1))
    with pytest.raises(
        ParameterError,
        match=r"^dob\.q: got 'kim:3-1', expected 'binomial:M,N', "
        r"'butterworth:N' or 'QMN'$",
    ):
        parse_q_spec("kim:3-1", classic, name="dob.q")
    with pytest.raises(ParameterError, match="expected 'butterworth:N'$"):
        parse_q_spec("Q31", ("butterworth",))
    with pytest.raises(ParameterError, match="families"):
        parse_q_spec("Q31", ("chebyshev",))


@pytest.mark.parametrize(
    "text",
    [
        "Q20",
        "Q41",
        "binomial:5,3",
        "butterworth:1",
        "butterworth:6",
        "kim:1",
        "kim:2-1",
        "kim:3-1",
        "kim:3-2",
    ],
)
def test_a_spec_that_parses_builds_a_filter(text):
    qfilter.check_q(qfilter.q_from_spec(text, 0.05, 2.3, 0.01))


def test_specs_module_is_light():
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(specs))
    imported = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    imported |= {n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert not any(m.split(".")[0] in ("control", "scipy", "numpy") for m in imported), imported


def test_public_names_survive_the_module_split():
    """design.discretization, .realization and .dob own the functions; the package exports
    the same names as before the split, and they are the functions (a sub-module named
    like one of them would replace it in the package once imported)."""
    import importlib

    for mod in ("discretization", "realization", "dob", "document", "reprs"):
        importlib.import_module(f"flexjoint.design.{mod}")
    from flexjoint.design import dob, realization

    owners = {
        "discretize": discretization,
        "to_discrete_ss": realization,
        "to_sos": realization,
        "coeffs_dict": realization,
        "dob_filters": dob,
        "discretize_dob": dob,
        "discretize_inner_controller": dob,
    }
    for name, owner in owners.items():
        value = getattr(design, name)
        assert callable(value) and value is getattr(owner, name), name
        assert name in design.__all__
    assert not hasattr(dob, "to_discrete_ss") and not hasattr(dob, "coeffs_dict")
