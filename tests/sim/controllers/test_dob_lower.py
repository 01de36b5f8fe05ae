"""Specs lower themselves: MotorDOB and ClassicDOB give the plain numbers their native
block is built from (``lower``), each DOB's design runs once per set of inputs (a
content-keyed cache) and the description itself holds no designed state."""

from __future__ import annotations

import dataclasses

import control
import numpy as np

from flexjoint.design.realization import to_discrete_ss
from flexjoint.models import Drive, FlexibleJointRobot, InertiaLinks
from flexjoint.sim.blocks import MotorPD
from flexjoint.sim.controllers import ClassicDOB, MotorDOB
from flexjoint.sim.controllers import dob as dob_module

PD = MotorPD(Kc=50.0, Kd=5.0, rate_hz=500.0)
ROBOT2 = FlexibleJointRobot(InertiaLinks((1.0, 0.5)), Drive(B=2.3, K=2e4))


def test_motor_dob_holds_no_designed_state():
    names = {f.name for f in dataclasses.fields(MotorDOB)}
    assert not any(n.startswith("_") for n in names), names
    d = MotorDOB(inner=PD, Bn=2.3, Dn=0.01)
    assert not any(k.startswith("_") for k in vars(d)), vars(d)


def test_motor_dob_design_is_cached_by_its_inputs():
    dob_module._motor_dob_design.cache_clear()
    a = MotorDOB(inner=PD, Bn=2.7, Dn=0.02, order="3-1", tau=0.013)
    first = dob_module._motor_dob_design.cache_info()
    b = MotorDOB(
        inner=MotorPD(Kc=1.0, Kd=1.0, rate_hz=500.0), Bn=2.7, Dn=0.02, order="3-1", tau=0.013
    )
    assert a.lower(ROBOT2) == b.lower(ROBOT2)  # the inner block is not a design input
    info = dob_module._motor_dob_design.cache_info()
    assert (first.misses, info.misses) == (1, 1) and info.hits >= 2
    c = MotorDOB(inner=PD, Bn=2.7, Dn=0.02, order="3-1", tau=0.014)
    c.lower(ROBOT2)
    assert dob_module._motor_dob_design.cache_info().misses == 2
    # a c(s) given by value: keyed by its coefficients, not by the object
    s = control.tf("s")
    k1 = MotorDOB(inner=PD, Bn=2.7, c=(40.0 * s + 900.0) / (0.002 * s + 1.0))
    k2 = MotorDOB(inner=PD, Bn=2.7, c=(40.0 * s + 900.0) / (0.002 * s + 1.0))
    assert k1.lower(ROBOT2) == k2.lower(ROBOT2)
    assert dob_module._motor_dob_design.cache_info().misses == 3


def test_motor_dob_lowers_to_the_numbers_of_its_design():
    d = MotorDOB(inner=PD, Bn=[2.3, 1.1], Dn=0.01, passivity_epsilon=0.02, feedback="measured")
    low = d.lower(ROBOT2)
    assert low.Bn == (2.3, 1.1) and low.Dn == (0.01, 0.01) and low.eps == (0.02, 0.02)
    assert low.estimated is False
    design = d.inner_controllers()
    assert low.c1 == tuple(c for c, _ in design)
    for ss, (_, cz) in zip(low.C0, design):
        A, B, C, D = to_discrete_ss(cz)
        assert np.array_equal(np.asarray(ss.A).reshape(ss.order, ss.order), np.asarray(A))
        assert np.array_equal(ss.B, np.asarray(B).ravel())
        assert np.array_equal(ss.C, np.asarray(C).ravel())
        assert ss.D == float(np.asarray(D).ravel()[0])
    assert low.C0[0] != low.C0[1]  # one design per joint's Bn


def test_classic_dob_lowers_to_its_filters_for_every_joint():
    d = ClassicDOB(outer=PD, Pn=control.tf([1.0 / 2.3], [1.0, 0.0, 0.0]), Q="Q31", tau=0.02)
    low = d.lower(ROBOT2)
    pq, qz = d.filters
    assert len(low.pnq) == len(low.q) == 2 and low.link is True
    A, B, C, D = to_discrete_ss(qz)
    assert np.array_equal(low.q[0].B, np.asarray(B).ravel()) and low.q[1] == low.q[0]
    assert low.pnq[0].order == len(to_discrete_ss(pq)[1])


def test_classic_dob_holds_no_designed_state_and_designs_once():
    names = {f.name for f in dataclasses.fields(ClassicDOB)}
    assert not any(n.startswith("_") for n in names), names
    pn = {"num": [0.095], "den": [1.0, 0.0, -5.57]}
    dob_module._classic_dob_design.cache_clear()
    a = ClassicDOB(outer=PD, Pn=pn, Q="Q31", tau=0.02)
    assert not any(k.startswith("_") for k in vars(a)), vars(a)
    # the same inputs again, written as a transfer function and around another outer block
    b = ClassicDOB(
        outer=MotorPD(Kc=1.0, Kd=1.0, rate_hz=500.0),
        Pn=control.tf([0.095], [1.0, 0.0, -5.57]),
        Q="Q31",
        tau=0.02,
    )
    assert a.lower(ROBOT2) == b.lower(ROBOT2)
    info = dob_module._classic_dob_design.cache_info()
    assert info.misses == 2  # a table and a transfer function are two keys...
    ClassicDOB(outer=PD, Pn=dict(pn), Q="Q31", tau=0.02).lower(ROBOT2)
    assert dob_module._classic_dob_design.cache_info().misses == 2  # ...an equal table hits
    c = ClassicDOB(outer=PD, Pn=pn, Q="Q31", tau=0.03)
    assert dob_module._classic_dob_design.cache_info().misses == 3
    assert c.lower(ROBOT2) != a.lower(ROBOT2)
