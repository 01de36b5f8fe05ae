"""Memory safety of the native core: the log's memory budget (refused before anything is
allocated, as a ParameterError naming duration, h and log_every), signals at NaN times
and one-point tables, and the entry points of ``_core`` refusing NaN, infinite and
negative parameters with a ValueError naming the parameter."""

import math

import numpy as np
import pytest

import flexjoint as fj
from flexjoint import _core
from flexjoint.models import Drive, FlexibleJointRobot, InertiaLinks
from flexjoint.sim import MotorPD


def robot():
    return FlexibleJointRobot(InertiaLinks((1.0,)), Drive(B=2.3, K=2e3, D=5.0))


def core_sim(drive=None, friction=None, sensors=None, **options):
    link = _core.make_inertia_link(np.ones(1))
    d = drive or _core.DriveParams()
    f = friction or _core.FrictionParams()
    s = sensors or _core.SensorParams()
    args = dict(
        h=1e-4,
        integrator=_core.Integrator.rk4,
        log_every=1,
        state_bound=1e6,
        seed=0,
        sensor_delay=0,
    )
    args.update(options)
    return _core.Simulator(link, [d], [f], [s], **args)


def test_a_run_past_2_to_the_32_samples_is_a_parameter_error_not_a_crash():
    # 429496.7396 s at h = 1e-4: 4294967396 steps; a 32-bit sample count wrapped to 100
    # and the run wrote past the end of its log (free(): invalid pointer, SIGSEGV)
    with pytest.raises(fj.ParameterError) as info:
        fj.simulate(robot(), MotorPD(Kc=50.0, Kd=5.0, rate_hz=500.0), 429496.7396, log_every=1)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith("duration: got 429496.7396, expected a run whose log fits")
    assert "memory budget of 2147483648 bytes" in msg
    assert "h = 0.0001 s and log_every = 1" in msg
    # the samples (4294967397) x (t + 11 signals + the PD's logged signals) x 8 bytes
    need = float(msg.split("it needs ")[1].split(" bytes")[0])
    assert need > 4294967397 * 12 * 8


def test_the_budget_comes_from_the_environment(monkeypatch):
    monkeypatch.setenv("FLEXJOINT_MAX_LOG_BYTES", "100000")
    r = fj.simulate(robot(), (), 0.1)  # 1001 samples x 12 doubles = 96096 bytes
    assert len(r) == 1001
    with pytest.raises(fj.ParameterError, match="memory budget of 100000 bytes"):
        fj.simulate(robot(), (), 0.2)
    assert len(fj.simulate(robot(), (), 0.2, log_every=2)) == 1001
    for bad in ("abc", "-5", "0", "1e9"):
        monkeypatch.setenv("FLEXJOINT_MAX_LOG_BYTES", bad)
        with pytest.raises(fj.ParameterError, match="^FLEXJOINT_MAX_LOG_BYTES: got"):
            fj.simulate(robot(), (), 0.1)


def test_core_refuses_the_budget_before_running():
    sim = core_sim(max_log_bytes=1000)
    assert sim.max_log_bytes == 1000
    assert sim.log_bytes(0.01) == 101 * 12 * 8
    with pytest.raises(_core.LogBudgetError) as info:
        sim.run(0.01)
    assert isinstance(info.value, ValueError)
    assert "duration: got 0.01 s with h = 0.0001 s and log_every = 1" in str(info.value)
    assert core_sim().max_log_bytes == _core.DEFAULT_MAX_LOG_BYTES == 2**31


@pytest.mark.parametrize(
    ("duration", "message"),
    [
        (math.inf, "duration: got inf, expected a finite positive number [s]"),
        (math.nan, "duration: got nan, expected a finite positive number [s]"),
        (-1.0, "duration: got -1, expected a finite positive number [s]"),
    ],
)
def test_run_refuses_infinite_nan_and_negative_durations(duration, message):
    with pytest.raises(ValueError) as info:
        core_sim().run(duration)
    assert str(info.value) == message


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"state_bound": math.nan}, "state_bound: got nan, expected a positive number"),
        ({"state_bound": -1.0}, "state_bound: got -1, expected a positive number"),
        ({"h": math.inf}, "h: got inf, expected a finite positive number [s]"),
        ({"h": 0.0}, "h: got 0, expected a finite positive number [s]"),
        ({"log_every": 0}, "log_every: got 0, expected an integer >= 1"),
        ({"sensor_delay": -1}, "sensor_delay: got -1, expected an integer >= 0"),
        ({"sensor_delay": 2**31 - 1}, "sensor_delay: got 2147483647, expected a delay line"),
    ],
)
def test_simulator_refuses_bad_options(options, message):
    with pytest.raises(ValueError) as info:
        core_sim(**options)
    assert str(info.value).startswith(message)


def drive(**kw):
    d = _core.DriveParams()
    for k, v in kw.items():
        setattr(d, k, v)
    return d


def friction(kind="lugre", **kw):
    p = _core.FrictionParams()
    p.kind = getattr(_core.FrictionKind, kind)
    p.f_c, p.f_s, p.sigma0 = 1.0, 1.0, 1e4
    for k, v in kw.items():
        setattr(p, k, v)
    return p


def sensors(**kw):
    s = _core.SensorParams()
    for k, v in kw.items():
        setattr(s, k, v)
    return s


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"drive": drive(K=math.inf)}, "drives[0].K: got inf, expected a finite positive number"),
        ({"drive": drive(B=math.nan)}, "drives[0].B: got nan, expected a finite positive number"),
        ({"drive": drive(D=-2.0)}, "drives[0].D: got -2, expected a finite non-negative number"),
        ({"drive": drive(tau_max=math.inf)}, "drives[0].tau_max: got inf"),
        ({"friction": friction(sigma0=-1.0)}, "friction[0].sigma0: got -1, expected a finite"),
        ({"friction": friction(sigma0=0.0)}, "friction[0].sigma0: got 0, expected a finite"),
        ({"friction": friction(f_v=math.inf)}, "friction[0].f_v: got inf"),
        ({"friction": friction("coulomb", v_eps=0.0)}, "friction[0].v_eps: got 0"),
        ({"friction": friction("stribeck", f_s=math.nan)}, "friction[0].f_s: got nan"),
        ({"sensors": sensors(q_noise=-1.0)}, "sensors[0].q_noise: got -1"),
        ({"sensors": sensors(theta_resolution=math.inf)}, "sensors[0].theta_resolution: got inf"),
        ({"sensors": sensors(tau_bias=math.nan)}, "sensors[0].tau_bias: got nan"),
    ],
)
def test_physical_parameters_are_checked_by_the_core(kw, message):
    with pytest.raises(ValueError) as info:
        core_sim(**kw)
    assert str(info.value).startswith(message)


def table(ts, ys):
    t = _core.SignalTerm()
    t.kind = _core.TermKind.table
    t.ts, t.ys = ts, ys
    return t


def test_signal_tables_nan_times_and_one_point_tables():
    one = _core.Signal()
    one.add(table([1.0], [3.0]))
    v = one.eval(np.array([0.0, 2.0, math.nan]))
    assert v[0, 0] == 3.0 and v[1, 0] == 3.0
    assert np.all(np.isnan(v[2]))
    three = _core.Signal()
    three.add(table([0.0, 1.0, 2.0], [0.0, 10.0, 0.0]))
    v = three.eval(np.array([0.5, math.nan, 7.0]))
    assert v[0, 0] == pytest.approx(5.0) and v[2, 0] == 0.0
    assert np.all(np.isnan(v[1]))  # it read ts[3] and ys[3] past the end


@pytest.mark.parametrize(
    ("ts", "ys", "message"),
    [
        (
            [0.0, math.nan, 2.0],
            [0, 1, 2],
            "signal table: ts[1]: got nan, expected a finite time [s]",
        ),
        ([math.nan], [1.0], "signal table: ts[0]: got nan, expected a finite time [s]"),
        ([0.0, 1.0], [0.0, math.inf], "signal table: ys[1]: got inf, expected a finite value"),
    ],
)
def test_signal_tables_refuse_non_finite_points(ts, ys, message):
    s = _core.Signal()
    with pytest.raises(ValueError) as info:
        s.add(table(ts, ys))
    assert str(info.value) == message
    assert s.empty


def test_link_models_refuse_infinite_and_negative_parameters():
    with pytest.raises(ValueError, match=r"^link inertia J\[0\]: got inf, expected a finite"):
        _core.make_inertia_link(np.array([math.inf]))
    with pytest.raises(ValueError, match="^planar2 m1: got -1, expected a finite non-negative"):
        _core.make_planar2(-1.0, 1.0, 0.5, 0.5, 0.25, 0.25, 0.02, 0.02, 9.81)
