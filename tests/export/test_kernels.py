"""One law, one source: the generated C embeds the core's control-law kernels
(cpp/kernels) verbatim, the kernels build alone as strict C99 in both precisions, and
their law and parameters are the documented ones."""

from __future__ import annotations

import math
import re
from pathlib import Path

import control
import numpy as np
import pytest
from fj_export_helpers import need

from flexjoint import _core
from flexjoint.export import toolchain
from flexjoint.export.c import generate_c
from flexjoint.export.kernels import KERNELS, kernel_dir
from flexjoint.models import Drive, FlexibleJointRobot, Friction, InertiaLinks
from flexjoint.sim.blocks import MotorPD
from flexjoint.sim.controllers import (
    CascadeInner,
    ClassicDOB,
    FrictionObserver,
    GravityCompPD,
    InertiaReshaping,
    LuGreCompensation,
    MotorDOB,
    MotorPID,
    StateFeedback,
)

ROBOT = FlexibleJointRobot(InertiaLinks((1.0,)), Drive(B=2.3, K=2e4))
LUGRE = Friction.lugre(f_c=12.0, f_s=14.0, v_s=0.05, f_l=0.05, f_v=0.5, sigma0=1e5, sigma1=300.0)
SOURCE_KERNELS = Path(__file__).resolve().parents[2] / "cpp" / "kernels"
PD = MotorPD(Kc=50.0, Kd=5.0, rate_hz=500.0)


def test_the_kernels_read_are_the_ones_the_core_compiles():
    assert kernel_dir() == SOURCE_KERNELS  # a checkout: CMake's include folder
    assert sorted(p.stem for p in SOURCE_KERNELS.glob("fj_*.h")) == sorted(KERNELS)


@pytest.mark.parametrize(
    ("controller", "kernel"),
    [
        (MotorDOB(inner=PD, Bn=2.3, Dn=0.01, order="3-2"), "fj_motor_dob"),
        (
            ClassicDOB(outer=PD, Pn=control.tf([1.0 / 2.3], [1.0, 0.0, 0.0]), Q="Q31", tau=0.02),
            "fj_classic_dob",
        ),
        (
            ClassicDOB(
                outer=PD,
                Pn=control.tf([1.0 / 2.3], [1.0, 0.0, 0.0]),
                Q="Q31",
                tau=0.02,
                realization="sos",
            ),
            "fj_classic_dob_sos",
        ),
        (MotorPD(Kc=50.0, Kd=5.0, track_velocity=True, rate_hz=500.0), "fj_motor_pd"),
        (GravityCompPD(Kc=50.0, Kd=5.0, rate_hz=500.0), "fj_gravity_pd"),
        (InertiaReshaping(inner=PD, B_theta=0.6), "fj_inertia_reshaping"),
        (MotorPID(KP=100.0, KI=10.0, KD=5.0, rate_hz=1000.0), "fj_motor_pid"),
        (CascadeInner(KI=10.0, rate_hz=1000.0), "fj_cascade_inner"),
        (
            StateFeedback(rate_hz=1000.0, friction=FrictionObserver(bandwidth_hz=20.0)),
            "fj_cascade_inner",
        ),
        (
            MotorPID(KP=100.0, KD=5.0, rate_hz=1000.0, friction=FrictionObserver()),
            "fj_friction_observer",
        ),
        (
            CascadeInner(KI=10.0, rate_hz=1000.0, friction=LuGreCompensation(friction=LUGRE)),
            "fj_friction",
        ),
    ],
)
@pytest.mark.parametrize("precision", ["double", "float"])
def test_generated_code_embeds_the_kernel_verbatim(controller, kernel, precision):
    code = generate_c(controller, ROBOT, prefix="ctl", ticks=64, precision=precision)
    c = code.files["ctl.c"]
    for k in ("fj_real", *KERNELS[kernel], kernel):
        text = (SOURCE_KERNELS / f"{k}.h").read_text(encoding="utf-8")
        assert c.count(text) == 1, k
    own = (SOURCE_KERNELS / f"{kernel}.h").read_text(encoding="utf-8")
    glue = c.split(own, 1)[1]
    functions = re.findall(r"FJ_INLINE \w+ (\w+)\(", own)
    assert any(re.search(rf"\b{f}\(&", glue) for f in functions)  # the glue calls it
    assert ("#define FJ_REAL_FLOAT 1" in c) is (precision == "float")
    assert "_eigen" not in c


_PROGRAM = r"""
#include <stdio.h>
#include "fj_classic_dob.h"
#include "fj_motor_dob.h"
int main(void)
{
    /* C0(z) = 0.5 / (1 - 0.25 z^-1): x+ = 0.25 x + u, y = 0.125 x + 0.5 u */
    static const fj_real A[1] = {FJ_C(0.25)}, B[1] = {FJ_C(1.0)}, C[1] = {FJ_C(0.125)};
    const fj_dss c0 = {1, A, B, C, FJ_C(0.5)};
    fj_real x[1] = {FJ_C(0.0)}, tmp[1];
    fj_motor_dob p;
    fj_motor_dob_state s;
    fj_motor_dob_out o;
    fj_motor_dob_configure(&p, 2.0, 0.0, 3.0, 0.0, 0.01);
    fj_motor_dob_start(&s, FJ_C(1.0), FJ_C(0.0));
    fj_motor_dob_step(&p, &c0, x, tmp, &s, FJ_C(0.75), FJ_C(0.5), FJ_C(1.0), FJ_C(2.0), &o);
    printf("%.9g %.9g %.9g %.9g %.9g\n", (double)o.u, (double)o.e_n, (double)o.tau_a,
           (double)s.th_n, (double)s.dth_n);
    return 0;
}
"""


def _run_alone(tmp_path, program: str, precision: str) -> str:
    """The output of ``program`` compiled against the kernels' source folder alone (the
    project's strict C99 flags of ``toolchain.compile_c``), in ``precision``."""
    need("gcc")
    src = tmp_path / "main.c"
    src.write_text(program)
    flags = ["-I", str(SOURCE_KERNELS)] + (["-DFJ_REAL_FLOAT"] if precision == "float" else [])
    exe = toolchain.compile_c("gcc", [src], tmp_path / "main", flags)
    return toolchain.run([exe]).stdout


@pytest.mark.parametrize("precision", ["double", "float"])
def test_kernels_build_alone_as_strict_c99_and_compute_the_law(tmp_path, precision):
    u, e_n, tau_a, th_n, dth_n = map(float, _run_alone(tmp_path, _PROGRAM, precision).split())
    # e_n = 1 - 0.75, de = 0 - 0.5, tau_a = 0.5 e_n + 3 de (C0's state 0), u = 2 + tau_a
    assert e_n == 0.25 and tau_a == 0.125 - 1.5 and u == 2.0 + tau_a
    # Dn = 0: double integrator 2 ddth = tau_c - ts = 1 over 0.01 s from rest at th 1
    assert dth_n == pytest.approx(0.01 / 2.0, rel=1e-6)
    assert th_n == pytest.approx(1.0 + 0.01**2 / 4.0, rel=1e-6)


@pytest.mark.parametrize(("Bn", "Dn", "Ts"), [(2.3, 0.01, 0.002), (0.5, 40.0, 1e-3)])
def test_motor_dob_kernel_has_the_exact_zoh_of_the_nominal_motor(Bn, Dn, Ts):
    k = _core.motor_dob_kernel(Bn, Dn, 5.0, 0.01, Ts)
    a = Dn / Bn
    one_minus_phi = -math.expm1(-a * Ts)  # 1 - e^{-a Ts} without cancellation
    # gth = (Ts - psi)/(a Bn) = Ts^2/Bn (1/2 - x/6 + x^2/24 - ...), x = a Ts
    x = a * Ts
    gth = Ts * Ts / Bn * sum((-x) ** k / math.factorial(k + 2) for k in range(30))
    assert k["phi"] == pytest.approx(math.exp(-a * Ts), rel=1e-14)
    assert k["psi"] == pytest.approx(one_minus_phi / a, rel=1e-14)
    assert k["gw"] == pytest.approx(one_minus_phi / a / Bn, rel=1e-14)
    assert k["gth"] == pytest.approx(gth, rel=1e-6)
    assert (k["c1"], k["eps"]) == (5.0, 0.01)
    z = _core.motor_dob_kernel(Bn, 0.0, 0.0, 0.0, Ts)  # the series branch (Dn = 0)
    assert (z["phi"], z["psi"]) == (1.0, Ts)
    assert z["gth"] == pytest.approx(Ts * Ts / (2 * Bn), rel=1e-15)


def test_filter_kernel_sums_c_x_in_its_documented_pairwise_order():
    # x = (1, 1, 1, 1, 1) after one step of u = 1 (A = 0, B = 1); C chosen so that the
    # order shows: left to right gives 2, the kernel's lanes (1 - 1e16) + (1e16 + 1) + 1
    # give 1
    C = np.array([1.0, 1e16, -1e16, 1.0, 1.0])
    f = _core.DiscreteSS(np.zeros((5, 5)), np.ones(5), C, 0.0)
    assert f.step(1.0) == 0.0
    assert f.step(0.0) == 1.0


_SOS_PROGRAM = r"""
#include <stdio.h>
#include "fj_classic_dob_sos.h"
int main(void)
{
    /* 0.5/(z - 0.5) in the delta operator d = z - 1: 0.5 (d + 1) / (d^2 + 1.5 d + 0.5) */
    static const fj_real c[5] = {FJ_C(0.0), FJ_C(0.5), FJ_C(0.5), FJ_C(1.5), FJ_C(0.5)};
    const fj_sos f = {1, c};
    const fj_classic_dob_sos dob = {{1, c}, {1, c}};
    fj_real s[2], ps[2], qs[2], d0, d1, u0, u1;
    int k;
    fj_sos_reset(&f, s);
    for (k = 0; k < 4; ++k) printf("%.9g ", (double)fj_sos_step(&f, s, k == 0 ? FJ_C(1.0) : FJ_C(0.0)));
    printf("%.9g\n", (double)fj_sos_feedthrough(&f));
    fj_sos_reset(&dob.pnq, ps);
    fj_sos_reset(&dob.q, qs);
    u0 = fj_classic_dob_sos_step(&dob, ps, qs, FJ_C(1.0), FJ_C(1.0), &d0);
    u1 = fj_classic_dob_sos_step(&dob, ps, qs, FJ_C(2.0), FJ_C(0.0), &d1);
    printf("%.9g %.9g %.9g %.9g\n", (double)u0, (double)d0, (double)u1, (double)d1);
    return 0;
}
"""


@pytest.mark.parametrize("precision", ["double", "float"])
def test_the_section_kernels_build_alone_and_compute_the_law(tmp_path, precision):
    first, second = _run_alone(tmp_path, _SOS_PROGRAM, precision).splitlines()
    # the impulse response of 0.5/(z - 0.5): 0, 0.5, 0.25, 0.125; no feedthrough
    assert list(map(float, first.split())) == [0.0, 0.5, 0.25, 0.125, 0.0]
    # tick 0: u = v - (Pn^-1 Q) y + Q_0 = 1 - 0 + 0, d_hat = 0; tick 1: (Pn^-1 Q) y = 0.5
    # (y[0] = 1 through the filter), Q_0 = 0.5 (u[0] = 1): u = 2 - 0.5 + 0.5, d_hat = 0
    assert list(map(float, second.split())) == [1.0, 0.0, 2.0, 0.0]


def test_each_exportable_kind_has_one_template_entry():
    """The glue of a kind is its entry templates/kinds/<kind>.c.j2 (the friction
    compensations have entries of their own; files starting with _ are shared pieces)."""
    from flexjoint.export import c as gen
    from flexjoint.export.ir import EXPORTABLE_KINDS

    kinds = Path(gen.__file__).parent / "templates" / "kinds"
    entries = {p.name[: -len(".c.j2")] for p in kinds.glob("*.c.j2") if not p.name.startswith("_")}
    assert entries == {*EXPORTABLE_KINDS, "lugre", "friction_observer"}
    shorts = [gen._kind(k).short for k in sorted(entries)]
    assert len(set(shorts)) == len(shorts)  # the tags of the generated names differ
    for k in sorted(entries):
        entry = gen._kind(k)
        assert entry.law and all(len(u) == 3 for u in entry.units), k
        assert callable(getattr(entry, "step", None) or getattr(entry, "pre", None)), k
