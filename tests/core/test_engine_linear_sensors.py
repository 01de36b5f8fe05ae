"""Small-signal FJR + motor PD against python-control; sensors: seed, noise, quantisation,
delay, backward differences; multi-rate ticks and zero-order hold."""

import control
import numpy as np
import pytest

import flexjoint as fj
from flexjoint.models import Drive, FlexibleJointRobot, InertiaLinks, Sensors, Sine, Step
from flexjoint.sim import MotorPD, PythonController

B, J, K, D = 2.3, 1.0, 2e3, 5.0
KC, KD = 50.0, 5.0


def robot():
    return FlexibleJointRobot(InertiaLinks((J,)), Drive(B=B, K=K, D=D))


def test_motor_pd_equals_python_control_zoh_at_block_rate():
    """The engine at 500 Hz (sampled PD, ZOH) against python-control: the continuous plant
    discretised exactly with ZOH at the block period, the PD closed around it, simulated
    by ``forced_response``.  Compared at the block ticks (the sampled system is exact
    there; in between the engine's RK4 at h = 1e-4 is the only difference)."""
    Ts, h, T, r0 = 1 / 500, 1e-4, 1.0, 0.1
    A = np.array(
        [[0, 1, 0, 0], [-K / J, -D / J, K / J, D / J], [0, 0, 0, 1], [K / B, D / B, -K / B, -D / B]]
    )
    Bu = np.array([[0], [0], [0], [1 / B]])
    Pd = control.c2d(control.ss(A, Bu, np.eye(4), 0), Ts, "zoh")
    Kfb = np.array([[0, 0, KC, KD]])
    cl = control.ss(Pd.A - Pd.B @ Kfb, Pd.B * KC, np.eye(4), 0, Ts)
    N = int(round(T / Ts))
    resp = control.forced_response(cl, np.arange(N + 1) * Ts, np.full(N + 1, r0))
    X = np.asarray(resp.states).T

    r = fj.simulate(robot(), MotorPD(Kc=KC, Kd=KD, rate_hz=500.0), T, h=h, reference=Step(r0))
    every = int(round(Ts / h))
    Y = np.column_stack([r.q[:, 0], r.dq[:, 0], r.theta[:, 0], r.dtheta[:, 0]])[::every]
    assert Y.shape == X.shape
    assert np.abs(X[:, 2]).max() > 0.09  # it moves to the set-point
    err = np.abs(Y - X).max(axis=0) / np.abs(X).max(axis=0)
    assert err.max() < 1e-8, err
    # ZOH: the logged command is constant between ticks and equals the PD law at the tick
    u = r.u[:, 0].reshape(-1)[: N * every].reshape(N, every)
    assert np.all(u == u[:, :1])
    np.testing.assert_allclose(u[:, 0], -KC * (X[:N, 2] - r0) - KD * X[:N, 3], atol=1e-8)


def _recorder(store, fields=("t", "theta", "dtheta", "tau_s")):
    def fn(bus):
        store.append([bus.t] + [float(getattr(bus, f)[0]) for f in fields[1:]])

    return fn


def _noisy(seed, sensors, delay=0, rate=1000.0):
    seen = []
    r = fj.simulate(
        robot(),
        [MotorPD(Kc=KC, Kd=KD, rate_hz=rate), PythonController(fn=_recorder(seen), rate_hz=rate)],
        0.5,
        reference=Step(0.05),
        sensors=sensors,
        seed=seed,
        sensor_delay=delay,
        external_torque_link=Sine(3.0, 2.0),
    )
    return r, np.array(seen)


NOISY = Sensors(theta_noise=1e-4, tau_noise=0.5, tau_bias=0.2, theta_resolution=1e-4)


def test_same_seed_identical_other_seed_differs():
    a, sa = _noisy(7, NOISY)
    b, sb = _noisy(7, NOISY)
    c, sc = _noisy(8, NOISY)
    for k in ("q", "theta", "dtheta", "tau_s", "u"):
        assert np.array_equal(getattr(a, k), getattr(b, k)), k
    assert np.array_equal(sa, sb)
    assert not np.array_equal(a.u, c.u) and not np.array_equal(sa, sc)


def test_jts_noise_statistics_and_encoder_quantisation():
    r, seen = _noisy(3, NOISY)
    rows = np.rint(seen[:, 0] / 1e-4).astype(int)
    true_tau = r.tau_s[rows, 0]
    e = seen[:, 3] - true_tau
    assert seen.shape[0] == 501
    assert np.mean(e) == pytest.approx(0.2, abs=0.08)  # bias
    assert np.std(e) == pytest.approx(0.5, rel=0.1)  # tau_noise
    # encoder: noise then quantisation to multiples of 1e-4 rad
    th = seen[:, 1]
    np.testing.assert_allclose(th / 1e-4, np.rint(th / 1e-4), atol=1e-6)
    ideal = Sensors(theta_resolution=1e-3)
    r2, s2 = _noisy(0, ideal)
    rows = np.rint(s2[:, 0] / 1e-4).astype(int)
    err = s2[:, 1] - r2.theta[rows, 0]
    assert np.abs(err).max() <= 0.5e-3 + 1e-12 and np.abs(err).max() > 0.3e-3
    np.testing.assert_allclose(s2[:, 1] / 1e-3, np.rint(s2[:, 1] / 1e-3), atol=1e-9)


@pytest.mark.parametrize("delay", [1, 3])
def test_measurement_delay_in_samples(delay):
    """With delay d the controller at tick k sees sample k - d (sample 0 until the line
    has filled); identical noise draws, so the sequences are exact shifts."""
    ff = Sensors(tau_noise=0.1, theta_resolution=1e-5)
    seen0 = []
    seend = []
    # open loop so the trajectory does not depend on what the controller sees
    fj.simulate(
        robot(),
        PythonController(fn=_recorder(seen0), rate_hz=1000.0),
        0.2,
        feedforward=Step(5.0, 0.05),
        sensors=ff,
        seed=1,
    )
    fj.simulate(
        robot(),
        PythonController(fn=_recorder(seend), rate_hz=1000.0),
        0.2,
        feedforward=Step(5.0, 0.05),
        sensors=ff,
        seed=1,
        sensor_delay=delay,
    )
    s0, sd = np.array(seen0), np.array(seend)
    np.testing.assert_array_equal(sd[:, 0], s0[:, 0])  # same tick times
    np.testing.assert_array_equal(sd[delay:, 1:], s0[:-delay, 1:])
    np.testing.assert_array_equal(sd[:delay, 1:], np.repeat(s0[:1, 1:], delay, axis=0))
    # the motor starts moving right after the feed-forward step at tick 50: seen d later
    k0 = np.argmax(np.abs(s0[:, 1]) > 0)
    kd = np.argmax(np.abs(sd[:, 1]) > 0)
    assert kd - k0 == delay


def test_backward_difference_velocities():
    sens = Sensors(exact_velocity=False, theta_resolution=1e-5)
    seen = []
    fj.simulate(
        robot(),
        [
            MotorPD(Kc=KC, Kd=KD, rate_hz=2000.0),
            PythonController(fn=_recorder(seen, ("t", "theta", "dtheta", "tau_s")), rate_hz=2000.0),
        ],
        0.3,
        reference=Step(0.05),
        sensors=sens,
    )
    s = np.array(seen)
    assert s[0, 2] == 0.0
    np.testing.assert_allclose(s[1:, 2], np.diff(s[:, 1]) / (1 / 2000.0), rtol=1e-12, atol=1e-9)


def test_multirate_ticks_and_zoh():
    h = 1 / 12000
    T = 0.1
    slow, fast = [], []

    def slow_fn(bus):
        slow.append(bus.t)
        bus.u = np.array([1.0 + 1000.0 * bus.t])

    def fast_fn(bus):
        fast.append(bus.t)

    r = fj.simulate(
        robot(),
        [
            PythonController(fn=slow_fn, rate_hz=1000.0),
            PythonController(fn=fast_fn, rate_hz=3000.0),
        ],
        T,
        h=h,
    )
    assert len(slow) == round(T * 1000) + 1
    assert len(fast) == round(T * 3000) + 1
    np.testing.assert_allclose(slow, np.arange(len(slow)) / 1000.0, atol=1e-12)
    np.testing.assert_allclose(fast, np.arange(len(fast)) / 3000.0, atol=1e-12)
    # u held between the 1 kHz ticks: row k carries the value set at tick floor(k / 12)
    k = np.arange(len(r))
    np.testing.assert_allclose(r.u[:, 0], 1.0 + 1000.0 * (k // 12) / 1000.0, atol=1e-9)
    np.testing.assert_allclose(r.t, k * h, atol=1e-12)
