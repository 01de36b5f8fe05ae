"""Simulated rigs with known truth for the identification tests (unique module name on
purpose: the test folders have no packages).

Every record comes from :func:`flexjoint.identify.rig.run_rig`: the native simulator with
encoder quantisation (2^17 counts a revolution), JTS noise and one sample of measurement
delay."""

from __future__ import annotations

from flexjoint.models import Drive, FlexibleJointRobot, Friction, InertiaLinks, InvertedStick
from flexjoint.sim import MotorPD


def kim_robot(friction=None) -> FlexibleJointRobot:
    """Kim & Chung's 1-DOF testbed (kim2014-testbed): B = 2.3, link 1.0, K = 2e4,
    D = 18.9; the motor's friction is the nominal viscous Dn = 0.01 unless given."""
    return FlexibleJointRobot(
        InertiaLinks((1.0,)), Drive(B=2.3, K=2.0e4, D=18.9), friction or Friction.viscous(0.01)
    )


def stick_robot() -> FlexibleJointRobot:
    """Lee & Jung's inverted stick 10.5 q'' - 58.5 sin q = tau on a stiff drive."""
    return FlexibleJointRobot(InvertedStick(10.5, 58.5), Drive(B=0.01, K=1.0e5, D=44.0))


def kim_record(seed: int = 0, periods: int = 3, theta_noise: float = 0.0, tau_noise: float = 0.01):
    from flexjoint.identify.rig import encoder_sensors, run_rig
    from flexjoint.identify.signals import multisine
    from flexjoint.models import Sensors

    s = encoder_sensors(tau_noise=tau_noise)
    if theta_noise:
        s = Sensors(**{**s.__dict__, "theta_noise": theta_noise})
    exc = multisine(0.1, 10.0, 30.0, 20.0, periods, 1e-3)
    return run_rig(kim_robot(), exc, MotorPD(Kc=50.0, Kd=5.0, rate_hz=1000.0), sensors=s, seed=seed)


def letien_robot(row: int) -> FlexibleJointRobot:
    """The Le-Tien joint-1 testbed (Table I: motor 0.6322 kg m^2, K = 7743 Nm/rad, link
    0.3405 kg m^2) with the LuGre friction of Table II row ``row``; the table has no
    Stribeck data, so f_s = 1.4 f_c and v_s = 0.02 rad/s."""
    return FlexibleJointRobot(
        InertiaLinks((0.3405,)),
        Drive(B=0.6322, K=7743.0, D=20.0),
        Friction.letien(row, v_s=0.02, f_s_over_f_c=1.4),
    )


def letien_record(row: int, seed: int = 0):
    """Velocity plateaus 0.006-1 rad/s (9 speeds, both signs, 0.15 rad of travel at the
    slow ones) under a stiff motor PD, then a pre-sliding oscillation of 0.4 f_c open
    loop; a 2^17-count motor encoder behind a 100:1 gear, a 2^17-count link encoder, JTS
    noise 0.01 Nm, one sample of delay."""
    from flexjoint.identify.data import concat
    from flexjoint.identify.rig import encoder_sensors, run_rig
    from flexjoint.identify.signals import plateaus, presliding

    robot = letien_robot(row)
    s = encoder_sensors(gear_ratio=100)
    e1 = plateaus(0.006, 1.0, 9, 1.5, 1e-3, travel=0.15)
    d1 = run_rig(robot, e1, MotorPD(Kc=3000.0, Kd=60.0, rate_hz=1000.0), sensors=s, seed=seed)
    e2 = presliding(0.4 * robot.friction[0].f_c, 8.0, 1e-3)
    d2 = run_rig(robot, e2, None, sensors=s, seed=seed + 1)
    return concat([d1, d2])
