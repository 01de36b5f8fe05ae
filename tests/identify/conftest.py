"""Session fixtures: simulated rig records, each built once (fj_identify_helpers)."""

from __future__ import annotations

import pytest
from fj_identify_helpers import kim_record, kim_robot, stick_robot

from flexjoint.sim import MotorPD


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
