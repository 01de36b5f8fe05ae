"""Closed loop: the shipped scenario variants whose controller takes no outer set-point
(Kim & Chung, Lee & Jung) run with the generated code in the loop (the shared object
called through a PythonController, the bus flattened as the simulator adapter expects):
in double precision every logged series equals the native run bit for bit; the
single-precision run's deviation is measured (docs/export.md)."""

from __future__ import annotations

import ctypes

import numpy as np
import pytest
from fj_export_helpers import SCENARIO_VARIANTS, Adapter, prefix_of, shared_object

from flexjoint.export.c import _default_ticks, generate_c, write_files
from flexjoint.export.vectors import BUS_FIELDS, bus_size, scenario_recording
from flexjoint.scenarios import build, load
from flexjoint.sim import PythonController, simulate

CASES = [(s, v) for s, v in SCENARIO_VARIANTS if s.startswith(("kim", "leejung"))]
#: max |x_float - x_native| / max(1, max |x_native|) over theta, q and u (measured: at
#: most 7.3e-3, the stick-slip limit cycle of kim2014-feedback measured-31)
FLOAT_CLOSED_LOOP_BOUND = 0.02


def _run(sc, variant, controllers):
    var = sc.model.variants[sc.variants.index(variant)]
    m = sc.model
    sig = build.signals(sc, var)
    sens, delay = build.sensors(sc, var)
    q0, theta0 = build.initial_state(sc)
    return simulate(
        build.robot(sc),
        controllers,
        m.duration,
        h=m.h,
        integrator=m.integrator,
        reference=sig["reference"],
        external_torque_link=sig["external_torque_link"],
        external_torque_motor=sig["external_torque_motor"],
        feedforward=sig["feedforward"],
        sensors=sens,
        sensor_delay=delay,
        q0=q0,
        theta0=theta0,
        log_every=m.log_every,
        seed=var.seed if var.seed is not None else m.seed,
    )


def _generated(lib: Adapter, n: int, rate_hz: float):
    bus = np.zeros(bus_size(n))
    u = np.zeros(n)
    dp = ctypes.POINTER(ctypes.c_double)
    bus_p, u_p = bus.ctypes.data_as(dp), u.ctypes.data_as(dp)
    lib._init(lib.state)
    names = BUS_FIELDS[:9]  # measurements and reference; no outer set-point

    def fn(b):
        bus[0] = b.t
        for k, f in enumerate(names):
            bus[1 + k * n : 1 + (k + 1) * n] = getattr(b, f)
        lib._step(lib.state, bus_p, u_p)
        b.u = u

    return PythonController(fn=fn, rate_hz=rate_hz, name="generated")


@pytest.mark.parametrize(("scenario", "variant"), CASES, ids=[f"{s}:{v}" for s, v in CASES])
def test_closed_loop_with_the_generated_code(tmp_path, scenario, variant):
    sc = load(scenario)
    blocks, robot, rec = scenario_recording(sc, variant, ticks=_default_ticks(sc.n), excite=True)
    assert len(blocks) == 1
    native = _run(sc, variant, blocks)
    worst = {}
    for precision in ("double", "float"):
        prefix = prefix_of(scenario, variant)
        gen = generate_c(blocks, robot, precision=precision, prefix=prefix, recording=rec)
        write_files(gen.files, tmp_path / precision)
        lib = Adapter(
            shared_object(tmp_path / precision / f"{prefix}.c", tmp_path / precision), prefix
        )
        res = _run(sc, variant, [_generated(lib, robot.n, float(blocks[0].rate_hz))])
        assert len(res) == len(native) and not res.diverged
        if precision == "double":
            for k in ("theta", "dtheta", "q", "dq", "tau_s", "u"):
                assert np.array_equal(getattr(res, k), getattr(native, k)), k
        worst[precision] = max(
            float(
                np.max(
                    np.abs(getattr(res, k) - getattr(native, k))
                    / np.maximum(1.0, np.max(np.abs(getattr(native, k)), axis=0))
                )
            )
            for k in ("theta", "q", "u")
        )
    print(f"{scenario}:{variant}: closed loop, float deviation {worst['float']:.3g}")
    assert worst["double"] == 0.0
    assert worst["float"] <= FLOAT_CLOSED_LOOP_BOUND
