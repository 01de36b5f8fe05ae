"""The classic DOB with a binomial Q62 (six poles at one point near z = 1) in single
precision: in the balanced state space the generated float code's open-loop replay
diverges (its poles move with the sixth root of the rounding); in second-order sections
in the delta operator (realization "sos", cpp/kernels/fj_sos.h) it stays close to the
native double block.  In double both forms are the native block bit for bit."""

from __future__ import annotations

import warnings

import control
import numpy as np
import pytest
from fj_export_helpers import Adapter, deviation, need, shared_object

from flexjoint.design import q_from_spec
from flexjoint.export.c import generate_c, write_files
from flexjoint.export.vectors import record
from flexjoint.models import Drive, FlexibleJointRobot, InvertedStick
from flexjoint.sim.blocks import MotorPD
from flexjoint.sim.controllers import ClassicDOB
from flexjoint.sim.simulate import expand_controllers

warnings.filterwarnings("ignore", "An ill-conditioned matrix")  # balancing Q62
ONE_WHEEL = FlexibleJointRobot(InvertedStick(10.5, 58.5), Drive(B=0.01, K=1e5, D=44.0))
PN = control.tf([0.095], [1.0, 0.0, -5.57])
TICKS = 2000  # 20 s at 100 Hz


def _replay(tmp_path, realization: str, q: str) -> dict:
    spec = ClassicDOB(
        outer=MotorPD(Kc=70.0, Kd=10.0, rate_hz=100.0),
        Pn=PN,
        Q=q_from_spec(q, 0.2),
        method="zoh",
        output="theta",
        realization=realization,
    )
    blocks = expand_controllers(spec, ONE_WHEEL)
    rec = record(blocks, 0, ONE_WHEEL, ticks=TICKS)
    assert np.max(np.abs(rec.u)) > 1.0
    out = {}
    for precision in ("double", "float"):
        d = tmp_path / f"{realization}-{precision}"
        gen = generate_c(blocks, ONE_WHEEL, prefix="c", recording=rec, precision=precision)
        write_files(gen.files, d)
        lib = Adapter(shared_object(d / "c.c", d), "c")
        assert lib.state_size == gen.state_bytes
        out[precision] = lib.replay(rec.bus)
    out["native"] = rec.u
    return out


def test_q62_in_sections_stays_close_to_double_where_the_state_space_diverges(tmp_path):
    ss = _replay(tmp_path, "ss", "binomial:6,2")
    sos = _replay(tmp_path, "sos", "binomial:6,2")
    for run in (ss, sos):  # double: the native arithmetic
        assert np.array_equal(run["double"], run["native"])
    bad = deviation(ss["float"], ss["native"])
    good = deviation(sos["float"], sos["native"])
    assert not np.isfinite(bad) or bad > 1.0, bad  # the documented divergence
    assert good < 1e-3, good


@pytest.mark.parametrize("q", ["binomial:2,0", "binomial:3,1"])
def test_low_order_q_in_sections_is_as_close_as_the_state_space(tmp_path, q):
    ss = _replay(tmp_path, "ss", q)
    sos = _replay(tmp_path, "sos", q)
    assert np.array_equal(sos["double"], sos["native"])
    assert deviation(sos["float"], sos["native"]) < 1e-3
    assert deviation(ss["float"], ss["native"]) < 1e-3


def test_a_scenario_table_chooses_the_sections(tmp_path):
    """``realization = "sos"`` in a scenario's classic_dob table reaches the export: the
    generated float code runs the section kernel and its test vectors pass."""
    from flexjoint.export import toolchain
    from flexjoint.export.cli import main
    from flexjoint.scenarios.loader import data_dir

    text = (data_dir() / "leejung-onewheel.toml").read_text()
    assert text.count('method = "zoh"\n') >= 2
    toml = tmp_path / "lj-sos.toml"
    toml.write_text(text.replace('method = "zoh"\n', 'method = "zoh"\nrealization = "sos"\n'))
    out = tmp_path / "out"
    args = ["c", str(toml), "--variant", "dob-q31", "--precision", "float", "--out", str(out)]
    assert main([*args, "--prefix", "lj"]) == 0
    code = (out / "lj.c").read_text()
    # the sections' step is called; the state-space step is not (its kernel is embedded
    # only for the law both share, fj_classic_dob_law)
    assert "fj_classic_dob_sos_step(&par[i]" in code and "fj_classic_dob_step(&" not in code
    assert "fj_classic_dob_law(v, py, q0, fj_sos_feedthrough" in code
    assert "realization = sos" in (out / "lj.h").read_text()
    need("gcc")
    exe = toolchain.compile_c("gcc", [out / "lj.c", out / "lj_test.c"], tmp_path / "t", ["-O2"])
    r = toolchain.run([exe])
    assert r.returncode == 0 and "PASS" in r.stdout, r.stdout


def test_q62_float_in_the_closed_loop(tmp_path):
    """The float code in the engine's loop (CompiledController), 20 s of the one-wheel
    robot with a step and a 0.5 Hz disturbance: in the state space the robot falls (the
    run diverges); in sections it follows the native double block to 1e-5."""
    from flexjoint.errors import SimulationDiverged
    from flexjoint.models import Sine, Step
    from flexjoint.sim import CompiledController, simulate

    kw = dict(reference=Step(0.05), external_torque_link=Sine(5.0, 0.5))
    dev = {}
    for realization in ("ss", "sos"):
        spec = ClassicDOB(
            outer=MotorPD(Kc=70.0, Kd=10.0, rate_hz=100.0),
            Pn=PN,
            Q=q_from_spec("binomial:6,2", 0.2),
            method="zoh",
            output="theta",
            realization=realization,
        )
        native = simulate(ONE_WHEEL, spec, 20.0, **kw)
        d = tmp_path / realization
        gen = generate_c(spec, ONE_WHEEL, prefix="c", precision="float", ticks=100)
        write_files(gen.files, d)
        lib = str(shared_object(d / "c.c", d))
        compiled = CompiledController(library=lib, prefix="c", allow_native=True)
        try:
            res = simulate(ONE_WHEEL, [compiled], 20.0, **kw)
        except SimulationDiverged:
            dev[realization] = np.inf
            continue
        dev[realization] = max(
            float(np.max(np.abs(getattr(res, k) - getattr(native, k)) / peak))
            for k in ("theta", "q", "u")
            for peak in [np.maximum(1.0, np.max(np.abs(getattr(native, k)), axis=0))]
        )
    assert dev["ss"] == np.inf, dev  # measured: diverges at t = 7.5 s
    assert dev["sos"] < 1e-4, dev  # measured: 8.9e-6
