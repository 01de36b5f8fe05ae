"""One discretisation path: ``flexjoint design dob --json`` prints the filters the blocks run.

For every Kim & Chung order the CLI's ``c1``, ``c_z`` and ``ss.c`` are those of
``MotorDOB(...).inner_controllers()``, and the core filter built from them
(``_ss_filter``, what ``MotorDOB.build`` hands to ``_core.MotorDOB``) runs the printed
recursion.  The same for the classic DOB's ``q_z``/``pn_inv_q_z`` against
``ClassicDOB(...).filters``.
"""

import argparse
import json

import numpy as np
import pytest

from flexjoint.design import C_METHODS, DOB_METHODS, KIM_ORDERS, cli
from flexjoint.design.qfilter import q_from_spec
from flexjoint.design.realization import coeffs_dict, to_discrete_ss
from flexjoint.sim import MotorPD
from flexjoint.sim.controllers.dob import ClassicDOB, MotorDOB, _ss_filter

BN, DN, TAU, TS = 2.3, 0.01, 0.01, 0.002


def run_json(argv, capsys):
    top = argparse.ArgumentParser(prog="flexjoint")
    cli.register(top.add_subparsers(dest="command"))
    args = top.parse_args(argv)
    rc = args.func(args)
    out = capsys.readouterr()
    assert rc == 0, out.err
    return json.loads(out.out)


def ss_dict(sysd):
    return dict(zip("ABCD", (m.tolist() for m in to_discrete_ss(sysd))))


def recursion(ss, u):
    A, B, C, D = (np.array(ss[k], dtype=float) for k in "ABCD")
    n = A.shape[0]
    x = np.zeros(n)
    y = np.empty(len(u))
    for k, uk in enumerate(u):
        y[k] = (C.reshape(1, n) @ x).item() + D.item() * uk if n else D.item() * uk
        if n:
            x = A @ x + B.ravel() * uk
    return y


def assert_core_runs(ss, sysd, allow_integrators):
    u = np.random.default_rng(0).standard_normal(200)
    core = _ss_filter(sysd, "filter", allow_integrators)
    y_core = np.asarray(core.filter(u))
    y_cli = recursion(ss, u)
    assert np.allclose(y_core, y_cli, rtol=1e-12, atol=1e-9 * max(1.0, np.max(np.abs(y_cli))))


@pytest.mark.parametrize("method", C_METHODS)
@pytest.mark.parametrize("order", KIM_ORDERS)
def test_motor_dob_runs_the_printed_inner_controller(order, method, capsys):
    data = run_json(
        [
            "design",
            "dob",
            "--num",
            "1",
            "--den",
            str(BN),
            str(DN),
            "0",
            "--q",
            f"kim:{order}",
            "--tau",
            str(TAU),
            "--ts",
            str(TS),
            "--method",
            method,
            "--json",
        ],
        capsys,
    )
    spec = MotorDOB(
        inner=MotorPD(Kc=50.0, Kd=5.0, rate_hz=1 / TS),
        Bn=BN,
        Dn=DN,
        order=order,
        tau=TAU,
        method=method,
    )
    ((c1, C0z),) = spec.inner_controllers()
    assert data["c1"] == c1 and data["c_z_method"] == method
    assert data["c_z"] == coeffs_dict(C0z)  # exact equality, not approx
    assert data["ss"]["c"] == ss_dict(C0z)
    assert_core_runs(data["ss"]["c"], C0z, allow_integrators=True)
    if order == "3-1":  # proper C: no derivative part
        assert c1 == 0.0
    else:
        assert c1 > 0.0


def test_motor_dob_exact_method_discretises_c0_by_backward_euler(capsys):
    data = run_json(
        [
            "design",
            "dob",
            "--num",
            "1",
            "--den",
            str(BN),
            str(DN),
            "0",
            "--q",
            "kim:3-2",
            "--tau",
            str(TAU),
            "--ts",
            str(TS),
            "--method",
            "exact",
            "--json",
        ],
        capsys,
    )
    spec = MotorDOB(
        inner=MotorPD(Kc=50.0, Kd=5.0, rate_hz=1 / TS),
        Bn=BN,
        Dn=DN,
        order="3-2",
        tau=TAU,
        method="backward_euler",
    )
    ((c1, C0z),) = spec.inner_controllers()
    assert data["c_z_method"] == "backward_euler"
    assert data["c1"] == c1 and data["c_z"] == coeffs_dict(C0z)


@pytest.mark.parametrize("order", KIM_ORDERS)
def test_qfilter_command_prints_the_same_inner_controller(order, capsys):
    argv = [
        "--q",
        f"kim:{order}",
        "--tau",
        str(TAU),
        "--ts",
        str(TS),
        "--method",
        "tustin",
        "--json",
    ]
    q = run_json(["design", "qfilter", "--bn", str(BN), "--dn", str(DN), *argv], capsys)
    d = run_json(["design", "dob", "--num", "1", "--den", str(BN), str(DN), "0", *argv], capsys)
    assert (q["c1"], q["c_z"], q["c_z_method"]) == (d["c1"], d["c_z"], d["c_z_method"])


ONEWHEEL = (["--num", "0.095", "--den", "1", "0", "-5.57"], [0.095], [1.0, 0.0, -5.57], 0.2)
FIRST_ORDER = (["--num", "2", "--den", "1", "3"], [2.0], [1.0, 3.0], 0.05)


@pytest.mark.parametrize("method", DOB_METHODS)
@pytest.mark.parametrize("q", ["Q20", "Q31", "butterworth:3"])
def test_classic_dob_runs_the_printed_filters(q, method, capsys):
    import control

    # "exact" on the one-wheel plant has a sampling zero at z = -1 (the block refuses it)
    plant = FIRST_ORDER if method == "exact" else ONEWHEEL
    argv, num, den, tau = plant
    data = run_json(
        [
            "design",
            "dob",
            *argv,
            "--q",
            q,
            "--tau",
            str(tau),
            "--ts",
            "0.01",
            "--method",
            method,
            "--json",
        ],
        capsys,
    )
    spec = ClassicDOB(
        outer=MotorPD(Kc=100.0, Kd=20.0, rate_hz=100.0),
        Pn=control.tf(num, den),
        Q=q_from_spec(q, tau),
        method=method,
    )
    pq, qz = spec.filters
    assert data["pn_inv_q_z"] == coeffs_dict(pq) and data["q_z"] == coeffs_dict(qz)
    assert data["ss"]["pn_inv_q"] == ss_dict(pq) and data["ss"]["q"] == ss_dict(qz)
    assert_core_runs(data["ss"]["pn_inv_q"], pq, allow_integrators=False)
    assert_core_runs(data["ss"]["q"], qz, allow_integrators=False)
