"""Specs are data: every registered block kind has a scenario-table form, ``to_table()``,
that :func:`from_table` turns back into an equal description, also through TOML text
written by flexjoint's tomli-w writer (``flexjoint._io.toml_value``)."""

from __future__ import annotations

import dataclasses
import tomllib
from collections.abc import Callable
from pathlib import Path

import control
import numpy as np
import pytest

from flexjoint._io import toml_value
from flexjoint.design.qfilter import kim_inner_controller
from flexjoint.errors import ParameterError
from flexjoint.models.friction import Friction
from flexjoint.models.robots import InertiaLinks
from flexjoint.sim.blocks import (
    BLOCK_KINDS,
    CompiledController,
    MotorPD,
    PythonController,
    from_table,
    table_keys,
)
from flexjoint.sim.controllers import (
    CascadeInner,
    CascadeOuter,
    ClassicDOB,
    FrictionObserver,
    GravityCompPD,
    InertiaReshaping,
    LetienController,
    MotorDOB,
    MotorPID,
    StateFeedback,
)

PD = MotorPD(Kc=(40.0, 45.0), Kd=4.0, rate_hz=1000.0, track_velocity=True)
STICK = {"num": [0.095], "den": [1.0, 0.0, -5.57]}


def _compiled(tmp: Path) -> CompiledController:
    lib = tmp / "libctl.so"
    lib.write_bytes(b"not loaded: allow_native is False")
    return CompiledController(library=str(lib), prefix="ctl", reads=("tau_d",))


#: one description of each kind, with values away from the defaults where it can
EXAMPLES: dict[str, Callable[[Path], object]] = {
    "open_loop": lambda _: BLOCK_KINDS["open_loop"](rate_hz=2000.0),
    "motor_pd": lambda _: PD,
    "compiled": _compiled,
    "gravity_comp_pd": lambda _: GravityCompPD(Kc=(60.0, 61.0), Kd=6.0, rate_hz=1000.0),
    "inertia_reshaping": lambda _: InertiaReshaping(inner=PD, B_theta=0.575, B=2.3),
    "motor_dob": lambda _: MotorDOB(
        inner=InertiaReshaping(inner=PD, B_theta=0.575),
        Bn=(2.3, 2.4),
        Dn=0.01,
        order="3-1",
        tau=0.02,
        feedback="measured",
        method="zoh",
        passivity_epsilon=0.1,
    ),
    "classic_dob": lambda _: ClassicDOB(
        outer=MotorPD(Kc=70.0, Kd=10.0, rate_hz=100.0),
        Pn=STICK,
        Q="Q31",
        tau=0.2,
        method="tustin",
        output="theta",
    ),
    "cascade_outer": lambda _: CascadeOuter(
        Kq=(5.0, 6.0),
        Lambda=7.0,
        rate_hz=2000.0,
        diff_cutoff_hz=0.0,
        link_from_torque=False,
        setpoint=True,
        derivatives="difference",
    ),
    "cascade_inner": lambda _: CascadeInner(
        KP=900.0, KI=20.0, KD=(9.0, 8.0), KT=0.5, KS=0.002, outer_rate_hz=1000.0, J=0.5
    ),
    "state_feedback": lambda _: StateFeedback(KP=800.0, KT=0.7, extrapolate=False),
    "motor_pid": lambda _: MotorPID(
        KP=500.0, KI=3.0, KD=4.0, torque_feedforward=False, outer_rate_hz=1000.0
    ),
    "letien": lambda _: LetienController(
        number=5,
        inner_rate_hz=2000.0,
        outer_rate_hz=500.0,
        lugre_scale=0.5,
        lugre_scale_params=("f_c", "sigma1"),
        Kq="auto",
        Kq_margin=2.0,
        poles={"p": 40.0, "w1": 80.0, "xi1": 0.7, "w2": 120.0, "xi2": 0.8},
        checked=False,
    ),
}


def _through_toml(table: dict) -> dict:
    text = f"controller = {toml_value(table)}\n"
    return tomllib.loads(text)["controller"]


def test_every_kind_has_an_example():
    assert set(EXAMPLES) == set(BLOCK_KINDS), (
        "a block kind without a to_table round trip example here: "
        f"{sorted(set(BLOCK_KINDS) - set(EXAMPLES))}"
    )


@pytest.mark.parametrize("kind", sorted(BLOCK_KINDS))
def test_round_trip(kind, tmp_path):
    make = EXAMPLES.get(kind)
    assert make is not None, f"no to_table example for the kind {kind!r}"
    spec = make(tmp_path)
    table = spec.to_table()
    assert table["kind"] == kind
    # every table key holding a value is written
    me: object = spec
    filled = {k for k in table_keys(type(spec)) if getattr(me, k) is not None}
    assert filled <= set(table)
    assert from_table(table) == spec
    assert from_table(_through_toml(table)) == spec
    # and the table of the rebuilt description is the same table
    assert from_table(table).to_table() == table


def test_tables_are_plain_data():
    spec = MotorDOB(
        inner=MotorPD(Kc=np.array([50.0, 51.0]), Kd=np.float64(5.0), rate_hz=500.0),
        Bn=np.array([2.3, 2.3]),
    )
    table = spec.to_table()
    assert table["inner"]["Kc"] == [50.0, 51.0] and type(table["inner"]["Kd"]) is float
    assert table["Bn"] == [2.3, 2.3]
    assert "rate_hz" in table and table["rate_hz"] == 500.0  # inherited, written out
    again = from_table(_through_toml(table))
    assert again.inner.Kc == (50.0, 51.0)
    assert [c for c, _ in again.inner_controllers()] == [c for c, _ in spec.inner_controllers()]


def test_classic_dob_transfer_functions_become_tables():
    Pn = control.tf([0.095], [1.0, 0.0, -5.57])
    Q = control.tf([1.0], [0.04, 0.4, 1.0])
    spec = ClassicDOB(outer=MotorPD(Kc=70.0, Kd=10.0, rate_hz=100.0), Pn=Pn, Q=Q)
    table = spec.to_table()
    assert table["Pn"] == STICK
    assert table["Q"] == {"num": [1.0], "den": [0.04, 0.4, 1.0]}
    again = from_table(_through_toml(table))
    for mine, theirs in zip(spec.filters, again.filters):
        a, b = np.asarray(mine.num[0][0]), np.asarray(theirs.num[0][0])
        np.testing.assert_allclose(a, b, rtol=1e-12)
        np.testing.assert_allclose(mine.den[0][0], theirs.den[0][0], rtol=1e-12)


def test_a_q_table_takes_no_tau():
    with pytest.raises(ParameterError, match=r"^controller\.tau: got 0\.2, expected None unless"):
        from_table(
            {"kind": "classic_dob", "outer": PD.to_table(), "Pn": STICK, "Q": STICK, "tau": 0.2}
        )


@pytest.mark.parametrize(
    ("spec", "field"),
    [
        (lambda: GravityCompPD(model=InertiaLinks(J=(1.0,))), "gravity_comp_pd.model"),
        (
            lambda: MotorDOB(inner=PD, Bn=2.3, c=kim_inner_controller("3-2", 0.01, 2.3, 0.01)),
            "motor_dob.c",
        ),
        (lambda: CascadeInner(friction=FrictionObserver()), "cascade_inner.friction"),
        (
            lambda: LetienController(number=4, friction_model=Friction.letien(1)),
            "letien.friction_model",
        ),
        (
            lambda: InertiaReshaping(
                inner=MotorPID(KP=1.0, rate_hz=500.0, friction=FrictionObserver()), B_theta=1.0
            ),
            "motor_pid.friction",
        ),
    ],
)
def test_python_objects_have_no_table(spec, field):
    with pytest.raises(ParameterError, match=rf"^{field}: got .*, expected None for a scenario"):
        spec().to_table()


def test_a_python_controller_has_no_table():
    with pytest.raises(ParameterError, match="expected a description with a scenario-table kind"):
        PythonController(fn=lambda bus: None).to_table()


def test_the_native_opt_in_is_not_data(tmp_path):
    spec = dataclasses.replace(_compiled(tmp_path), name="mine")
    table = spec.to_table()
    assert "allow_native" not in table and "name" not in table and "rate_hz" not in table
    assert table["reads"] == ["tau_d"]
