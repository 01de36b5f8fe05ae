"""Block options the shipped scenarios do not use, generated and compared with the native
block tick by tick (double, 1e-12): the four Kim & Chung orders with estimated and
measured feedback and the passivity term, gravity compensation of the inverted stick,
velocity tracking, classic DOBs of order 4-6 (the core's pairwise dot product) and in
second-order sections (realization "sos"), the
static friction models in the LuGre compensation, the friction observer without an outer
loop, set-point hold without extrapolation, and the difference derivatives of the outer
loop."""

from __future__ import annotations

import warnings

import control
import numpy as np
import pytest
from fj_export_helpers import Adapter, deviation, shared_object

from flexjoint.design import q_from_spec
from flexjoint.export.c import generate_c, write_files
from flexjoint.export.vectors import record
from flexjoint.models import Drive, FlexibleJointRobot, Friction, InertiaLinks, InvertedStick
from flexjoint.sim.blocks import MotorPD
from flexjoint.sim.controllers import (
    CascadeInner,
    CascadeOuter,
    ClassicDOB,
    FrictionObserver,
    GravityCompPD,
    InertiaReshaping,
    LuGreCompensation,
    MotorDOB,
    MotorPID,
    StateFeedback,
)
from flexjoint.sim.simulate import expand_controllers

TESTBED = FlexibleJointRobot(
    InertiaLinks((1.0,)),
    Drive(B=2.3, K=2e4, D=18.9),
    Friction.lugre(f_c=2.0, f_s=3.0, v_s=0.05, sigma0=5e3, sigma1=50.0, f_v=0.5),
)
STICK = FlexibleJointRobot(InvertedStick(1.0, 5.0), Drive(B=0.5, K=1000.0, D=5.0))
ONE_WHEEL = FlexibleJointRobot(InvertedStick(10.5, 58.5), Drive(B=0.01, K=1e5, D=44.0))
JOINT = dict(links=InertiaLinks((0.34,)), drives=Drive(B=0.63, K=7743.0, D=0.73))
COULOMB = FlexibleJointRobot(
    friction=Friction("coulomb", f_v=1.0, f_c=2.0, f_s=2.5, v_s=0.02), **JOINT
)
STRIBECK_TWO = FlexibleJointRobot(
    InertiaLinks((0.34, 0.2)),
    (Drive(B=0.63, K=7743.0, D=0.73), Drive(B=0.3, K=5000.0, D=0.5)),
    (Friction("stribeck", f_v=1.0, f_c=2.0, f_s=2.5, v_s=0.02), Friction("viscous", f_v=0.5)),
)
PD = MotorPD(Kc=50.0, Kd=5.0, rate_hz=500.0)
PN = control.tf([0.095], [1.0, 0.0, -5.57])
OUTER = CascadeOuter(Kq=5.0, Lambda=5.0, rate_hz=1000.0)
GAINS = dict(KP=3000.0, KI=100.0, KD=60.0, KT=1.0, KS=0.01)

warnings.filterwarnings("ignore", "An ill-conditioned matrix")  # balancing high-order Q
CASES = {
    **{
        f"motor_dob_{o}_{fb}_passivity": (
            MotorDOB(
                inner=PD, Bn=2.3, Dn=0.01, order=o, tau=0.02, feedback=fb, passivity_epsilon=1e-3
            ),
            TESTBED,
        )
        for o in ("1", "2-1", "3-1", "3-2")
        for fb in ("estimated", "measured")
    },
    "motor_dob_zoh_Dn0": (
        MotorDOB(inner=PD, Bn=2.3, Dn=0.0, order="3-1", tau=0.02, method="zoh"),
        TESTBED,
    ),
    "reshaping_velocity_tracking": (
        InertiaReshaping(
            inner=MotorPD(Kc=50.0, Kd=5.0, rate_hz=500.0, track_velocity=True), B_theta=0.575
        ),
        TESTBED,
    ),
    "gravity_pd_stick": (GravityCompPD(Kc=100.0, Kd=10.0, rate_hz=500.0), STICK),
    "motor_dob_gravity_pd_stick": (
        MotorDOB(
            inner=GravityCompPD(Kc=100.0, Kd=10.0, rate_hz=500.0),
            Bn=0.5,
            Dn=0.01,
            order="3-2",
            tau=0.01,
        ),
        STICK,
    ),
    **{
        f"classic_dob_{q.replace(':', '').replace(',', '')}": (
            ClassicDOB(
                outer=MotorPD(Kc=70.0, Kd=10.0, rate_hz=100.0),
                Pn=PN,
                Q=q_from_spec(q, 0.2),
                method="zoh",
                output="theta",
            ),
            ONE_WHEEL,
        )
        for q in ("binomial:4,1", "butterworth:5", "binomial:6,2")
    },
    **{
        f"classic_dob_{q.replace(':', '').replace(',', '')}_sos": (
            ClassicDOB(
                outer=MotorPD(Kc=70.0, Kd=10.0, rate_hz=100.0),
                Pn=PN,
                Q=q_from_spec(q, 0.2),
                method="zoh",
                output="theta",
                realization="sos",
            ),
            ONE_WHEEL,
        )
        for q in ("binomial:2,0", "butterworth:5", "binomial:6,2")
    },
    "classic_dob_tustin_link_sos": (
        ClassicDOB(
            outer=MotorPD(Kc=70.0, Kd=10.0, rate_hz=100.0),
            Pn=PN,
            Q="Q31",
            tau=0.2,
            method="tustin",
            realization="sos",
        ),
        ONE_WHEEL,
    ),
    "classic_dob_tustin_link": (
        ClassicDOB(
            outer=MotorPD(Kc=70.0, Kd=10.0, rate_hz=100.0), Pn=PN, Q="Q31", tau=0.2, method="tustin"
        ),
        ONE_WHEEL,
    ),
    "pid_lugre_coulomb": (
        MotorPID(KP=3000.0, KI=3000.0, KD=60.0, rate_hz=3000.0, friction=LuGreCompensation()),
        COULOMB,
    ),
    "pid_lugre_stribeck_viscous_2dof": (
        MotorPID(KP=3000.0, KI=3000.0, KD=60.0, rate_hz=3000.0, friction=LuGreCompensation()),
        STRIBECK_TWO,
    ),
    "state_feedback_observer_no_outer": (
        StateFeedback(
            KP=3000.0,
            KD=60.0,
            KT=1.0,
            KS=0.01,
            rate_hz=3000.0,
            friction=FrictionObserver(bandwidth_hz=20.0),
        ),
        COULOMB,
    ),
    "inner_hold_without_extrapolation": (
        [OUTER, CascadeInner(**GAINS, rate_hz=3000.0, outer_rate_hz=1000.0, extrapolate=False)],
        COULOMB,
    ),
    "inner_difference_derivatives": (
        [
            CascadeOuter(Kq=5.0, Lambda=5.0, rate_hz=1000.0, derivatives="difference"),
            CascadeInner(**GAINS, rate_hz=3000.0, outer_rate_hz=1000.0),
        ],
        COULOMB,
    ),
    "pid_no_feedforward_same_rate": (
        [OUTER, MotorPID(KP=3000.0, KI=100.0, KD=60.0, rate_hz=1000.0, torque_feedforward=False)],
        COULOMB,
    ),
    "pid_setpoint_outer": (
        [
            CascadeOuter(Kq=5.0, Lambda=5.0, rate_hz=1000.0, setpoint=True),
            MotorPID(KP=3000.0, KI=100.0, KD=60.0, rate_hz=3000.0, outer_rate_hz=1000.0),
        ],
        COULOMB,
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_generated_block_equals_the_native_one(tmp_path, case):
    controller, robot = CASES[case]
    blocks = expand_controllers(controller, robot)
    rec = record(blocks, len(blocks) - 1, robot, ticks=300)
    assert np.max(np.abs(rec.u)) > 0.1
    gen = generate_c(blocks, robot, prefix="c", recording=rec)
    write_files(gen.files, tmp_path)
    lib = Adapter(shared_object(tmp_path / "c.c", tmp_path), "c")
    assert deviation(lib.replay(rec.bus), rec.u) <= 1e-12
    assert lib.state_size == gen.state_bytes
