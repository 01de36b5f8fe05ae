"""Independent python-control references of the Kim & Chung loops on the linear 1-DOF FJR
(sampled at the block rate, plant discretised exactly by ZOH)."""

from __future__ import annotations

import control
import numpy as np

from flexjoint.design.realization import to_discrete_ss


def plant_1dof(B, K, D, J, fv, Ts):
    """Discrete FJR: states [q, dq, theta, dtheta], inputs [u, d_motor],
    outputs [theta, dtheta, tau_s]."""
    A = np.array(
        [
            [0, 1, 0, 0],
            [-K / J, -D / J, K / J, D / J],
            [0, 0, 0, 1],
            [K / B, D / B, -K / B, -(D + fv) / B],
        ],
        float,
    )
    Bm = np.array([[0, 0], [0, 0], [0, 0], [1 / B, 1 / B]], float)
    C = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [-K, -D, K, D]], float)
    P = control.ss(A, Bm, C, np.zeros((3, 2)))
    Pd = control.c2d(P, Ts, "zoh")
    return control.ss(
        Pd.A,
        Pd.B,
        Pd.C,
        Pd.D,
        Ts,
        inputs=["u", "d"],
        outputs=["theta", "dtheta", "tau_s"],
        name="plant",
    )


def pd_controller(Kc, Kd, Ts, r_factor=1.0):
    """u = r (-Kc (theta - r_ref) - Kd dtheta) + (1 - r) tau_s (r = 1: the motor PD)."""
    Dk = np.array([[-r_factor * Kc, -r_factor * Kd, 1.0 - r_factor, r_factor * Kc]])
    return control.ss(
        np.zeros((0, 0)),
        np.zeros((0, 4)),
        np.zeros((1, 0)),
        Dk,
        Ts,
        inputs=["theta", "dtheta", "tau_s", "r"],
        outputs=["u"],
        name="pd",
    )


def motor_dob_controller(Kc, Kd, Bn, Dn, c1, C0z, Ts, estimated=True):
    """The motor DOB around a motor PD as one discrete system.

    States [theta_n, dtheta_n, x_c]; inputs [theta, dtheta, tau_s, r]; outputs [u, e_n].
    The nominal model is discretised by python-control (ZOH), C0 realised by the design
    layer's to_discrete_ss.
    """
    Nm = control.c2d(
        control.ss([[0, 1], [0, -Dn / Bn]], [[0], [1 / Bn]], np.eye(2), np.zeros((2, 1))), Ts, "zoh"
    )
    An, bn = Nm.A, Nm.B[:, 0]
    Ac, Bc, Cc, Dc = (np.atleast_2d(m) for m in to_discrete_ss(C0z))
    nc = Ac.shape[0]
    nx = 2 + nc
    # tau_c = Lx x + Lw w  (w = [theta, dtheta, tau_s, r])
    Lx = np.zeros(nx)
    Lw = np.zeros(4)
    if estimated:
        Lx[:2] = [-Kc, -Kd]
    else:
        Lw[:2] = [-Kc, -Kd]
    Lw[3] = Kc
    # e = Ex x + Ew w,  de = Fx x + Fw w
    Ex = np.zeros(nx)
    Ex[0] = 1.0
    Ew = np.array([-1.0, 0, 0, 0])
    Fx = np.zeros(nx)
    Fx[1] = 1.0
    Fw = np.array([0, -1.0, 0, 0])
    Cx = np.zeros(nx)
    Cx[2:] = Cc.ravel()
    dc = float(Dc.ravel()[0])
    ux = Lx + Cx + dc * Ex + c1 * Fx
    uw = Lw + dc * Ew + c1 * Fw
    A = np.zeros((nx, nx))
    Bw = np.zeros((nx, 4))
    # nominal: xn+ = An xn + bn (tau_c - tau_s)
    A[:2, :] += np.outer(bn, Lx)
    A[:2, :2] += An
    Bw[:2, :] = np.outer(bn, Lw - np.array([0, 0, 1.0, 0]))
    if nc:
        A[2:, :] += np.outer(Bc.ravel(), Ex)
        A[2:, 2:] += Ac
        Bw[2:, :] = np.outer(Bc.ravel(), Ew)
    C = np.vstack([ux, Ex])
    D = np.vstack([uw, Ew])
    return control.ss(
        A, Bw, C, D, Ts, inputs=["theta", "dtheta", "tau_s", "r"], outputs=["u", "e_n"], name="dob"
    )


def closed_loop_response(plant, ctrl, r, d, outputs=("theta", "u")):
    """Response of the interconnection to reference r[k] and motor disturbance d[k]."""
    cl = control.interconnect([plant, ctrl], inplist=["r", "d"], outlist=list(outputs))
    T = np.arange(len(r)) * plant.dt
    resp = control.forced_response(cl, T, np.vstack([r, d]))
    return np.atleast_2d(resp.outputs)
