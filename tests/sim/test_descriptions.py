"""The block descriptions own their parameters: a scenario table and the Python call
accept and reject exactly the same values, with the same expectation in the message;
the shared constants, the rate rule and the Q-time-constant bound have one owner."""

from __future__ import annotations

import copy
import dataclasses
import math
import re
import typing
from pathlib import Path

import control
import pytest

from flexjoint.errors import ParameterError
from flexjoint.models import Drive, FlexibleJointRobot, InertiaLinks
from flexjoint.scenarios import ScenarioError
from flexjoint.scenarios.loader import _validate
from flexjoint.sim import simulate
from flexjoint.sim.blocks import BLOCK_KINDS, OBJECT, MotorPD, from_table, period_steps, table_keys
from flexjoint.sim.controllers import ClassicDOB, MotorDOB

PD = {"kind": "motor_pd", "Kc": 50.0, "Kd": 5.0, "rate_hz": 500.0}


_PD1_C = r"""
#include <stddef.h>
typedef struct { double e; } pd1_state_t;
size_t pd1_sim_state_size(void) { return sizeof(pd1_state_t); }
int pd1_sim_n(void) { return 1; }
double pd1_sim_period(void) { return 0.002; }
void pd1_sim_init(void *s) { ((pd1_state_t *)s)->e = 0.0; }
void pd1_sim_reset(void *s, const double *bus) { (void)bus; ((pd1_state_t *)s)->e = 0.0; }
void pd1_sim_step(void *s, const double *bus, double *u) {
    ((pd1_state_t *)s)->e = bus[1] - bus[7];
    u[0] = -50.0 * ((pd1_state_t *)s)->e - 5.0 * bus[2];
}
"""


def _compiled_pd() -> str:
    """A one-joint motor PD behind the P_sim_* interface (CompiledController's), built
    once for these tests."""
    import atexit
    import shutil
    import subprocess
    import tempfile

    d = tempfile.mkdtemp(prefix="fj-compiled-")
    atexit.register(shutil.rmtree, d, ignore_errors=True)
    Path(d, "pd1.c").write_text(_PD1_C)
    so = str(Path(d, "libpd1.so"))
    subprocess.run(
        ["gcc", "-std=c99", "-fPIC", "-shared", str(Path(d, "pd1.c")), "-o", so], check=True
    )
    return so


#: a valid table of every kind (1-joint inertia robot, h = 1e-4 s)
VALID = {
    "motor_pd": dict(PD),
    "open_loop": {"kind": "open_loop", "rate_hz": 1000.0},
    "gravity_comp_pd": {"kind": "gravity_comp_pd", "Kc": 50.0, "Kd": 5.0},
    "inertia_reshaping": {"kind": "inertia_reshaping", "inner": dict(PD), "B_theta": 0.5},
    "motor_dob": {"kind": "motor_dob", "inner": dict(PD), "Bn": 2.3, "tau": 0.01},
    "classic_dob": {
        "kind": "classic_dob",
        "outer": dict(PD, rate_hz=100.0),
        "Q": "Q31",
        "tau": 0.2,
        "Pn": {"num": [0.095], "den": [1.0, 0.0, -5.57]},
    },
    "cascade_outer": {"kind": "cascade_outer", "rate_hz": 1000.0},
    "cascade_inner": {"kind": "cascade_inner", "rate_hz": 2000.0, "KI": 10.0},
    "state_feedback": {"kind": "state_feedback", "rate_hz": 2000.0},
    "motor_pid": {"kind": "motor_pid", "rate_hz": 2000.0},
    "letien": {"kind": "letien", "number": 4, "inner_rate_hz": 2000.0, "checked": False},
    "compiled": {"kind": "compiled", "library": _compiled_pd(), "prefix": "pd1"},
}


def _bad_values(cls, key):
    """Values that a field of this type must refuse (and one odd type for every field)."""
    hints = typing.get_type_hints(cls)
    tp = hints[key]
    if tp is bool:
        return ["yes", 1]
    if typing.get_origin(tp) is typing.Literal or any(
        typing.get_origin(a) is typing.Literal for a in typing.get_args(tp)
    ):
        return ["nonsense", 3]
    if key in getattr(cls, "nested_fields", ()):
        return ["a block", 5.0]
    if key in ("Q",):
        return ["Q99x", 0.5]
    if key in ("Pn",):
        return [{"num": [1.0]}, "1/s"]
    if key == "lugre_scale_params":
        return [["mu"], "f_c"]
    if key == "poles":
        return [{"p": 1.0}, 3.0]
    if key in ("library", "prefix"):
        return ["/no/such/library.so" if key == "library" else "not an id", 3.0]
    if key == "reads":
        return [["torque"], "tau_d"]
    return [-1.0, "abc", True, math.nan]


CASES = [
    (kind, key, bad)
    for kind, cls in sorted(BLOCK_KINDS.items())
    for key in table_keys(cls)
    for bad in _bad_values(cls, key)
]


def _scenario(table):
    return {
        "name": "eq",
        "title": "t",
        "duration": 0.5,
        "h": 1e-4,
        "robot": {"kind": "inertia", "J": [1.0]},
        "drive": {"B": 2.3, "K": 2e4},
        "variants": [{"name": "v", "controllers": [table]}],
    }


def _python(table):
    """The Python call with the same keywords (nested tables as descriptions)."""
    cls = BLOCK_KINDS[table["kind"]]
    kw = {k: v for k, v in table.items() if k != "kind"}
    for k in getattr(cls, "nested_fields", ()):
        if isinstance(kw.get(k), dict):
            kw[k] = from_table(kw[k])
    kw = {k: tuple(v) if isinstance(v, list) else v for k, v in kw.items()}
    return cls(**kw)


def _robot():
    return FlexibleJointRobot(InertiaLinks((1.0,)), Drive(B=2.3, K=2e4))


@pytest.mark.parametrize("kind", sorted(VALID))
def test_valid_tables_load_and_match_python(kind):
    sc = _validate(_scenario(copy.deepcopy(VALID[kind])), "eq.toml", ".")
    from flexjoint.scenarios import build

    spec = build.controller_specs(sc, sc.model.variants[0])[0]
    assert spec == _python(copy.deepcopy(VALID[kind]))


def test_every_registered_kind_has_a_valid_case():
    assert set(VALID) == set(BLOCK_KINDS)


@pytest.mark.parametrize("kind,key,bad", CASES, ids=[f"{k}.{f}={b!r}" for k, f, b in CASES])
def test_same_inputs_same_errors(kind, key, bad):
    table = copy.deepcopy(VALID[kind])
    table[key] = bad
    py_err = toml_err = None
    try:
        spec = _python(copy.deepcopy(table))
        if kind == "letien":  # a factory: its blocks are designed for the robot
            spec.blocks(_robot())
    except ParameterError as e:
        py_err = e
    try:
        _validate(_scenario(copy.deepcopy(table)), "eq.toml", ".")
    except ScenarioError as e:
        toml_err = e
    if py_err is None:
        # accepted by Python: the scenario accepts it too, or refuses it only for the
        # robot it runs on (per-joint sizes, the physics step) -- never for its type
        assert toml_err is None or not toml_err.field.startswith(
            f"variants.0.controllers.0.{key}"
        ), toml_err
        return
    assert toml_err is not None, f"Python refused {py_err}, the scenario accepted it"
    leaf = py_err.name.split(".", 1)[1] if "." in py_err.name else py_err.name
    assert toml_err.field == f"variants.0.controllers.0.{leaf}", (toml_err, py_err)
    assert toml_err.detail.endswith(f"expected {py_err.expected}"), (toml_err, py_err)


def test_most_bad_values_are_refused_at_construction():
    refused = 0
    for kind, key, bad in CASES:
        table = dict(VALID[kind], **{key: bad})
        try:
            _python(copy.deepcopy(table))
        except ParameterError:
            refused += 1
    assert refused >= 0.9 * len(CASES), (refused, len(CASES))


def test_unknown_key_names_the_keys_of_the_description():
    with pytest.raises(ScenarioError) as e:
        _validate(_scenario(dict(PD, Ki=1.0)), "eq.toml", ".")
    assert e.value.field == "variants.0.controllers.0.Ki"
    assert "Kc, Kd, rate_hz, track_velocity" in e.value.detail


def test_tau_above_the_period_is_the_python_apis_rule_too():
    """Was checked only for TOML: MotorDOB(tau=0.001) at 500 Hz then diverged."""
    with pytest.raises(ParameterError, match=r"motor_dob\.tau: .*sampling period 0\.002 s"):
        MotorDOB(inner=MotorPD(rate_hz=500.0), Bn=2.3, tau=0.001)
    with pytest.raises(ParameterError, match=r"classic_dob\.tau: .*sampling period 0\.01 s"):
        ClassicDOB(
            outer=MotorPD(rate_hz=100.0),
            Q="Q31",
            tau=0.005,
            Pn=control.tf([0.095], [1.0, 0.0, -5.57]),
        )


def test_constants_have_one_owner():
    from flexjoint import design
    from flexjoint.scenarios import metrics, schema
    from flexjoint.sim.controllers import dob

    hints = typing.get_type_hints(MotorDOB)
    assert typing.get_args(hints["order"]) == tuple(design.KIM_ORDERS)
    assert typing.get_args(hints["method"]) == tuple(design.C_METHODS)
    assert typing.get_args(typing.get_type_hints(ClassicDOB)["method"]) == tuple(design.DOB_METHODS)
    assert dob.ORDERS is design.KIM_ORDERS or tuple(dob.ORDERS) == tuple(design.KIM_ORDERS)
    assert typing.get_args(schema.MetricKind) == metrics.KINDS
    # the old schema left out "foh" for the motor DOB
    assert "foh" in design.C_METHODS
    sc = _validate(_scenario(dict(VALID["motor_dob"], method="foh")), "eq.toml", ".")
    assert sc.model.variants[0].controllers[0]["method"] == "foh"


def test_q_spec_syntax_is_the_design_layers():
    from flexjoint.design import q_from_spec

    for spec in ("Q20", "binomial:3,1", "butterworth:2"):
        table = dict(VALID["classic_dob"], Q=spec)
        _validate(_scenario(table), "eq.toml", ".")
    with pytest.raises(ParameterError) as design_err:
        q_from_spec("binomial:x", 0.2)
    with pytest.raises(ScenarioError) as toml_err:
        _validate(_scenario(dict(VALID["classic_dob"], Q="binomial:x")), "eq.toml", ".")
    assert toml_err.value.field == "variants.0.controllers.0.Q"
    assert toml_err.value.detail.endswith(design_err.value.expected)


def test_one_rate_rule_for_simulate_and_scenarios():
    with pytest.raises(ParameterError) as py:
        simulate(_robot(), MotorPD(rate_hz=300.0), 0.1, h=1e-4)
    with pytest.raises(ScenarioError) as toml:
        _validate(_scenario(dict(PD, rate_hz=300.0)), "eq.toml", ".")
    with pytest.raises(ParameterError) as rule:
        period_steps(300.0, 1e-4, "x")
    assert py.value.expected == rule.value.expected
    assert toml.value.field == "variants.0.controllers.0.rate_hz"
    assert toml.value.detail.endswith(rule.value.expected)


def test_object_fields_have_no_table_key():
    for cls in BLOCK_KINDS.values():
        for f in dataclasses.fields(cls):
            if f.metadata.get("table") is False:
                assert f.name not in table_keys(cls)
    assert OBJECT == {"table": False}


def test_scenarios_doc_lists_every_kind_with_its_keys():
    doc = (Path(__file__).parents[2] / "docs" / "scenarios.md").read_text()
    rows = {}
    for line in doc.splitlines():
        m = re.match(r"^\| `([a-z_]+)` \| (.*?) \| .* \|$", line)
        if m and m.group(1) in BLOCK_KINDS:
            rows[m.group(1)] = re.findall(r"(?:^|, )`([A-Za-z_]+)`", m.group(2))
    assert set(rows) == set(BLOCK_KINDS)
    for kind, keys in rows.items():
        assert keys == list(table_keys(BLOCK_KINDS[kind])), kind


def test_unknown_names_get_a_suggestion():
    with pytest.raises(ParameterError, match=r"did you mean 'motor_pd'\?"):
        from_table({"kind": "motor_pdd"})
    with pytest.raises(ParameterError, match=r"did you mean 'Kc'\?"):
        from_table({"kind": "motor_pd", "kc": 1.0})
    with pytest.raises(ParameterError, match=r"did you mean 'tustin'\?"):
        MotorDOB(inner=MotorPD(), Bn=2.3, method="tustn")
    with pytest.raises(ParameterError) as e:
        MotorDOB(inner=MotorPD(), Bn=2.3, method="xyz")
    assert "did you mean" not in str(e.value)


def test_simulate_misuse_is_a_parameter_error():
    for bad in (None, "motor_pd", 3.0, [MotorPD(), "x"]):
        with pytest.raises(ParameterError, match="controllers"):
            simulate(_robot(), bad, 0.1)
