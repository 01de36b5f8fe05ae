"""simulate_batch: the batched engine gives each run exactly simulate()'s samples."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from flexjoint.errors import ParameterError
from flexjoint.models import Drive, FlexibleJointRobot, Friction, InertiaLinks, PlanarArm2, Step
from flexjoint.models.sensors import Sensors
from flexjoint.models.signals import Pulse, Sine
from flexjoint.sim import MotorPD, simulate
from flexjoint.sim.batch import BATCH_MARK, simulate_batch
from flexjoint.sim.controllers import MotorDOB
from flexjoint.sim.result import SERIES

DURATION = 0.6


def _testbed(B=2.3, f_c=12.0, f_s=14.0, J=1.0, kind="lugre"):
    """The kim2014-testbed plant (LuGre with Stribeck, joint damping), parameters moved."""
    if kind == "lugre":
        fr = Friction.lugre(f_c=f_c, f_s=f_s, v_s=0.05, sigma0=5e3, sigma1=50.0, f_v=0.5)
    else:
        fr = Friction(kind=kind, f_c=f_c, f_s=f_s, f_v=0.5, v_s=0.05)
    return FlexibleJointRobot(InertiaLinks((J,)), Drive(B=B, K=2e4, D=18.9), fr)


def _runs(count=8):
    """Runs that differ in drive, friction, link, sensors, seed, gains, controller and load."""
    runs = []
    for i in range(count):
        pd_ = MotorPD(Kc=40.0 + 5.0 * i, Kd=5.0, rate_hz=500.0)
        ctl = pd_ if i % 2 else MotorDOB(inner=pd_, Bn=2.3, order="3-2", tau=0.005 + 0.002 * i)
        run = {
            "robot": _testbed(B=2.0 + 0.1 * i, f_c=10.0 + i, f_s=13.0 + i, J=0.8 + 0.05 * i),
            "controllers": ctl,
            "seed": 100 + i,
            "sensors": Sensors(theta_noise=1e-5 * (i % 3), tau_noise=0.05, theta_resolution=1e-6),
        }
        if i % 3:  # some runs with a time-varying load, some without, in one lane group
            run["external_torque_link"] = Pulse(amplitude=15.0, t_on=0.1, t_off=0.3, ramp=0.1)
        runs.append(run)
    return runs


def _alone(run, duration=DURATION, **kw):
    args = dict(run)
    robot = args.pop("robot")
    ctl = args.pop("controllers")
    return simulate(robot, ctl, duration, raise_on_divergence=False, **kw, **args)


def _native_sims(runs, duration, **setup):
    """The native simulators of ``runs``: each run's fields (seed, sensors, reference,
    load, ...) and ``setup`` as its Experiment, built as simulate() builds them."""
    from flexjoint.sim.experiment import Experiment
    from flexjoint.sim.simulate import build_run

    out = []
    for r in runs:
        fields = {k: v for k, v in r.items() if k not in ("robot", "controllers")}
        exp = Experiment(duration=duration, **fields, **setup)
        out.append(build_run(r["robot"], r["controllers"], exp).sim)
    return out


def _assert_identical(a, b):
    assert len(a) == len(b)
    np.testing.assert_array_equal(a.t, b.t)
    for name in SERIES:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.signals.keys() == b.signals.keys()
    for name in a.signals:
        np.testing.assert_array_equal(a.signals[name], b.signals[name], err_msg=name)
    assert (a.diverged, a.t_diverged, a.diverged_state) == (
        b.diverged,
        b.t_diverged,
        b.diverged_state,
    )


def test_batch_in_simd_lanes_is_bit_identical_to_one_at_a_time():
    runs = _runs(8)
    res = simulate_batch(runs, DURATION, log_every=5, batch_size=8, threads=1)
    assert res.vectorised == (True,) * 8  # the 1-DOF LuGre plant runs in lanes
    assert res.simd in {"avx2", "generic"}
    for run, got in zip(runs, res):
        _assert_identical(got, _alone(run, log_every=5))
    # the runs did differ (a batch that ran one run eight times would pass the loop above
    # only if simulate() did the same)
    assert len({float(r.theta[-1, 0]) for r in res}) == 8


def test_a_load_every_run_of_a_lane_group_shares_is_evaluated_once_and_bit_identical():
    # 8 runs: the first lane group shares one link load and one motor load (equal terms,
    # separate objects: evaluated once for the group), the second group shares another
    # link load; the references move the motors through sticking, the Stribeck region
    # and sliding, and the runs tick their controllers at two rates.
    runs = []
    for i in range(8):
        load = 15.0 if i < 4 else -9.0
        run = {
            "robot": _testbed(B=2.0 + 0.1 * i, f_c=10.0 + i, f_s=13.0 + i, J=0.8 + 0.05 * i),
            "controllers": MotorPD(Kc=60.0 + 5.0 * i, Kd=6.0, rate_hz=500.0 if i % 2 else 1000.0),
            "reference": Sine(0.2 + 0.02 * i, 2.0) if i % 3 else Step(0.1),
            "external_torque_link": Pulse(amplitude=load, t_on=0.1, t_off=0.4, ramp=0.1),
            "seed": i,
        }
        if i < 4:
            run["external_torque_motor"] = Pulse(amplitude=2.0, t_on=0.2, t_off=0.5, ramp=0.05)
        runs.append(run)
    res = simulate_batch(runs, DURATION, log_every=7, threads=1, batch_size=8)
    assert all(res.vectorised) and res.exact
    for run, got in zip(runs, res):
        _assert_identical(got, _alone(run, log_every=7))
    assert len({float(r.theta[-1, 0]) for r in res}) == 8


def test_groups_that_share_one_load_take_it_from_the_first_and_stay_bit_identical():
    # 14 runs (four lane groups, the last padded) with the same link and motor loads
    # (equal terms, separate objects): the first group evaluates them a step, the others
    # take its values; logs at two intervals, so that some steps gather the inputs per run
    runs = []
    for i in range(14):
        runs.append(
            {
                "robot": _testbed(B=2.0 + 0.1 * i, f_c=10.0 + i, f_s=13.0 + i, J=0.8 + 0.05 * i),
                "controllers": MotorPD(Kc=60.0 + 5.0 * i, Kd=6.0, rate_hz=500.0),
                "reference": Sine(0.2 + 0.02 * i, 2.0),
                "external_torque_link": Pulse(amplitude=15.0, t_on=0.1, t_off=0.4, ramp=0.1),
                "external_torque_motor": Pulse(amplitude=2.0, t_on=0.2, t_off=0.5, ramp=0.05),
                "seed": i,
            }
        )
    for log_every in (1, 7):
        res = simulate_batch(runs, DURATION, log_every=log_every, threads=1, batch_size=14)
        assert all(res.vectorised) and res.exact
        for run, got in zip(runs, res):
            _assert_identical(got, _alone(run, log_every=log_every))
        assert len({float(r.theta[-1, 0]) for r in res}) == 14


def _moving_runs(count=8):
    """_runs() with references that move every motor through the Stribeck region."""
    return [{**r, "reference": Sine(0.3, 3.0 + 0.5 * i)} for i, r in enumerate(_runs(count))]


def test_relaxed_mode_stays_within_1e12_of_one_at_a_time_over_a_closed_loop_run():
    # exact=False: the Stribeck exponential of the lanes is a vector exp (within 1 ulp of
    # libm's, different in about one argument in ten), so the samples may differ from
    # simulate()'s in the last bits; over a whole closed-loop run (PD and DOB controllers,
    # noisy sensors, loads, moving references, 6 s) every series stays within 1e-12 of
    # its largest magnitude (measured: 5e-15).
    runs = _moving_runs(8)
    res = simulate_batch(runs, 6.0, log_every=20, threads=1, exact=False)
    assert all(res.vectorised) and not res.exact
    differing = 0
    for run, got in zip(runs, res):
        ref = _alone(run, log_every=20, duration=6.0)
        assert len(got) == len(ref) and not got.diverged
        np.testing.assert_array_equal(got.t, ref.t)
        for name in (*SERIES, *ref.signals):
            a, b = got.series(name), ref.series(name)
            assert np.abs(a - b).max() <= 1e-12 * float(np.abs(b).max()), name
            differing += int((a != b).sum())
        assert float(np.abs(ref.dtheta).max()) > 0.1  # the motor slid (v_s = 0.05 rad/s)
    assert differing > 0  # the relaxed exp was used (its last bits are not libm's)


def test_a_diverging_run_stops_alone_in_the_relaxed_mode_too():
    runs = _moving_runs(6)
    runs[4] = {**runs[4], "controllers": MotorPD(Kc=50.0, Kd=5000.0, rate_hz=500.0)}
    res = simulate_batch(runs, DURATION, log_every=5, threads=1, exact=False)
    assert res.diverged.tolist() == [i == 4 for i in range(6)]
    alone = _alone(runs[4], log_every=5)
    assert alone.diverged and res[4].t_diverged == alone.t_diverged
    for i in (0, 1, 2, 3, 5):
        assert len(res[i]) == len(_alone(runs[i], log_every=5))


def test_a_batch_that_is_not_a_multiple_of_the_lanes_and_static_friction():
    # 5 runs: one lane group of 4 and one padded group; Stribeck (static) friction.
    runs = [{"robot": _testbed(B=2.0 + 0.2 * i, kind="stribeck"), "seed": i} for i in range(5)]
    common = {"controllers": MotorPD(Kc=50.0, Kd=5.0, rate_hz=1000.0), "reference": Step(0.05)}
    res = simulate_batch(runs, DURATION, log_every=3, **common)
    assert all(res.vectorised)
    for run, got in zip(runs, res):
        _assert_identical(got, _alone({**common, **run}, log_every=3))


def test_lanes_of_two_independent_joints_are_bit_identical():
    # two inertia links (a decoupled link: in lanes, by the n-joint lane code, not the
    # one-joint one), each with its own LuGre motor and a load on joint 1 only
    def robot(i):
        fr = Friction.lugre(f_c=10.0 + i, f_s=13.0 + i, v_s=0.05, sigma0=5e3, sigma1=50.0)
        return FlexibleJointRobot(
            InertiaLinks((0.8 + 0.1 * i, 1.3)), Drive(B=2.0 + 0.1 * i, K=2e4, D=18.9), fr
        )

    runs = [
        {
            "robot": robot(i),
            "reference": [Sine(0.2, 2.0 + i), Step(-0.1)],
            "external_torque_link": {1: Pulse(amplitude=5.0, t_on=0.1, t_off=0.3, ramp=0.05)},
            "seed": i,
        }
        for i in range(5)
    ]
    common = {"controllers": MotorPD(Kc=60.0, Kd=6.0, rate_hz=500.0)}
    res = simulate_batch(runs, DURATION, log_every=6, threads=1, **common)
    assert all(res.vectorised)
    for run, got in zip(runs, res):
        _assert_identical(got, _alone({**common, **run}, log_every=6))
    assert float(np.abs(res[0].dtheta).max()) > 0.05  # past v_s: the Stribeck region


def test_open_loop_runs_without_controllers_sample_their_feedforward_every_step():
    # no blocks: the feed-forward torque is the motor torque, sampled at every physics
    # step (the lanes take it each step, not only on ticks); runs with a shared and with
    # their own torques, one of them with a state bound it leaves (stops alone)
    runs = [
        {
            "robot": _testbed(B=2.0 + 0.1 * i),
            "feedforward": Sine(20.0 + (i % 2) * 5.0, 1.5),
            "external_torque_link": Pulse(amplitude=4.0, t_on=0.1, t_off=0.3, ramp=0.05),
            "seed": i,
        }
        for i in range(6)
    ]
    runs[5] = {**runs[5], "state_bound": 0.02}
    common = {"controllers": ()}
    res = simulate_batch(runs, DURATION, log_every=4, threads=1, **common)
    assert all(res.vectorised)
    assert res.diverged.tolist() == [False] * 5 + [True]
    for run, got in zip(runs, res):
        _assert_identical(got, _alone({**common, **run}, log_every=4))
    assert float(np.abs(res[0].dtheta).max()) > 0.05


def test_plants_outside_the_lanes_run_per_run_in_the_batch_and_are_identical():
    arm = FlexibleJointRobot(
        PlanarArm2(), Drive(B=0.5, K=5e3, D=5.0), Friction.lugre(f_c=1.0, sigma0=1e3, sigma1=5.0)
    )
    runs = [{"robot": arm, "q0": [0.1 * i, 0.0], "seed": i} for i in range(3)]
    common = {"controllers": MotorPD(Kc=200.0, Kd=20.0, rate_hz=1000.0)}
    res = simulate_batch(runs, 0.3, log_every=4, **common)
    assert res.vectorised == (False, False, False)
    for run, got in zip(runs, res):
        _assert_identical(
            got,
            simulate(arm, common["controllers"], 0.3, log_every=4, q0=run["q0"], seed=run["seed"]),
        )
    # the semi-implicit integrator too (per run: only RK4 has lanes)
    tb = [{"robot": _testbed(B=2.0 + 0.3 * i)} for i in range(2)]
    res = simulate_batch(tb, 0.3, integrator="semi_implicit", **common)
    assert res.vectorised == (False, False)
    for run, got in zip(tb, res):
        _assert_identical(
            got, simulate(run["robot"], common["controllers"], 0.3, integrator="semi_implicit")
        )


def test_one_diverging_run_stops_alone_and_the_others_complete_identically():
    runs = _runs(8)
    # run 3 has a destabilising gain: a derivative gain far beyond what the 500 Hz loop
    # can hold (Kd T / B > 2) makes the sampled loop grow until the state leaves its bound
    runs[3] = {
        **runs[3],
        "controllers": MotorPD(Kc=50.0, Kd=5000.0, rate_hz=500.0),
        "reference": Step(0.1),
    }
    res = simulate_batch(runs, DURATION, log_every=5, threads=1)
    assert res.diverged.tolist() == [i == 3 for i in range(8)]
    assert np.isnan(res.t_diverged[[0, 1, 2, 4, 5, 6, 7]]).all()
    alone = _alone(runs[3], log_every=5)
    assert alone.diverged and res[3].t_diverged == alone.t_diverged < DURATION
    assert res[3].diverged_state == alone.diverged_state
    for run, got in zip(runs, res):
        _assert_identical(got, _alone(run, log_every=5))
    # the stacked array pads the diverged run with NaN after its last sample
    theta = res.array("theta")
    assert theta.shape == (8, len(res[0]), 1)
    assert np.isnan(theta[3, len(res[3]) :]).all() and not np.isnan(theta[0]).any()


def test_threads_and_batch_sizes_do_not_change_any_run():
    runs = _runs(6)
    one = simulate_batch(runs, 0.3, log_every=10, threads=1, batch_size=6)
    many = simulate_batch(runs, 0.3, log_every=10, threads=3, batch_size=2)
    for a, b in zip(one, many):
        _assert_identical(a, b)


def test_bad_input_is_one_line_naming_the_run_and_field():
    runs = [{"robot": _testbed()}, {"robot": _testbed(), "seed": -1}]
    with pytest.raises(ParameterError, match=r"^runs\[1\]\.seed: got -1, expected"):
        simulate_batch(runs, 0.1)
    with pytest.raises(ParameterError, match=r"^runs\[0\]\.h: got .*, expected one of robot"):
        simulate_batch([{"robot": _testbed(), "h": 1e-3}], 0.1)
    with pytest.raises(ParameterError, match=r"^runs\[0\]\.robot: got None, expected a Flex"):
        simulate_batch([{"seed": 1}], 0.1)
    with pytest.raises(ParameterError, match=r"^runs: got .*, expected at least one run"):
        simulate_batch([], 0.1)
    with pytest.raises(ParameterError, match=r"^runs: got .*, expected a sequence of mappings"):
        simulate_batch({"robot": _testbed()}, 0.1)
    with pytest.raises(ParameterError, match=r"^threads: got 0, expected"):
        simulate_batch([{"robot": _testbed()}], 0.1, threads=0)
    with pytest.raises(ParameterError, match=r"^duration: got -1"):
        simulate_batch([{"robot": _testbed()}], -1)
    with pytest.raises(ParameterError, match=r"^exact: got 'yes', expected True or False$"):
        simulate_batch([{"robot": _testbed()}], 0.1, exact="yes")
    with pytest.raises(ParameterError, match=r"^gain: got 3, expected no such argument"):
        simulate_batch([{"robot": _testbed()}], 0.1, gain=3)


def test_the_logs_of_a_batch_share_one_memory_budget(monkeypatch):
    runs = [{"robot": _testbed()} for _ in range(4)]
    one = simulate_batch(runs[:1], 0.1)[0]
    per_run = 8 * len(one) * (1 + 11 + len(one.signals))
    monkeypatch.setenv("FLEXJOINT_MAX_LOG_BYTES", str(3 * per_run))
    simulate_batch(runs[:3], 0.1)  # fits
    with pytest.raises(
        ParameterError, match=r"^runs: got 4, expected runs whose logs fit the memory budget of"
    ):
        simulate_batch(runs, 0.1)


def test_core_batch_refuses_runs_of_another_structure():
    from flexjoint import _core
    from flexjoint.sim.experiment import Experiment
    from flexjoint.sim.simulate import build_run

    def sim(h, log_every=1):
        return build_run(_testbed(), (), Experiment(duration=0.1, h=h, log_every=log_every)).sim

    a, b = sim(1e-4), sim(2e-4)
    with pytest.raises(ValueError, match=r"^runs\[1\]\.h: got 0.0002 s, expected the batch's h"):
        _core.BatchSimulator([a, b])
    with pytest.raises(ValueError, match=r"^runs\[1\]\.log_every: got 2, expected the batch's 1"):
        _core.BatchSimulator([a, sim(1e-4, 2)])
    with pytest.raises(ValueError, match=r"^runs\[1\]: the same simulator as runs\[0\]"):
        _core.BatchSimulator([a, a])


def test_every_lane_code_this_cpu_runs_gives_the_same_logs():
    # the AVX2 + FMA lane code (glibc's exp inline, up to four lane groups interleaved),
    # the AVX2 one and the x86-64 baseline: the same numbers, bit for bit, for 14 moving
    # runs (four lane groups) with PD and DOB controllers, noisy sensors and loads
    from flexjoint import _core

    def sims():
        return _native_sims(_moving_runs(14), 0.3, log_every=5)

    logs = {}
    for code in ("generic", "avx2", "avx2-fma"):
        try:
            batch = _core.BatchSimulator(sims(), lanes=code)
        except ValueError as e:
            assert str(e).startswith(f"lanes: got '{code}', expected one this CPU runs (")
            continue
        assert batch.lane_code == code and batch.vectorised
        logs[code] = batch.run(0.3)
    assert "generic" in logs
    best = _core.BatchSimulator(sims()).lane_code
    assert best in logs
    ref = logs["generic"]
    assert len({float(log["theta"][-1, 0]) for log in ref}) == 14  # the runs differ
    for code, got in logs.items():
        for a, b in zip(ref, got):
            for key in ("t", "q", "theta", "dtheta", "z", "tau_s", "tau_f", "u"):
                np.testing.assert_array_equal(a[key], b[key], err_msg=f"{code} {key}")
    with pytest.raises(ValueError, match=r"^lanes: got 'sse9', expected one this CPU runs"):
        _core.BatchSimulator(sims()[:1], lanes="sse9")


def test_to_parquet_round_trip_and_never_replaces_a_foreign_file(tmp_path):
    runs = _runs(3)
    res = simulate_batch(runs, 0.2, log_every=20)
    path = tmp_path / "batch.parquet"
    res.to_parquet(path)
    df = pd.read_parquet(path)
    assert df["run"].tolist() == [i for i, r in enumerate(res) for _ in range(len(r))]
    np.testing.assert_array_equal(df.loc[df.run == 2, "theta[0]"].to_numpy(), res[2].theta[:, 0])
    assert df.attrs["units"]["theta[0]"] == "rad"
    res.to_parquet(path)  # its own file: replaced
    foreign = tmp_path / "mine.parquet"
    foreign.write_bytes(b"someone else's data")
    with pytest.raises(ParameterError, match=r"^path: got .*mine.parquet"):
        res.to_parquet(foreign)
    assert foreign.read_bytes() == b"someone else's data"
    res.to_parquet(foreign, force=True)
    assert BATCH_MARK.encode() in foreign.read_bytes()[-65536:]
    with pytest.raises(ParameterError, match=r"^path: got .*x.csv"):
        res.to_parquet(tmp_path / "x.csv")


def test_python_controllers_run_in_the_batch_threads_and_match():
    from flexjoint.sim import PythonController

    def law(gain):
        def fn(bus):  # a motor PD written in Python (takes the GIL in the worker thread)
            bus.u = gain * (bus.q_d - bus.theta) - 5.0 * bus.dtheta

        return PythonController(fn=fn, rate_hz=500.0)

    runs = [
        {"robot": _testbed(B=2.0 + 0.2 * i), "controllers": law(40.0 + 10.0 * i)} for i in range(4)
    ]
    common = {"reference": Step(0.05)}
    res = simulate_batch(runs, 0.3, log_every=10, threads=2, batch_size=2, **common)
    for run, got in zip(runs, res):
        _assert_identical(
            got, simulate(run["robot"], run["controllers"], 0.3, log_every=10, **common)
        )
    assert len({float(r.theta[-1, 0]) for r in res}) == 4


# ------------------------------------------------- the 7-DOF Panda (RevoluteTree) in lanes
def _panda_runs(count=6, duration=0.1):
    """Le-Tien's controllers (1), (4), (5) on the Panda FJR preset (LuGre friction, torque
    limits), different seeds and sensor noise, a load on some runs: the letien-7dof sweep's
    batches."""
    from flexjoint.models.presets import PANDA_READY, panda_fjr
    from flexjoint.models.signals import Quintic
    from flexjoint.sim.controllers import letien_controller

    robot = panda_fjr()
    ctl = {
        n: letien_controller(n, robot, Kq="auto", Lambda=5.0, lugre_scale=0.7)
        if n < 5
        else letien_controller(n, robot, Kq="auto", Lambda=5.0)
        for n in (1, 4, 5)
    }
    ref = [Quintic(0.0, 0.08, y, y + 0.3 * (-1) ** j) for j, y in enumerate(PANDA_READY)]
    runs = []
    for i in range(count):
        run = {
            "robot": robot,
            "controllers": ctl[(1, 4, 5)[i % 3]],
            "seed": 7 + i,
            "sensors": Sensors(theta_noise=1e-6 * (i % 2), tau_noise=0.02),
            "reference": ref,
            "q0": list(PANDA_READY),
        }
        if i % 2 == 0:  # a load on the wrist while it moves
            run["external_torque_link"] = {5: Pulse(amplitude=2.0, t_on=0.02, t_off=0.06)}
        runs.append(run)
    return runs, dict(h=1.0 / 12000.0, log_every=12)


def test_panda_runs_step_in_simd_lanes_bit_identical_to_one_at_a_time():
    runs, common = _panda_runs(6)
    res = simulate_batch(runs, 0.1, threads=1, batch_size=6, **common)
    assert res.vectorised == (True,) * 6
    finals = set()
    for run, got in zip(runs, res):
        assert not got.diverged
        _assert_identical(got, _alone(run, 0.1, **common))
        finals.add(float(got.q[-1, 5]))
    assert len(finals) == 6  # the runs differ
    # every lane code this CPU runs gives those bits too
    from flexjoint import _core

    def sims():
        return _native_sims(runs[:5], 0.1, **common)  # two lane groups, the second padded

    for code in ("generic", "avx2", "avx2-fma"):
        try:
            batch = _core.BatchSimulator(sims(), lanes=code)
        except ValueError:
            continue
        assert batch.vectorised
        for log, want in zip(batch.run(0.1), res):
            for key in ("q", "dq", "theta", "dtheta", "z", "tau_s", "u"):
                np.testing.assert_array_equal(log[key], getattr(want, key), err_msg=f"{code} {key}")


def test_panda_lanes_hold_different_robots_of_one_shape_and_fall_back_for_another():
    import dataclasses

    from flexjoint.models import UrdfRobot

    runs, common = _panda_runs(4)
    panda = runs[0]["robot"]
    tilted = dataclasses.replace(
        panda,
        links=dataclasses.replace(panda.links, gravity_vector=(0.6, -0.3, -9.78)),
        drives=[dataclasses.replace(d, K=d.K * 1.1) for d in panda.drives],
    )
    runs[1] = {**runs[1], "robot": tilted}
    res = simulate_batch(runs, 0.06, threads=1, **common)
    assert res.vectorised == (True,) * 4  # one tree shape: one lane group
    for run, got in zip(runs, res):
        _assert_identical(got, _alone(run, 0.06, **common))
    # Pinocchio's ABA is no RevoluteTree: that batch steps its plants per run
    aba = dataclasses.replace(panda, links=dataclasses.replace(panda.links, dynamics="pinocchio"))
    assert isinstance(aba.links, UrdfRobot)
    runs[2] = {**runs[2], "robot": aba}
    res = simulate_batch(runs, 0.06, threads=1, **common)
    assert res.vectorised == (False,) * 4
    for run, got in zip(runs, res):
        _assert_identical(got, _alone(run, 0.06, **common))
