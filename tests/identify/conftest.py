"""Simulated rig data with known truth, shared by the identification tests.

Every record comes from :func:`flexjoint.identify.rig.run_rig` (the native simulator with
encoder quantisation 2^17 counts/rev, JTS noise and one sample of measurement delay);
each fixture is built once per test session."""

from __future__ import annotations

import pytest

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


@pytest.fixture(scope="session")
def kim_data():
    """60 s of Kim's testbed under its motor PD (K_C = 50, K_D = 5) at 1 kHz, a Schroeder
    multisine 0.1-10 Hz of 30 Nm peak added to the command."""
    return kim_record()


@pytest.fixture(scope="session")
def stick_data():
    """80 s of the stick balanced by a PD (Kp = 70, Kd = 10) at 100 Hz, a 3 Nm multisine
    0.05-5 Hz added to the command (a real rig cannot run the unstable stick open loop)."""
    from flexjoint.identify.rig import encoder_sensors, run_rig
    from flexjoint.identify.signals import multisine

    exc = multisine(0.05, 5.0, 3.0, 20.0, 4, 0.01)
    return run_rig(
        stick_robot(), exc, MotorPD(Kc=70.0, Kd=10.0, rate_hz=100.0), sensors=encoder_sensors()
    )


@pytest.fixture(scope="session")
def joint_data():
    """30 s of Kim's testbed, multisine 0.5-60 Hz through the 22 Hz joint resonance."""
    from flexjoint.identify.rig import encoder_sensors, run_rig
    from flexjoint.identify.signals import multisine

    exc = multisine(0.5, 60.0, 40.0, 10.0, 3, 1e-3)
    return run_rig(
        kim_robot(), exc, MotorPD(Kc=50.0, Kd=5.0, rate_hz=1000.0), sensors=encoder_sensors()
    )
