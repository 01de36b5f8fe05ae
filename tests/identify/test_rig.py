"""The simulated rig (:func:`flexjoint.identify.rig.run_rig`): its set-up as an
``Experiment``, and its columns from the engine's sampled-bus log (what the controller
saw at each tick)."""

from __future__ import annotations

import numpy as np
import pytest
from fj_identify_helpers import kim_robot

from flexjoint.errors import ParameterError
from flexjoint.identify.rig import encoder_sensors, run_rig
from flexjoint.identify.signals import multisine
from flexjoint.models import Sensors, Step
from flexjoint.sim import MotorPD, OpenLoop, simulate
from flexjoint.sim.experiment import Experiment

PD = MotorPD(Kc=50.0, Kd=5.0, rate_hz=1000.0)
EXC = multisine(0.5, 20.0, 5.0, 2.0, 1, 1e-3)  # 2000 ticks at 1 kHz


def _columns(d) -> dict:
    return {k: getattr(d, k) for k in ("t", "u", "theta", "q", "tau_s")}


def test_an_experiment_and_the_keywords_give_the_same_log():
    sens = encoder_sensors(tau_noise=0.05)
    load = Step(0.3, 0.5)
    by_keywords = run_rig(
        kim_robot(),
        EXC,
        PD,
        sensors=sens,
        sensor_delay=2,
        seed=5,
        h=2e-4,
        external_torque_link=load,
    )
    setup = Experiment(sensors=sens, sensor_delay=2, seed=5, h=2e-4, external_torque_link=load)
    by_value = run_rig(kim_robot(), EXC, PD, experiment=setup)
    a, b = _columns(by_keywords), _columns(by_value)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert by_value.meta["truth"]["sensor_delay"] == 2
    # a keyword changes one field of the experiment
    other = run_rig(kim_robot(), EXC, PD, seed=6, experiment=setup)
    assert not np.array_equal(other.tau_s, by_value.tau_s)
    assert np.array_equal(other.t, by_value.t)


def test_the_columns_are_what_the_controller_saw():
    # open loop, ideal encoders with a delay of 3 ticks: the measured angle is the true
    # one, late (the delay does not change the motion: nothing feeds it back)
    setup = Experiment(sensors=Sensors(), sensor_delay=3, h=1e-4)
    d = run_rig(kim_robot(), EXC, experiment=setup)
    true = simulate(
        kim_robot(),
        OpenLoop(rate_hz=1000.0),
        (len(EXC) - 1) * EXC.Ts,
        feedforward=EXC.signal(),
        log_every=10,
    )
    assert len(d) == len(true) == len(EXC)
    assert np.array_equal(d.theta[3:], true.theta[:-3, 0])
    assert np.array_equal(d.q[3:], true.q[:-3, 0])
    assert np.array_equal(d.tau_s[3:], true.tau_s[:-3, 0])
    assert np.all(d.theta[:3] == true.theta[0, 0])
    assert np.array_equal(d.u, true.u[:, 0])  # the command applied over each tick
    assert d.meta["truth"]["sensors"]["theta_resolution"] == 0.0


def test_the_default_set_up_is_the_rigs_encoders():
    d = run_rig(kim_robot(), EXC, PD)
    res = encoder_sensors().theta_resolution
    assert d.meta["truth"]["sensor_delay"] == 1
    assert d.meta["truth"]["sensors"]["tau_noise"] == 0.01
    assert np.allclose(d.theta / res, np.round(d.theta / res), rtol=0, atol=1e-6)


def test_a_wrong_experiment_is_one_line():
    with pytest.raises(ParameterError, match=r"^experiment: got .*expected a flexjoint Experiment"):
        run_rig(kim_robot(), EXC, PD, experiment={"seed": 1})
    with pytest.raises(ParameterError, match=r"^sensor_delay: got -1"):
        run_rig(kim_robot(), EXC, PD, sensor_delay=-1)


def test_the_set_up_fields_the_rig_sets_are_refused_and_the_others_applied():
    with pytest.raises(ParameterError, match=r"^duration: got 2.*the rig sets it from the"):
        run_rig(kim_robot(), EXC, PD, duration=2.0)
    with pytest.raises(ParameterError, match=r"^log_sampled_bus: got False"):
        run_rig(kim_robot(), EXC, PD, log_sampled_bus=False)
    with pytest.raises(ParameterError, match=r"^sensor: got .*expected a field of Experiment"):
        run_rig(kim_robot(), EXC, PD, sensor=Sensors(), seed=3)
    # any other field of the set-up reaches the run: the integrator changes the log
    rk4 = run_rig(kim_robot(), EXC, PD)
    euler = run_rig(kim_robot(), EXC, PD, integrator="semi_implicit")
    assert len(euler.t) == len(rk4.t) and not np.array_equal(euler.theta, rk4.theta)
