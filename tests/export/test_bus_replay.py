"""A recorded run with noisy sensors replayed into the generated C from the engine's
sampled-bus log (``log_sampled_bus``): Lee & Jung's one-wheel stick, every variant, its
own 1 mrad tilt and wheel-angle noise, the command of the generated double code against
the command the native block held, tick by tick."""

from __future__ import annotations

import platform

import numpy as np
import pytest
from fj_export_helpers import Adapter, deviation, prefix_of, shared_object

from flexjoint.export.c import generate_c, write_files
from flexjoint.export.vectors import BUS_FIELDS, Recording, bus_index, bus_size
from flexjoint.scenarios import build, load
from flexjoint.sim.blocks import period_steps
from flexjoint.sim.simulate import simulate

SCENARIO = "leejung-onewheel"
#: the bound test_equality.py holds the double code to (the exporter's own arithmetic
#: until the C kernels are shared with the core)
DOUBLE_RTOL = 1e-12


def _flat(bus: dict, n: int) -> np.ndarray:
    """The engine's sampled-bus log as flat buses (the generated adapter's layout)."""
    flat = np.zeros((bus["t"].shape[0], bus_size(n)))
    flat[:, 0] = bus["t"]
    for f in BUS_FIELDS:
        if f in bus:
            i0 = bus_index(f, 0, n)
            flat[:, i0 : i0 + n] = bus[f]
    return flat


@pytest.mark.parametrize("variant", load(SCENARIO).variants)
def test_a_noisy_run_replays_from_the_native_bus_log_into_the_generated_c(tmp_path, variant):
    sc = load(SCENARIO)
    var = sc.model.variants[sc.variants.index(variant)]
    blocks, robot = build.controllers(sc, var), build.robot(sc)
    h = sc.model.h
    res = simulate(robot, blocks, build.experiment(sc, var).replace(log_sampled_bus=True))
    bus, n = res.bus, robot.n
    assert bus["t"].shape[0] >= 1000 and np.max(np.abs(bus["u"])) > 0.1  # a real run
    # what the controller saw is not the true state: the scenario's sensor noise
    rows = np.searchsorted(res.t, bus["t"][: len(res.t)])
    keep = rows < len(res.t)
    seen = bus["theta"][: len(res.t)][keep]
    true = res.theta[rows[keep]]
    assert np.array_equal(res.t[rows[keep]], bus["t"][: len(res.t)][keep])
    assert not np.array_equal(seen, true) and np.max(np.abs(seen - true)) < 0.02
    target = blocks[-1]
    rec = Recording(
        bus=_flat(bus, n), u=bus["u"], period=period_steps(target.rate_hz, h, target.name) * h, h=h
    )
    prefix = prefix_of(SCENARIO, variant)
    gen = generate_c(blocks, robot, precision="double", prefix=prefix, recording=rec)
    write_files(gen.files, tmp_path)
    lib = Adapter(shared_object(tmp_path / f"{prefix}.c", tmp_path), prefix)
    u = lib.replay(rec.bus)
    worst = deviation(u, rec.u)
    print(
        f"{SCENARIO}:{variant}: {rec.ticks} ticks, double {worst:.3g}, "
        f"bit for bit: {np.array_equal(u, rec.u)}"
    )
    assert worst <= DOUBLE_RTOL
    if platform.machine() in ("x86_64", "AMD64"):
        # the same operations in the same order (no FMA contraction on x86-64 without
        # -march): the generated double code gives the native commands exactly
        assert np.array_equal(u, rec.u)


def test_the_recorder_keeps_the_target_ticks_of_the_bus_log():
    from flexjoint.errors import ParameterError
    from flexjoint.export.vectors import record
    from flexjoint.models import Drive, FlexibleJointRobot, InertiaLinks, Sensors
    from flexjoint.sim import MotorPD
    from flexjoint.sim.experiment import Experiment

    robot = FlexibleJointRobot(InertiaLinks((1.0,)), Drive(B=2.3, K=2e4, D=17.0))
    fast = MotorPD(Kc=1.0, Kd=0.1, rate_hz=2000.0)
    pd = MotorPD(Kc=50.0, Kd=5.0, rate_hz=1000.0)
    setup = Experiment(h=1e-4, sensors=Sensors(theta_noise=1e-3), sensor_delay=1, seed=4)
    rec = record([fast, pd], 1, robot, ticks=50, experiment=setup)
    # the 1 kHz block's ticks: every other row of the 2 kHz bus log, noisy and delayed
    assert np.array_equal(rec.bus[:, 0], (np.arange(50) * 10) * 1e-4)  # t = k h
    full = simulate(
        robot, [fast, pd], rec_setup(setup, robot, 50 * 1e-3).replace(log_sampled_bus=True)
    ).bus
    i = bus_index("theta", 0, 1)
    assert np.array_equal(rec.bus[:, i], full["theta"][:100:2, 0])
    assert np.array_equal(rec.u[:, 0], full["u"][:100:2, 0])
    with pytest.raises(ParameterError, match=r"^index: got 0, expected 1, the last block"):
        record([fast, pd], 0, robot, ticks=5, experiment=setup)


def rec_setup(setup, robot, duration):
    """The recorder's run of ``setup``: its duration and default excitation."""
    from flexjoint.export.vectors import excitation

    return setup.replace(duration=duration, reference=excitation(robot, duration))
