"""Every array argument of the native binding is checked: a wrong length is a ValueError
naming the function, the argument and the expected length (never an out-of-bounds read in
a Release build)."""

import numpy as np
import pytest

from flexjoint import _core

N = 2
ONE = np.ones(N)
BAD = np.ones(3)  # a wrong length for every per-joint argument below


def arm():
    return _core.make_planar2(1, 1, 0.5, 0.5, 0.25, 0.25, 0.02, 0.02, 9.81)


def sim():
    d = _core.DriveParams()
    return _core.Simulator(
        arm(),
        [d] * N,
        [_core.FrictionParams()] * N,
        [_core.SensorParams()] * N,
        1e-4,
        _core.Integrator.rk4,
        1,
        1e6,
        0,
        0,
    )


def ss(order=1):
    return _core.DiscreteSS(np.eye(order) * 0.5, np.ones(order), np.ones(order), 0.0)


def lugre():
    p = _core.FrictionParams()
    p.kind, p.f_c, p.sigma0 = _core.FrictionKind.lugre, 1.0, 1e3
    return p


def table(ts, ys):
    t = _core.SignalTerm()
    t.kind, t.ts, t.ys = _core.TermKind.table, ts, ys
    return t


PER_JOINT = "3 values, expected 2 \\(one per joint\\)"
CASES = {
    # link models
    "forward_dynamics q": (
        lambda: arm().forward_dynamics(BAD, ONE, ONE),
        "forward_dynamics: q has " + PER_JOINT,
    ),
    "forward_dynamics dq": (
        lambda: arm().forward_dynamics(ONE, BAD, ONE),
        "forward_dynamics: dq has " + PER_JOINT,
    ),
    "forward_dynamics tau": (
        lambda: arm().forward_dynamics(ONE, ONE, BAD),
        "forward_dynamics: tau has " + PER_JOINT,
    ),
    "inverse_dynamics ddq": (
        lambda: arm().inverse_dynamics(ONE, ONE, BAD),
        "inverse_dynamics: ddq has " + PER_JOINT,
    ),
    "inverse_dynamics q": (
        lambda: arm().inverse_dynamics(BAD, ONE, ONE),
        "inverse_dynamics: q has " + PER_JOINT,
    ),
    "computed_torque v": (
        lambda: arm().computed_torque(ONE, ONE, BAD, ONE),
        "computed_torque: v has " + PER_JOINT,
    ),
    "computed_torque a": (
        lambda: arm().computed_torque(ONE, ONE, ONE, BAD),
        "computed_torque: a has " + PER_JOINT,
    ),
    "computed_torque dq": (
        lambda: arm().computed_torque(ONE, BAD, ONE, ONE),
        "computed_torque: dq has " + PER_JOINT,
    ),
    "gravity": (lambda: arm().gravity(BAD), "gravity: q has " + PER_JOINT),
    "mass_matrix": (lambda: arm().mass_matrix(BAD), "mass_matrix: q has " + PER_JOINT),
    "coriolis_matrix": (
        lambda: arm().coriolis_matrix(ONE, BAD),
        "coriolis_matrix: dq has " + PER_JOINT,
    ),
    "potential_energy": (
        lambda: arm().potential_energy(BAD),
        "potential_energy: q has " + PER_JOINT,
    ),
    "time_forward_dynamics": (
        lambda: arm().time_forward_dynamics(ONE, ONE, BAD, 10),
        "time_forward_dynamics: tau has " + PER_JOINT,
    ),
    "time_forward_dynamics calls": (
        lambda: arm().time_forward_dynamics(ONE, ONE, ONE, 0),
        "calls is 0, expected >= 1",
    ),
    "make_urdf_link gravity": (
        lambda: _core.make_urdf_link("x.urdf", [], np.zeros(2)),
        r"make_urdf_link: gravity has 2 values, expected 3 \(x, y, z",
    ),
    "make_inertia_link empty": (
        lambda: _core.make_inertia_link(np.zeros(0)),
        "make_inertia_link: J has no values",
    ),
    # simulator
    "derivative x": (
        lambda: sim().derivative(np.zeros(7), ONE, ONE, ONE),
        r"derivative: x has 7 values, expected 10 \(5 per joint",
    ),
    "derivative tau_m": (
        lambda: sim().derivative(np.zeros(10), BAD, ONE, ONE),
        "derivative: tau_m has " + PER_JOINT,
    ),
    "derivative tau_ext_link": (
        lambda: sim().derivative(np.zeros(10), ONE, BAD, ONE),
        "derivative: tau_ext_link has " + PER_JOINT,
    ),
    "derivative tau_ext_motor": (
        lambda: sim().derivative(np.zeros(10), ONE, ONE, np.ones(1)),
        "derivative: tau_ext_motor has 1 value, expected 2",
    ),
    "energy": (lambda: sim().energy(np.zeros(9)), "energy: x has 9 values, expected 10"),
    "set_initial_state": (
        lambda: sim().set_initial_state(np.zeros(4)),
        "set_initial_state: x0 has 4 values, expected 10",
    ),
    "time_block_step theta": (
        lambda: _core.time_block_step(_core.MotorPD(ONE, ONE), BAD, ONE, 1),
        "time_block_step: theta has " + PER_JOINT,
    ),
    "time_block_step tau_s": (
        lambda: _core.time_block_step(_core.MotorPD(ONE, ONE), ONE, BAD, 1),
        "time_block_step: tau_s has " + PER_JOINT,
    ),
    # signals, filters, friction
    "signal table": (
        lambda: _core.Signal().add(table([0.0, 1.0, 2.0], [0.0, 1.0])),
        r"signal table: ys has 2 values, expected 3 \(one per time in ts\)",
    ),
    "signal table order": (
        lambda: _core.Signal().add(table([0.0, 2.0, 1.0], [0.0, 1.0, 2.0])),
        "ts must increase",
    ),
    "DiscreteSS B": (
        lambda: _core.DiscreteSS(np.eye(2), np.ones(3), np.ones(2), 0.0),
        r"filter: B has 3 values, expected 2 \(the order of A\)",
    ),
    "DiscreteSS C": (
        lambda: _core.DiscreteSS(np.eye(2), np.ones(2), np.ones(1), 0.0),
        "filter: C has 1 value, expected 2",
    ),
    "DiscreteSS A": (
        lambda: _core.DiscreteSS(np.ones((2, 3)), np.ones(2), np.ones(2), 0.0),
        "filter: A is 2 x 3, expected a square matrix",
    ),
    "friction_level": (
        lambda: _core.friction_level(lugre(), np.ones(3), np.ones(2)),
        r"friction_level: tau_s has 2 values, expected 3 \(one per value of v\)",
    ),
    "steady_friction": (
        lambda: _core.steady_friction(lugre(), np.ones(3), np.ones(4)),
        "steady_friction: tau_s has 4 values, expected 3",
    ),
    # blocks
    "MotorPD Kd": (lambda: _core.MotorPD(ONE, BAD), "motor_pd Kd has 3 values, expected 2"),
    "GravityCompPD K": (
        lambda: _core.GravityCompPD(ONE, ONE, BAD, arm()),
        "gravity_comp_pd.K has " + PER_JOINT,
    ),
    "GravityCompPD model": (
        lambda: _core.GravityCompPD(BAD, BAD, BAD, arm()),
        "gravity_comp_pd.model",
    ),
    "InertiaReshaping r": (
        lambda: _core.InertiaReshaping(_core.MotorPD(ONE, ONE), BAD),
        "wrapped block 'motor_pd' has 2 joints, expected 3",
    ),
    "MotorPID KI": (
        lambda: _core.MotorPID(ONE, BAD, ONE, True, 1, None),
        "motor pid KI has " + PER_JOINT,
    ),
    "MotorDOB Dn": (
        lambda: _core.MotorDOB(_core.MotorPD(ONE, ONE), ONE, BAD, [ss(), ss()], ONE, True, ONE),
        "motor_dob.Dn has " + PER_JOINT,
    ),
    "MotorDOB C0": (
        lambda: _core.MotorDOB(_core.MotorPD(ONE, ONE), ONE, ONE, [ss()], ONE, True, ONE),
        "one filter per joint",
    ),
    "ClassicDOB Q": (
        lambda: _core.ClassicDOB(_core.MotorPD(ONE, ONE), [ss(), ss()], [ss()], True),
        "one filter per joint",
    ),
    "FrictionObserver L": (
        lambda: _core.FrictionObserver(ONE, BAD),
        "friction observer L has " + PER_JOINT,
    ),
    "CascadeOuter Kq": (
        lambda: _core.CascadeOuter(arm(), ONE, BAD, ONE, 0.0, True, False),
        "cascade outer Kq has " + PER_JOINT,
    ),
    "CascadeOuter K": (
        lambda: _core.CascadeOuter(arm(), BAD, BAD, BAD, 0.0, True, False),
        "model has 2 joints, K has 3",
    ),
    "CascadeInner KS": (
        lambda: _core.CascadeInner(ONE, ONE, ONE, ONE, ONE, BAD, True, True, 1, True, None),
        "state feedback KS has " + PER_JOINT,
    ),
    "CascadeInner friction": (
        lambda: _core.CascadeInner(
            ONE, ONE, ONE, ONE, ONE, ONE, True, True, 1, True, _core.LuGreCompensator([lugre()])
        ),
        "friction compensation has 1 joints, expected 2",
    ),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_wrong_length_is_a_value_error(name):
    call, message = CASES[name]
    with pytest.raises(ValueError, match=message):
        call()


def test_right_lengths_still_work():
    a, s = arm(), sim()
    assert a.forward_dynamics(ONE, ONE, ONE).shape == (N,)
    assert a.computed_torque(ONE, ONE, ONE, ONE).shape == (N,)
    assert np.isfinite(a.potential_energy(ONE))
    assert s.derivative(np.zeros(10), ONE, ONE, ONE).shape == (10,)
    assert np.isfinite(s.energy(np.zeros(10)))


def test_controller_output_u_length():
    s = sim()
    s.add_block(_core.CallbackBlock(N, lambda bus: setattr(bus, "u", np.zeros(3))), 10)
    with pytest.raises(ValueError, match=r"controller output u has " + PER_JOINT):
        s.run(0.01)
