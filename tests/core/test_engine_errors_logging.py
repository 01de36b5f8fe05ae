"""Divergence handling, logging/decimation/export, and bad input."""

import math
import re

import numpy as np
import pandas as pd
import pytest

import flexjoint as fj
from flexjoint.models import (
    Drive,
    FlexibleJointRobot,
    Friction,
    InertiaLinks,
    PlanarArm2,
    Pulse,
    Sine,
    Step,
    Table,
    UrdfRobot,
)
from flexjoint.sim import MotorPD, PythonController


def robot():
    return FlexibleJointRobot(InertiaLinks((1.0,)), Drive(B=2.3, K=2e3, D=5.0))


def unstable(bus):
    bus.u = 1e5 * (bus.theta + 0.01)  # positive feedback


def test_divergence_raises_with_time_state_and_partial_result():
    with pytest.raises(fj.SimulationDiverged) as info:
        fj.simulate(robot(), PythonController(fn=unstable, rate_hz=1000.0), 5.0)
    e = info.value
    msg = str(e)
    m = re.search(r"t = ([0-9.e+-]+) s: (q|dq|theta|dtheta|z)\[0\] = (\S+)", msg)
    assert m, msg
    assert 0 < float(m.group(1)) < 5.0 and e.t == pytest.approx(float(m.group(1)), rel=1e-5)
    assert e.state.startswith(m.group(2) + "[0]")
    res = e.result
    assert len(res) > 1 and res.diverged
    for k in ("q", "dq", "theta", "dtheta", "u"):
        assert np.all(np.isfinite(getattr(res, k))), k
    assert res.t[-1] <= e.t


def test_divergence_without_raising_and_nan():
    res = fj.simulate(
        robot(), PythonController(fn=unstable, rate_hz=1000.0), 5.0, raise_on_divergence=False
    )
    assert res.diverged and res.t_diverged < 5.0 and len(res) > 1
    res = fj.simulate(
        robot(),
        PythonController(
            fn=lambda bus: setattr(bus, "u", np.array([math.nan]) if bus.t > 0.01 else np.zeros(1)),
            rate_hz=1000.0,
        ),
        1.0,
        raise_on_divergence=False,
    )
    assert res.diverged and "= nan" in res.diverged_state
    assert np.all(np.isfinite(res.theta))


@pytest.mark.parametrize("log_every", [1, 3, 10])
def test_log_every_times(log_every):
    h, T = 1e-4, 0.1
    r = fj.simulate(
        robot(), MotorPD(rate_hz=1000.0), T, h=h, log_every=log_every, reference=Step(0.1)
    )
    steps = round(T / h)
    k = np.arange(0, steps + 1, log_every)
    np.testing.assert_allclose(r.t, k * h, atol=1e-12)
    full = fj.simulate(robot(), MotorPD(rate_hz=1000.0), T, h=h, reference=Step(0.1))
    np.testing.assert_array_equal(r.theta, full.theta[k])
    assert r.q.shape == (len(k), 1)


def test_dataframe_and_parquet_roundtrip(tmp_path):
    r = fj.simulate(
        FlexibleJointRobot(PlanarArm2(), Drive(B=0.5, K=800.0)),
        MotorPD(rate_hz=500.0),
        0.05,
        reference=[Step(0.1), Step(-0.1)],
        log_every=5,
    )
    df = r.to_dataframe()
    assert df.index.name == "t" and len(df) == len(r)
    for name in (
        "q",
        "dq",
        "theta",
        "dtheta",
        "z",
        "tau_s",
        "tau_f",
        "u",
        "tau_ext_link",
        "tau_ext_motor",
        "q_d",
    ):
        for j in range(2):
            assert f"{name}[{j}]" in df.columns
    assert "0.motor_pd.e_theta[1]" in df.columns
    assert df.attrs["units"]["q[0]"] == "rad" and df.attrs["units"]["tau_s[1]"] == "Nm"
    assert df.attrs["units"]["dtheta[0]"] == "rad/s"
    np.testing.assert_array_equal(df["theta[1]"].to_numpy(), r.theta[:, 1])
    path = tmp_path / "run.parquet"
    r.to_parquet(path)
    back = pd.read_parquet(path)
    pd.testing.assert_frame_equal(back, df.reset_index())


# --------------------------------------------------------------------------- bad input
def _raises(fn, *fields):
    with pytest.raises(fj.ParameterError) as info:
        fn()
    msg = str(info.value)
    assert isinstance(info.value, ValueError)
    assert "\n" not in msg and ": got " in msg and ", expected " in msg, msg
    for f in fields:
        assert f in msg, (f, msg)
    return msg


def test_bad_physical_parameters():
    _raises(lambda: Drive(B=0.0, K=1.0), "drive.B", "0.0", "positive")
    _raises(lambda: Drive(B=1.0, K=-5.0), "drive.K", "-5.0", "positive")
    _raises(lambda: Drive(B=1.0, K=1.0, D=-1.0), "drive.D", "non-negative")
    _raises(lambda: InertiaLinks((1.0, -2.0)), "robot.J[1]", "-2.0")
    _raises(lambda: PlanarArm2(m2=0.0), "robot.m2")
    _raises(lambda: Friction.lugre(f_c=-1.0, sigma0=1e3), "friction.f_c", "-1.0")
    _raises(lambda: Friction.lugre(f_c=1.0, sigma0=1e3, f_v=-0.1), "friction.f_v")
    _raises(lambda: Friction.lugre(f_c=1.0, sigma0=1e3, sigma1=-2.0), "friction.sigma1")
    _raises(lambda: Friction.lugre(f_c=1.0, sigma0=1e3, f_l=-0.1), "friction.f_l")
    _raises(lambda: Friction.lugre(f_c=1.0, sigma0=0.0), "friction.sigma0")
    _raises(lambda: Friction.stribeck(f_c=12.0, f_s=10.0, v_s=0.05), "friction.f_s", "10.0", "f_c")


def test_bad_simulation_setup():
    r2 = FlexibleJointRobot(PlanarArm2(), Drive(B=0.5, K=800.0))
    _raises(
        lambda: fj.simulate(robot(), MotorPD(rate_hz=3000.0), 0.1, h=1e-4),
        "rate_hz",
        "3000",
        "integer multiple",
    )
    _raises(lambda: fj.simulate(robot(), MotorPD(rate_hz=20000.0), 0.1, h=1e-4), "rate_hz", "20000")
    _raises(
        lambda: FlexibleJointRobot(PlanarArm2(), [Drive(1, 1)] * 3), "drives", "2 (one per joint)"
    )
    _raises(
        lambda: FlexibleJointRobot(PlanarArm2(), Drive(1, 1), [Friction()] * 3), "friction", "2"
    )
    _raises(lambda: fj.simulate(r2, [], 0.1, q0=[0.1, 0.2, 0.3]), "q0", "2 numbers")
    _raises(lambda: fj.simulate(r2, [], 0.1, theta0=[0.1]), "theta0")
    _raises(lambda: fj.simulate(r2, MotorPD(Kc=[1.0, 2.0, 3.0]), 0.1), "motor_pd.Kc", "2 numbers")
    _raises(lambda: fj.simulate(r2, MotorPD(Kd=[-1.0, 1.0]), 0.1), "motor_pd.Kd", "non-negative")
    _raises(
        lambda: fj.simulate(r2, [], 0.1, reference=[Step(1.0)] * 3),
        "reference",
        "2 (one per joint)",
    )
    _raises(
        lambda: fj.simulate(robot(), [], 0.1, integrator="euler"), "integrator", "'euler'", "rk4"
    )
    _raises(lambda: fj.simulate(robot(), [], 0.1, h=0.0), "h", "positive")
    _raises(lambda: fj.simulate(robot(), [], -1.0), "duration")
    _raises(lambda: fj.simulate(robot(), [], 0.1, log_every=0), "log_every")
    _raises(lambda: fj.simulate(robot(), [], 0.1, sensor_delay=-1), "sensor_delay")
    _raises(lambda: MotorPD(rate_hz=0.0), "rate_hz")


def test_bad_urdf(tmp_path):
    _raises(
        lambda: UrdfRobot(str(tmp_path / "missing.urdf"), ("j1",)),
        "robot.urdf",
        "missing.urdf",
        "existing",
    )
    p = tmp_path / "one.urdf"
    p.write_text("""<robot name="one"><link name="a"/><link name="b">
      <inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
      <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>""")
    _raises(lambda: UrdfRobot(str(p), ("j1", "elbow")), "robot.joints", "'elbow'", "j1")
    _raises(lambda: UrdfRobot(str(p), ("j1",), gravity_vector=(0, 0)), "robot.gravity")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot><link")
    _raises(lambda: UrdfRobot(str(bad), ("j1",)), "robot.urdf")


def test_bad_signals():
    _raises(lambda: Pulse(1.0, t_on=2.0, t_off=1.0), "pulse.t_off", "after t_on")
    _raises(lambda: Pulse(1.0, t_on=0.0, t_off=1.0, ramp=-0.1), "pulse.ramp")
    _raises(lambda: Sine(1.0, freq_hz=0.0), "sine.freq_hz", "positive")
    _raises(lambda: Step(math.nan), "step.amplitude", "finite")
    _raises(lambda: Table([0.0, 1.0, 1.0], [0.0, 1.0, 2.0]), "table.t", "increasing")
    _raises(lambda: Table([0.0, 1.0], [0.0]), "table.y")
    _raises(
        lambda: fj.simulate(robot(), [], 0.1, external_torque_link="big"),
        "external_torque_link",
        "'big'",
    )


def test_readme_examples_run(tmp_path):
    """The README's two Python examples run as printed and say what the README says."""
    import re
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", readme, re.S)
    assert len(blocks) >= 2
    code = "\n".join(blocks).replace('"run.parquet"', repr(str(tmp_path / "run.parquet")))
    ns: dict = {}
    exec(compile(code, "README.md", "exec"), ns)
    assert (tmp_path / "run.parquet").is_file()
    i = ns["r"].t.searchsorted(9.9)
    assert abs(15.0 / ns["r"].theta[i, 0] - 50.0) < 2.5
    assert abs(ns["r"].signal("e_n")[-1, 0]) < 1e-6


def test_feedforward_without_controllers_drives_the_motor():
    """With no controller block the open-loop torque still reaches the motor (sampled at
    every physics step): a constant torque on a free motor + link gives q'' = u / (B + J)
    once the spring has settled."""
    from flexjoint.models import Constant, Drive, FlexibleJointRobot, InertiaLinks

    robot = FlexibleJointRobot(InertiaLinks((1.0,)), Drive(B=1.0, K=1e4, D=50.0))
    r = fj.simulate(robot, [], 2.0, feedforward=Constant(4.0))
    assert np.allclose(r.u[:, 0], 4.0)
    # q(t) ~ 0.5 * u / (B + J) * t^2 for the rigid motion
    assert abs(r.q[-1, 0] - 0.5 * 4.0 / 2.0 * 2.0**2) < 0.02


def test_errors_survive_pickling():
    """Errors raised in worker processes (reproduce, sweeps) reach the parent intact."""
    import pickle

    from flexjoint.errors import ParameterError, SimulationDiverged

    e = pickle.loads(pickle.dumps(ParameterError("drive.B", -1.0, "a positive number")))
    assert isinstance(e, ValueError) and str(e) == "drive.B: got -1.0, expected a positive number"
    d = pickle.loads(pickle.dumps(SimulationDiverged("diverged at t = 1 s", 1.0, "q[0] = nan")))
    assert str(d) == "diverged at t = 1 s" and d.t == 1.0 and d.state == "q[0] = nan"
