"""The engine's sampled-bus log (``Experiment.log_sampled_bus``): the bus as the
controllers saw it at each tick, natively, beside the true-state series."""

import numpy as np
import pytest

from flexjoint.errors import ParameterError
from flexjoint.models import Drive, FlexibleJointRobot, InertiaLinks, Sensors, Sine, Step
from flexjoint.sim import MotorPD, simulate
from flexjoint.sim.batch import simulate_batch
from flexjoint.sim.controllers import CascadeInner, CascadeOuter
from flexjoint.sim.experiment import Experiment
from flexjoint.sim.simulate import build_run

ROBOT = FlexibleJointRobot(InertiaLinks((1.0, 0.5)), Drive(B=2.3, K=2e4, D=17.0))
PD = MotorPD(Kc=50.0, Kd=5.0, rate_hz=1000.0)  # 10 physics steps of 1e-4 s
REF = [Step(0.1), Sine(0.05, 2.0)]
FIELDS = ("theta", "dtheta", "q", "dq", "tau_s", "dtau_s", "q_d", "dq_d", "ddq_d", "u", "u_ff")


def test_off_by_default_and_the_true_states_do_not_change_when_on():
    off = simulate(ROBOT, PD, 0.05, reference=REF, sensors=Sensors(theta_noise=1e-4))
    on = simulate(
        ROBOT, PD, 0.05, reference=REF, sensors=Sensors(theta_noise=1e-4), log_sampled_bus=True
    )
    assert off.bus == {}
    for k in ("t", "q", "theta", "dtheta", "tau_s", "u", "q_d"):
        assert np.array_equal(getattr(off, k), getattr(on, k))
    assert set(on.bus) == {"t", *FIELDS}  # no set-point fields: no block writes them


def test_ideal_sensors_see_the_true_state_at_each_tick():
    r = simulate(
        ROBOT, PD, 0.05, reference=REF, feedforward=[Step(0.2), None], log_sampled_bus=True
    )
    b = r.bus
    ticks = np.arange(0, len(r), 10)  # one tick every 10 steps, the last sample included
    assert b["t"].shape == (len(ticks),) and np.array_equal(b["t"], r.t[ticks])
    for f in ("theta", "dtheta", "q", "dq", "tau_s", "q_d"):
        assert b[f].shape == (len(ticks), 2)
        assert np.array_equal(b[f], getattr(r, f)[ticks]), f
    # the engine holds u + u_ff (no saturation here) until the next tick
    assert np.array_equal(b["u"] + b["u_ff"], r.u[ticks])
    assert np.array_equal(b["u_ff"][:, 0], np.where(b["t"] >= 0.0, 0.2, 0.0))
    assert np.all(b["u_ff"][:, 1] == 0.0) and np.max(np.abs(b["u"])) > 0.1


def test_noise_quantisation_and_delay_are_what_the_controller_saw():
    res = 1e-3
    sens = Sensors(theta_resolution=res, tau_noise=0.05, exact_velocity=False)
    r = simulate(
        ROBOT, PD, 0.05, reference=REF, sensors=sens, sensor_delay=2, seed=3, log_sampled_bus=True
    )
    b = r.bus
    ticks = np.arange(0, len(r), 10)
    # delayed by two samples (the first ones repeat the initial measurement) and quantised
    assert np.allclose(b["theta"][2:] / res, np.round(b["theta"][2:] / res), atol=1e-9)
    assert np.max(np.abs(b["theta"][2:] - r.theta[ticks][:-2])) <= res
    assert not np.array_equal(b["tau_s"][2:], r.tau_s[ticks][:-2])  # JTS noise
    assert np.max(np.abs(b["tau_s"][2:] - r.tau_s[ticks][:-2])) < 0.5
    again = simulate(
        ROBOT, PD, 0.05, reference=REF, sensors=sens, sensor_delay=2, seed=3, log_sampled_bus=True
    )
    assert all(np.array_equal(b[k], again.bus[k]) for k in b)


def test_set_point_fields_are_logged_when_an_outer_block_writes_them():
    blocks = [CascadeOuter(rate_hz=500.0), CascadeInner(integrators=False, rate_hz=1000.0)]
    r = simulate(ROBOT, blocks, 0.05, reference=REF, log_sampled_bus=True)
    b = r.bus
    for f in ("theta_d", "dtheta_d", "ddtheta_d", "tau_d", "dtau_d"):
        assert b[f].shape == b["theta"].shape
    # theta_d = q_d + tau_d / K (Bus::write_motor_setpoint), held between outer ticks
    K = 2e4
    outer = np.flatnonzero(np.rint(b["t"] / 1e-4).astype(int) % 20 == 0)
    assert np.array_equal(b["theta_d"][outer], b["q_d"][outer] + b["tau_d"][outer] / K)
    assert np.array_equal(b["tau_d"][outer[:-1] + 1], b["tau_d"][outer[:-1]])
    assert np.max(np.abs(b["tau_d"])) > 0.0


def test_blocks_at_unrelated_rates_give_one_row_per_step_any_of_them_ticks():
    two = [MotorPD(Kc=50.0, Kd=5.0, rate_hz=5000.0), MotorPD(Kc=1.0, Kd=0.1, rate_hz=1e4 / 3)]
    r = simulate(ROBOT, two, 0.003, reference=REF, log_sampled_bus=True)
    steps = np.rint(r.bus["t"] / 1e-4).astype(int)
    expected = [k for k in range(31) if k % 2 == 0 or k % 3 == 0]
    assert steps.tolist() == expected


def test_the_log_budget_counts_the_sampled_bus(monkeypatch):
    run_off = build_run(ROBOT, PD, Experiment(duration=0.05))
    run_on = build_run(ROBOT, PD, Experiment(duration=0.05, log_sampled_bus=True))
    ticks = 51  # 500 steps / 10, and the last sample's tick
    per_tick = 1 + len(FIELDS) * ROBOT.n
    assert run_on.sim.log_bytes(0.05) - run_off.sim.log_bytes(0.05) == ticks * per_tick * 8
    monkeypatch.setenv("FLEXJOINT_MAX_LOG_BYTES", str(int(run_off.sim.log_bytes(0.05))))
    simulate(ROBOT, PD, 0.05)  # fits without the bus
    with pytest.raises(ParameterError, match=r"^duration: .*memory budget"):
        simulate(ROBOT, PD, 0.05, log_sampled_bus=True)


def test_a_bad_flag_is_one_line():
    with pytest.raises(
        ParameterError, match=r"^log_sampled_bus: got 'yes', expected True or False"
    ):
        Experiment(log_sampled_bus="yes")


def test_the_batched_engine_logs_the_same_bus_as_one_run_at_a_time():
    sens = Sensors(theta_noise=1e-4, tau_noise=0.01)
    runs = [{"robot": ROBOT, "seed": s} for s in (1, 2, 3)]
    batch = simulate_batch(
        runs, 0.05, controllers=PD, reference=REF, sensors=sens, log_sampled_bus=True, threads=1
    )
    for s, got in zip((1, 2, 3), batch):
        one = simulate(ROBOT, PD, 0.05, reference=REF, sensors=sens, seed=s, log_sampled_bus=True)
        assert set(got.bus) == set(one.bus)
        assert all(np.array_equal(got.bus[k], one.bus[k]) for k in one.bus)


def test_a_diverged_run_keeps_the_ticks_up_to_the_divergence():
    # a state bound the step response passes: the run stops there
    r = simulate(
        ROBOT,
        PD,
        2.0,
        reference=REF,
        state_bound=0.05,
        raise_on_divergence=False,
        log_sampled_bus=True,
    )
    assert r.diverged
    assert 0 < len(r.bus["t"]) < 2001 and r.bus["t"][-1] <= r.t_diverged
    assert r.bus["theta"].shape == (len(r.bus["t"]), 2)
