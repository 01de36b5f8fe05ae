"""CompiledController: the engine runs a C controller from a shared object through
function pointers (the interface of ``flexjoint export c``), tick for tick the same as
the native block, and refuses what it cannot run with a one-line error."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from fj_native import PREFIX, RATE_HZ, marker, marker_library
from flexjoint.errors import ParameterError
from flexjoint.models import Drive, FlexibleJointRobot, Friction, InertiaLinks, Pulse, Step
from flexjoint.sim import CompiledController, MotorPD, simulate
from flexjoint.sim.controllers import MotorDOB

# A motor PD written against the P_sim_* interface by hand: the same operations as the
# native MotorPD (cpp/src/motor_controllers.cpp), with the set-point fallback to q_d.
PD_C = r"""
#include <stddef.h>
#define N 2
typedef struct { double Kc[N], Kd[N]; double has_sp; long ticks; } pd_state_t;
size_t pd_sim_state_size(void) { return sizeof(pd_state_t); }
int pd_sim_n(void) { return N; }
double pd_sim_period(void) { return 0.002; }
void pd_sim_init(void *s) {
    pd_state_t *p = (pd_state_t *)s; int i;
    for (i = 0; i < N; ++i) { p->Kc[i] = 50.0; p->Kd[i] = 5.0; }
    p->ticks = 0;
}
void pd_sim_reset(void *s, const double *bus) { ((pd_state_t *)s)->has_sp = bus[1 + 14 * N]; }
void pd_sim_step(void *s, const double *bus, double *u) {
    pd_state_t *p = (pd_state_t *)s; int i;
    const double *theta = bus + 1, *dtheta = bus + 1 + N, *q_d = bus + 1 + 6 * N;
    const double *theta_d = bus + 1 + 9 * N;
    const double *th_d = bus[1 + 14 * N] != 0.0 ? theta_d : q_d;
    for (i = 0; i < N; ++i) u[i] = -p->Kc[i] * (theta[i] - th_d[i]) - p->Kd[i] * dtheta[i];
    p->ticks++;
}
"""


@pytest.fixture(scope="module")
def pd_library(tmp_path_factory):
    cc = shutil.which("gcc") or shutil.which("cc")
    assert cc, "a C compiler (gcc) is needed: scripts/setup.sh's machine has one"
    d = tmp_path_factory.mktemp("compiled")
    (d / "pd.c").write_text(PD_C)
    so = d / "libpd.so"
    subprocess.run(
        [
            cc,
            "-std=c99",
            "-O2",
            "-fPIC",
            "-shared",
            "-Wall",
            "-Werror",
            str(d / "pd.c"),
            "-o",
            str(so),
        ],
        check=True,
    )
    return so


def _robot():
    return FlexibleJointRobot(
        InertiaLinks((1.0, 0.5)),
        Drive(B=2.3, K=2e4, D=17.0),
        Friction.lugre(f_c=12.0, f_s=14.0, v_s=0.05, sigma0=5e3, sigma1=50.0, f_v=0.5),
    )


def _run(ctrl):
    return simulate(
        _robot(),
        ctrl,
        3.0,
        reference=[Step(0.2), Step(-0.1)],
        external_torque_link={0: Pulse(15.0, 1.0, 2.0, ramp=0.2)},
    )


def test_compiled_pd_equals_the_native_block(pd_library):
    native = _run(MotorPD(Kc=50.0, Kd=5.0, rate_hz=500.0))
    compiled = _run(CompiledController(library=str(pd_library), prefix="pd", allow_native=True))
    assert compiled.meta["blocks"] == ["compiled"]
    for k in ("theta", "dtheta", "q", "u", "tau_s"):
        a, b = getattr(native, k), getattr(compiled, k)
        np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12 * np.max(np.abs(a)))
    assert np.max(np.abs(native.theta[-1])) > 0.05  # it really moved


def test_compiled_rate_is_the_librarys(pd_library):
    c = CompiledController(library=str(pd_library), prefix="pd", allow_native=True)
    assert c.rate_hz == pytest.approx(500.0)
    with pytest.raises(ParameterError, match=r"compiled\.rate_hz: .*own rate 500 Hz"):
        CompiledController(library=str(pd_library), prefix="pd", rate_hz=1000.0, allow_native=True)
    # without the opt-in the rate is the library's, read when a run loads it
    lazy = CompiledController(library=str(pd_library), prefix="pd", rate_hz=1000.0)
    with pytest.raises(ParameterError, match=r"compiled\.rate_hz: .*own rate 500 Hz"):
        simulate(_robot(), lazy, 0.1, allow_native=True)


def test_compiled_bad_input(pd_library, tmp_path):
    with pytest.raises(ParameterError, match=r"compiled\.library: .*existing shared object"):
        CompiledController(library=str(tmp_path / "none.so"), prefix="pd")
    with pytest.raises(ParameterError, match=r"compiled\.library: .*pid_sim_\* functions"):
        CompiledController(library=str(pd_library), prefix="pid", allow_native=True)
    with pytest.raises(ParameterError, match=r"compiled\.library: .*pid_sim_\* functions"):
        simulate(
            _robot(),
            CompiledController(library=str(pd_library), prefix="pid"),
            0.1,
            allow_native=True,
        )
    with pytest.raises(ParameterError, match=r"compiled\.prefix"):
        CompiledController(library=str(pd_library), prefix="not an identifier")
    with pytest.raises(ParameterError, match=r"compiled\.reads"):
        CompiledController(library=str(pd_library), prefix="pd", reads=("torque",))
    one_joint = FlexibleJointRobot(InertiaLinks((1.0,)), Drive(B=2.3, K=2e4))
    with pytest.raises(ParameterError, match=r"built for 2 joints, expected 1"):
        simulate(
            one_joint,
            CompiledController(library=str(pd_library), prefix="pd"),
            0.1,
            allow_native=True,
        )


def test_compiled_needs_its_declared_setpoint(pd_library):
    c = CompiledController(library=str(pd_library), prefix="pd", reads=("tau_d",))
    with pytest.raises(ValueError, match="tau_d"):
        simulate(_robot(), c, 0.1, allow_native=True)


def test_scenario_library_path_is_relative_to_the_scenario_file(pd_library, tmp_path, monkeypatch):
    from flexjoint.scenarios import load, run

    folder = tmp_path / "study"
    folder.mkdir()
    shutil.copy(pd_library, folder / "libpd.so")
    (folder / "s.toml").write_text(
        'name = "compiled-pd"\ntitle = "t"\nduration = 1.0\n'
        '[robot]\nkind = "inertia"\nJ = [1.0, 0.5]\n[drive]\nB = 2.3\nK = 2e4\n'
        '[[signals.reference]]\nkind = "step"\namplitude = 0.1\n'
        '[[variants]]\nname = "c"\n[[variants.controllers]]\nkind = "compiled"\n'
        'library = "libpd.so"\nprefix = "pd"\n'
    )
    monkeypatch.chdir(tmp_path)  # not the scenario's folder
    res = run(load(str(folder / "s.toml")), allow_native=True).results["c"]
    assert res.meta["blocks"] == ["compiled"] and abs(res.theta[-1, 0]) > 0.05


# -- native code only on request --------------------------------------------------------
def test_the_library_is_loaded_only_with_the_opt_in(tmp_path):
    """A description, a wrapper around it and a refused run never load the library (its
    constructor would write the marker); allow_native=True loads it and runs."""
    so = marker_library(tmp_path)
    robot = FlexibleJointRobot(InertiaLinks((1.0,)), Drive(B=2.3, K=2e4))
    c = CompiledController(library=str(so), prefix=PREFIX)
    assert c.rate_hz is None and not c.allow_native
    dob = MotorDOB(
        inner=CompiledController(library=str(so), prefix=PREFIX, rate_hz=RATE_HZ),
        Bn=2.3,
        tau=0.01,
    )
    for ctrl, name in ((c, r"controllers\[0\] \(compiled\)"), (dob, r"controllers\[0\]\.inner")):
        with pytest.raises(
            ParameterError,
            match=name + r".*\.library: got '.*libmk\.so', "
            r"expected an explicit opt-in .*--allow-native.*allow_native=True",
        ):
            simulate(robot, ctrl, 0.1, reference=Step(0.1))
    with pytest.raises(ParameterError, match=r"compiled\.library: .*allow_native=True"):
        c.build(robot)
    with pytest.raises(ParameterError, match=r"controllers\[1\] \(compiled\)\.library: "):
        simulate(robot, [MotorPD(), c], 0.1)  # refused before anything is built or run
    assert not marker(so).exists()

    res = simulate(robot, dob, 0.5, reference=Step(0.1), allow_native=True)
    assert marker(so).exists()
    assert res.meta["rates_hz"] == [RATE_HZ] and abs(res.theta[-1, 0]) > 0.05


def test_opt_in_at_construction_reads_the_rate(tmp_path):
    so = marker_library(tmp_path)
    c = CompiledController(library=str(so), prefix=PREFIX, allow_native=True)
    assert marker(so).exists() and c.rate_hz == pytest.approx(RATE_HZ)
    robot = FlexibleJointRobot(InertiaLinks((1.0,)), Drive(B=2.3, K=2e4))
    assert simulate(robot, c, 0.1).meta["blocks"] == ["compiled"]  # no second opt-in
    with pytest.raises(ParameterError, match=r"allow_native: got 'yes', expected true or false"):
        simulate(robot, c, 0.1, allow_native="yes")


def test_a_table_cannot_opt_itself_in(pd_library):
    from flexjoint.sim.blocks import from_table

    with pytest.raises(ParameterError, match=r"controller\.allow_native: .*no such key"):
        from_table(
            {"kind": "compiled", "library": str(pd_library), "prefix": "pd", "allow_native": True}
        )
