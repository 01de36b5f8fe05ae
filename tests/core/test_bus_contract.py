"""The bus contract of the native blocks: each declares what it reads and writes; adding a
block that needs a channel no block before it writes (or that writes what a block before
it reads) is a ValueError naming the block kind and the channels."""

import numpy as np
import pytest

from flexjoint import _core
from flexjoint.models import Drive, FlexibleJointRobot, InertiaLinks, Step
from flexjoint.sim import MotorPD, simulate
from flexjoint.sim.controllers.cascade import CascadeInner, CascadeOuter

ONE = np.ones(1)
SETPOINT = ["theta_d", "dtheta_d", "ddtheta_d", "tau_d", "dtau_d"]


def sim():
    d = _core.DriveParams()
    d.B, d.K = 0.6, 7743.0
    return _core.Simulator(
        _core.make_inertia_link(np.array([0.34])),
        [d],
        [_core.FrictionParams()],
        [_core.SensorParams()],
        1 / 12000,
        _core.Integrator.rk4,
        1,
        1e6,
        0,
        0,
    )


def inner(hold_ticks):
    return _core.CascadeInner(
        0.6 * ONE,
        8000 * ONE,
        0 * ONE,
        150 * ONE,
        1.5 * ONE,
        0.006 * ONE,
        True,
        True,
        hold_ticks,
        True,
        None,
    )


def outer():
    return _core.CascadeOuter(
        _core.make_inertia_link(np.array([0.34])), 7743 * ONE, 5 * ONE, 5 * ONE, 0.0, True, False
    )


def test_blocks_declare_their_channels():
    pd = _core.MotorPD(ONE, ONE)
    assert pd.reads == ["measurement", "reference"]
    assert pd.optional_reads == ["theta_d"]  # else q_d
    assert pd.writes == ["u"]
    assert outer().writes == SETPOINT
    assert inner(1).optional_reads == SETPOINT
    assert inner(3).reads == ["measurement", "reference"] + SETPOINT
    assert _core.OpenLoop(1).reads == []


def test_missing_channel_is_a_value_error_naming_block_and_channel():
    s = sim()
    with pytest.raises(
        ValueError,
        match=r"block 0 'cascade_inner' reads theta_d, dtheta_d, "
        r"ddtheta_d, tau_d, dtau_d .*no block before it",
    ):
        s.add_block(inner(3), 4)
    with pytest.raises(ValueError, match=r"block 0 'callback' reads tau_d"):
        s.add_block(_core.CallbackBlock(1, lambda bus: None, reads=["tau_d"]), 12)
    with pytest.raises(ValueError, match=r"bus channel 'tau'"):
        _core.CallbackBlock(1, lambda bus: None, reads=["tau"])
    s.add_block(outer(), 12)  # the outer block first: both are accepted
    s.add_block(inner(3), 4)
    s.add_block(_core.CallbackBlock(1, lambda bus: None, reads=["tau_d"]), 12)


def test_writer_after_its_reader_is_a_value_error():
    s = sim()
    s.add_block(inner(1), 4)
    with pytest.raises(
        ValueError,
        match=r"block 1 'cascade_outer' writes theta_d.*which block 0 "
        r"'cascade_inner' before it reads",
    ):
        s.add_block(outer(), 12)


def test_simulate_reports_the_order_error():
    robot = FlexibleJointRobot(InertiaLinks((0.34,)), Drive(0.6, 7743.0))
    with pytest.raises(ValueError, match="'cascade_outer' writes theta_d.*'cascade_inner'"):
        simulate(robot, [CascadeInner(KI=100.0), CascadeOuter()], 0.01, h=1 / 12000)
    with pytest.raises(ValueError, match="'cascade_inner' reads theta_d"):  # 3 kHz = 3 x outer
        simulate(robot, [CascadeInner(KI=100.0, outer_rate_hz=1000.0)], 0.01, h=1 / 12000)
    simulate(
        robot, [CascadeOuter(), CascadeInner(KI=100.0, outer_rate_hz=1000.0)], 0.01, h=1 / 12000
    )
    # a motor PD alone reads the reference (optional set-point): unchanged
    r = simulate(robot, MotorPD(Kc=50.0, Kd=5.0, rate_hz=500.0), 0.2, reference=Step(0.1))
    assert np.isfinite(r.theta).all()
