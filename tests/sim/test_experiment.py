"""``Experiment``: a run's set-up as one value, accepted by simulate, the recorder and
the scenario runner."""

import numpy as np
import pytest

from flexjoint.errors import ParameterError
from flexjoint.models import Drive, FlexibleJointRobot, InertiaLinks, Sensors, Sine, Step
from flexjoint.sim import MotorPD, simulate
from flexjoint.sim.experiment import Experiment

ROBOT = FlexibleJointRobot(InertiaLinks((1.0, 0.5)), Drive(B=2.3, K=2e4, D=17.0))
PD = MotorPD(Kc=50.0, Kd=5.0, rate_hz=1000.0)
NOISY = Sensors(theta_noise=1e-4, q_noise=2e-4)


def _keywords() -> dict:
    return dict(
        h=2e-4,
        integrator="semi_implicit",
        reference={0: Step(0.1), 1: Sine(0.05, 2.0)},
        external_torque_link={1: Step(0.5, t0=0.1)},
        sensors=NOISY,
        sensor_delay=2,
        q0=[0.01, -0.02],
        log_every=3,
        seed=7,
        state_bound=1e5,
        raise_on_divergence=False,
    )


def test_simulate_of_an_experiment_equals_simulate_of_its_keywords():
    by_keywords = simulate(ROBOT, PD, 0.3, **_keywords())
    by_value = simulate(ROBOT, PD, Experiment(duration=0.3, **_keywords()))
    assert np.array_equal(by_keywords.t, by_value.t)
    assert np.array_equal(by_keywords.theta, by_value.theta)
    assert np.array_equal(by_keywords.u, by_value.u)
    assert by_value.meta["seed"] == 7 and by_value.meta["integrator"] == "semi_implicit"
    assert np.array_equal(by_value.q, by_keywords.q)


def test_keywords_change_single_fields_of_an_experiment():
    exp = Experiment(duration=0.3, **_keywords())
    other_seed = simulate(ROBOT, PD, exp, seed=8)
    assert other_seed.meta["seed"] == 8
    # the noise differs with the seed; everything else of the set-up is kept
    assert not np.array_equal(other_seed.u, simulate(ROBOT, PD, exp).u)
    assert np.array_equal(other_seed.u, simulate(ROBOT, PD, exp.replace(seed=8)).u)
    assert exp.seed == 7  # the value itself is unchanged


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("h", 0.0),
        ("duration", -1.0),
        ("integrator", "euler"),
        ("log_every", 0),
        ("sensor_delay", 1.5),
        ("seed", -1),
        ("state_bound", float("nan")),
        ("raise_on_divergence", "yes"),
        ("sensors", "ideal"),
        ("sensors", [Sensors(), 3]),
    ],
)
def test_a_bad_field_is_one_error_naming_it(field, value):
    with pytest.raises(ParameterError) as e:
        Experiment(**{field: value})
    assert str(e.value).startswith(f"{field}: got ")


def test_replace_refuses_an_unknown_field():
    with pytest.raises(
        ParameterError, match=r"^sensor_dealy: got 3, expected a field of Experiment"
    ):
        Experiment().replace(sensor_dealy=3)


def test_per_joint_sensors_must_match_the_robot():
    exp = Experiment(duration=0.01, sensors=[NOISY, NOISY, NOISY])
    assert exp.sensors == (NOISY, NOISY, NOISY)
    with pytest.raises(
        ParameterError, match=r"^sensors: got '3 Sensors', expected a Sensors or 2 of them"
    ):
        simulate(ROBOT, PD, exp)


def test_a_scenario_variant_has_one_experiment():
    from flexjoint.scenarios import build, load
    from flexjoint.scenarios.runner import run_variant

    sc = load("leejung-onewheel")
    var = sc.model.variants[-1]
    exp = build.experiment(sc, var)
    assert exp is build.experiment(sc, var)  # cached per scenario
    assert exp.duration == sc.model.duration and exp.h == sc.model.h
    assert exp.seed == (var.seed if var.seed is not None else sc.model.seed)
    assert exp.raise_on_divergence is False
    # the scenario's sensors are noisy: the experiment carries them to the run
    assert any(s.theta_noise > 0 or s.q_noise > 0 for s in exp.sensors_per_joint(sc.n))
    res, _ = run_variant(sc, var.name)
    again = simulate(build.robot(sc), build.controllers(sc, var), exp)
    assert np.array_equal(res.u, again.u)


def test_log_only_logs_the_names_asked_for_bit_for_bit_and_leaves_the_rest_empty():
    from flexjoint.sim.controllers.dob import MotorDOB

    dob = MotorDOB(order="3-2", tau=0.01, Bn=2.3, Dn=0.01, inner=PD)
    full = simulate(ROBOT, dob, Experiment(duration=0.2, **_keywords()))
    some = simulate(
        ROBOT,
        dob,
        Experiment(duration=0.2, log_only=("q", "tau_f", "theta_n"), **_keywords()),
    )
    assert np.array_equal(some.t, full.t)
    for name in ("q", "tau_f"):
        assert np.array_equal(getattr(some, name), getattr(full, name))
    for name in ("dq", "theta", "dtheta", "z", "tau_s", "u", "tau_ext_link", "q_d"):
        assert getattr(some, name).shape == (0, 2)  # not logged
    # a block signal by its last part: only that one, the same numbers
    assert list(some.signals) == [k for k in full.signals if k.endswith(".theta_n")]
    key = next(iter(some.signals))
    assert np.array_equal(some.signals[key], full.signals[key])
    assert some.n == 2
    times = simulate(ROBOT, dob, Experiment(duration=0.2, log_only=(), **_keywords()))
    assert np.array_equal(times.t, full.t) and times.q.shape == (0, 2) and not times.signals


def test_log_only_refuses_a_name_the_run_does_not_log_before_running():
    with pytest.raises(ParameterError, match=r"^log_only: got 'theta_n', expected a series \("):
        simulate(ROBOT, PD, Experiment(duration=0.1, log_only=["q", "theta_n"]))
    for bad in ("q", 3, [""], [1]):
        with pytest.raises(ParameterError, match=r"^log_only: got .*expected None or a list"):
            Experiment(log_only=bad)
