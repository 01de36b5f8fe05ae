"""Benchmark 3: flexjoint against MuJoCo on the same 7-DOF flexible-joint Panda.

The MuJoCo model is built the way MuJoCo users build a flexible-joint arm: the 7 arm
links of the Panda URDF (hand and fingers fused into link 7, exactly as the reduced
Pinocchio model that flexjoint uses), contacts and joint limits off; for each joint a
rotor body on the parent link at the joint frame, hinged about the same axis, with a
tiny mass (1e-7 kg, 1e-10 kg m^2) and ``armature`` = the reflected motor inertia B,
coupled to the link by a ``<tendon><fixed>`` of stiffness K and damping D with the
coefficients +1 (rotor) and -1 (link), so the tendon force is
``tau_s = K (theta - q) + D (dtheta - dq)``; a motor actuator drives the rotor joint.

Friction must be the same in both simulators.  MuJoCo has no LuGre model
(``frictionloss`` is a dry-friction constraint, not LuGre), so the comparison uses the
one friction both represent exactly: viscous motor friction, ``damping`` = f_v of
Table II on the rotor joints (``Friction.viscous(f_v)`` in flexjoint).

Scenario: links at the ready pose Q0, springs relaxed (theta0 = q0), every link and
motor launched at 1 rad/s (alternating signs), constant motor torque g(Q0): the arm swings
through a large, coupled, nonlinear motion (Coriolis, gravity) that the motor friction
brakes, while the springs wind up and the 7 joint modes ring (damped by D).  Accuracy is the largest link-angle error over the run,
sampled every 10 ms, against a reference from flexjoint RK4 at h = 1e-5 s (MuJoCo's RK4
at 1e-5 s is checked against the same reference).
"""

from __future__ import annotations

import math
import time

import numpy as np

from flexjoint.bench._common import median, progress
from flexjoint.bench.panda import Q0, B, D, K

ROTOR_MASS = 1e-7  #: [kg]
ROTOR_INERTIA = 1e-10  #: [kg m^2]
TOL = 1e-4  #: accuracy: max link-angle error [rad]
SAMPLE_HZ = 100  #: comparison grid [Hz] (every 10 ms)
H_REF = 1e-5  #: reference step [s]
#: candidate physics rates [Hz] (h = 1 / rate): steps of about 19 % (2^(1/4)), rounded to
#: multiples of SAMPLE_HZ, from 400 Hz to 100 kHz
RATES = tuple(sorted({int(round(400 * 2 ** (k / 4) / SAMPLE_HZ)) * SAMPLE_HZ for k in range(33)}))
PAIRS = (
    ("flexjoint", "rk4"),
    ("flexjoint", "semi_implicit"),
    ("mujoco", "Euler"),
    ("mujoco", "implicitfast"),
    ("mujoco", "RK4"),
)


def import_mujoco():
    """The ``mujoco`` module, or None with the reason (it is an optional dependency)."""
    try:
        import mujoco  # noqa: F401
    except Exception as e:  # pragma: no cover - depends on the environment
        return None, f"mujoco not importable: {e}"
    return mujoco, ""


def _viscous():
    from flexjoint.models import Friction

    return [Friction.letien(j + 1).f_v for j in range(7)]


def robot():
    from flexjoint.bench.panda import robot as panda_robot

    return panda_robot("viscous")


def reduced_pinocchio_model():
    """The Panda's 7-DOF arm in Pinocchio (fingers locked at 0, fused into link 7)."""
    import pinocchio as pin

    from flexjoint.models import panda_urdf_path

    full = pin.buildModelFromUrdf(str(panda_urdf_path()))
    lock = [full.getJointId(n) for n in full.names[1:] if "finger" in n]
    return pin.buildReducedModel(full, lock, pin.neutral(full))


def _fmt(v) -> str:
    return " ".join(repr(float(x)) for x in np.atleast_1d(v))


def mjcf(integrator: str = "RK4", timestep: float = 1e-4) -> str:
    """MJCF text of the flexible-joint Panda (see the module docstring)."""
    import pinocchio as pin

    model = reduced_pinocchio_model()
    fv = _viscous()
    assert model.nv == 7
    g = model.gravity.linear

    def body(i: int, indent: str) -> str:
        M = model.jointPlacements[i]
        quat = pin.Quaternion(M.rotation)  # x y z w
        pos, q = M.translation, (quat.w, quat.x, quat.y, quat.z)
        I = model.inertias[i]
        c = I.inertia
        axis = "0 0 1"
        assert model.joints[i].shortname() == "JointModelRZ"
        lines = [
            f'{indent}<body name="rotor{i}" pos="{_fmt(pos)}" quat="{_fmt(q)}">',
            f'{indent}  <inertial pos="0 0 0" mass="{ROTOR_MASS!r}" '
            f'diaginertia="{ROTOR_INERTIA!r} {ROTOR_INERTIA!r} {ROTOR_INERTIA!r}"/>',
            f'{indent}  <joint name="r{i}" type="hinge" axis="{axis}" armature="{float(B[i - 1])!r}" '
            f'damping="{float(fv[i - 1])!r}"/>',
            f"{indent}</body>",
            f'{indent}<body name="link{i}" pos="{_fmt(pos)}" quat="{_fmt(q)}">',
            f'{indent}  <inertial pos="{_fmt(I.lever)}" mass="{float(I.mass)!r}" '
            f'fullinertia="{_fmt([c[0, 0], c[1, 1], c[2, 2], c[0, 1], c[0, 2], c[1, 2]])}"/>',
            f'{indent}  <joint name="j{i}" type="hinge" axis="{axis}"/>',
        ]
        if i < 7:
            lines.append(body(i + 1, indent + "  "))
        lines.append(f"{indent}</body>")
        return "\n".join(lines)

    tendons = "\n".join(
        f'    <fixed name="s{i}" stiffness="{K!r}" damping="{D!r}" springlength="0">'
        f'<joint joint="r{i}" coef="1"/><joint joint="j{i}" coef="-1"/></fixed>'
        for i in range(1, 8)
    )
    motors = "\n".join(f'    <motor name="m{i}" joint="r{i}" gear="1"/>' for i in range(1, 8))
    return f"""<mujoco model="panda_flexible_joints">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{timestep!r}" integrator="{integrator}" gravity="{_fmt(g)}">
    <flag contact="disable" limit="disable" autoreset="disable"/>
  </option>
  <worldbody>
{body(1, "    ")}
  </worldbody>
  <tendon>
{tendons}
  </tendon>
  <actuator>
{motors}
  </actuator>
</mujoco>
"""


class MujocoArm:
    """A compiled MuJoCo model with index maps (link and rotor joints)."""

    def __init__(self, integrator: str = "RK4", timestep: float = 1e-4):
        import mujoco

        self.mj = mujoco
        self.model = mujoco.MjModel.from_xml_string(mjcf(integrator, timestep))
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.qj = np.array([m.joint(f"j{i}").qposadr[0] for i in range(1, 8)])
        self.qr = np.array([m.joint(f"r{i}").qposadr[0] for i in range(1, 8)])
        self.vj = np.array([m.joint(f"j{i}").dofadr[0] for i in range(1, 8)])
        self.vr = np.array([m.joint(f"r{i}").dofadr[0] for i in range(1, 8)])

    def set_state(self, q, dq, theta, dtheta, ctrl):
        d = self.data
        self.mj.mj_resetData(self.model, d)
        d.qpos[self.qj] = q
        d.qpos[self.qr] = theta
        d.qvel[self.vj] = dq
        d.qvel[self.vr] = dtheta
        d.ctrl[:] = ctrl
        self.mj.mj_forward(self.model, d)

    def warnings(self) -> int:
        """Number of warnings MuJoCo raised (instability, bad qacc, ...)."""
        return int(sum(w.number for w in self.data.warning))


def dynamics_agreement(q=None, dq=None) -> dict:
    """Compare MuJoCo's and flexjoint's dynamics at one state: link mass matrix, link
    bias (C dq + g), rotor inertia, joint torque, and the full state derivative."""
    mujoco, why = import_mujoco()
    if mujoco is None:
        return {"skipped": why}
    rng = np.random.default_rng(1)
    q = Q0 + 0.3 * rng.standard_normal(7) if q is None else np.asarray(q, float)
    dq = 0.5 * rng.standard_normal(7) if dq is None else np.asarray(dq, float)
    theta = q + 0.01 * rng.standard_normal(7)
    dtheta = dq + 0.1 * rng.standard_normal(7)
    tau_m = 5.0 * rng.standard_normal(7)
    arm = MujocoArm()
    arm.set_state(q, dq, theta, dtheta, tau_m)
    m, d = arm.model, arm.data
    Mfull = np.zeros((m.nv, m.nv))
    _full_mass_matrix(mujoco, m, d, Mfull)
    rb = robot()
    link = rb.links.build()
    M = np.asarray(link.mass_matrix(q))
    bias = np.asarray(link.inverse_dynamics(q, dq, np.zeros(7)))
    Mj = Mfull[np.ix_(arm.vj, arm.vj)]
    Mr = Mfull[np.ix_(arm.vr, arm.vr)]
    # full derivative: flexjoint's plant vs MuJoCo's qacc (after mj_forward)
    from flexjoint.bench.panda import build_simulator

    sim, _ = build_simulator(rb, [], 1e-4, "rk4")
    x = np.concatenate([q, dq, theta, dtheta, np.zeros(7)])
    dx = np.asarray(sim.derivative(x, tau_m, np.zeros(7), np.zeros(7)))
    rel = lambda a, b: float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))  # noqa: E731
    return {
        "mass_matrix_rel": rel(Mj, M),
        "rotor_inertia_rel": rel(np.diag(Mr), np.asarray(B)),
        "bias_rel": rel(d.qfrc_bias[arm.vj], bias),
        "ddq_rel": rel(d.qacc[arm.vj], dx[7:14]),
        "ddtheta_rel": rel(d.qacc[arm.vr], dx[21:28]),
    }


def _full_mass_matrix(mujoco, m, d, dst) -> None:
    """Dense mass matrix: ``mj_fullM(m, d, dst)`` (mujoco 4; ``data.qM`` is gone) or the
    older ``mj_fullM(m, dst, d.qM)``."""
    if hasattr(d, "qM"):
        mujoco.mj_fullM(m, dst, d.qM)
    else:
        mujoco.mj_fullM(m, d, dst)


# --------------------------------------------------------------------------- scenario
V0 = 1.0 * np.array([1, -1, 1, -1, 1, -1, 1], float)  #: initial velocities [rad/s]


def scenario():
    """(q0, theta0, dq0 = dtheta0, constant motor torque) of the comparison."""
    rb = robot()
    g = rb.links.gravity(Q0)
    return Q0.copy(), Q0.copy(), V0.copy(), np.asarray(g, float)


def flexjoint_trajectory(rate: int, integrator: str, T: float):
    """Link angles on the 10 ms grid (incl. t = 0) from flexjoint at h = 1 / rate."""
    from flexjoint.bench.panda import build_simulator
    from flexjoint.models import Constant

    q0, th0, v0, tau = scenario()
    x0 = np.concatenate([q0, v0, th0, v0, np.zeros(7)])
    sim, _ = build_simulator(
        robot(),
        [],
        1.0 / rate,
        integrator,
        x0=x0,
        ext_motor=[Constant(float(v)) for v in tau],
        log_every=rate // SAMPLE_HZ,
    )
    d = sim.run(T)
    out = np.full((int(round(T * SAMPLE_HZ)) + 1, 7), np.nan)
    q = np.asarray(d["q"])[: out.shape[0]]
    out[: len(q)] = q
    return out


def mujoco_trajectory(rate: int, integrator: str, T: float):
    """Link angles on the 10 ms grid from MuJoCo at h = 1 / rate, and the warning count."""
    q0, th0, v0, tau = scenario()
    arm = MujocoArm(integrator, 1.0 / rate)
    arm.set_state(q0, v0, th0, v0, tau)
    n = int(round(T * SAMPLE_HZ))
    out = np.full((n + 1, 7), np.nan)
    out[0] = arm.data.qpos[arm.qj]
    per = rate // SAMPLE_HZ
    for k in range(1, n + 1):
        arm.mj.mj_step(arm.model, arm.data, nstep=per)
        out[k] = arm.data.qpos[arm.qj]
    return out, arm.warnings()


def error(traj, ref) -> float:
    e = np.max(np.abs(traj - ref))
    return float(e) if np.isfinite(e) else math.inf


def find_steps(T: float, ref, progress_label: str = "") -> dict:
    """For each simulator/integrator pair the largest step (smallest rate in RATES)
    whose trajectory stays within TOL of the reference (and, for MuJoCo, raises no
    warning).  Rates are tried from the coarsest; the first that passes is taken."""
    found = {}
    for sim, integ in PAIRS:
        best = None
        for rate in RATES:
            if sim == "flexjoint":
                traj, warn = flexjoint_trajectory(rate, integ, T), 0
            else:
                traj, warn = mujoco_trajectory(rate, integ, T)
            err = error(traj, ref)
            if err <= TOL and warn == 0:
                best = {"rate_hz": rate, "h_s": 1.0 / rate, "error_rad": err}
                break
        found[f"{sim}_{integ}"] = best
        progress(
            f"mujoco comparison: {sim} {integ}: largest step "
            + (f"{best['h_s']:.3g} s (error {best['error_rad']:.2g} rad)" if best else "none")
        )
    return found


def throughput(sim: str, integ: str, rate: int, T: float, repeats: int) -> float:
    """Simulated seconds per wall second at h = 1 / rate, without logging: flexjoint's
    native step loop; MuJoCo's ``mj_step(m, d, nstep)`` (its fastest loop, in C)."""
    q0, th0, v0, tau = scenario()
    steps = int(round(T * rate))
    walls = []
    if sim == "flexjoint":
        from flexjoint.bench.panda import build_simulator
        from flexjoint.models import Constant

        x0 = np.concatenate([q0, v0, th0, v0, np.zeros(7)])
        s, _ = build_simulator(
            robot(), [], 1.0 / rate, integ, x0=x0, ext_motor=[Constant(float(v)) for v in tau]
        )
        s.time_steps(min(steps, 1000))
        for _ in range(repeats):
            walls.append(s.time_steps(steps))
    else:
        arm = MujocoArm(integ, 1.0 / rate)
        for _ in range(repeats + 1):
            arm.set_state(q0, v0, th0, v0, tau)
            t0 = time.perf_counter()
            arm.mj.mj_step(arm.model, arm.data, nstep=steps)
            walls.append(time.perf_counter() - t0)
            if arm.warnings() or not np.all(np.isfinite(arm.data.qpos)):
                raise RuntimeError(f"MuJoCo {integ} at h = {1.0 / rate:g} s raised warnings")
        walls = walls[1:]
    return T / median(walls)


def bench(quick: bool = False, repeats: int = 5) -> dict:
    """The comparison at equal accuracy, and at the same step h = 1e-4 s."""
    mujoco, why = import_mujoco()
    if mujoco is None:
        return {"mujoco_speedup": None, "mujoco_speedup_same_step": None, "mujoco_reason": why}
    # the step search drives MuJoCo into instabilities on purpose: count its warnings
    # instead of letting its default handler print them
    warned: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda msg: warned.append(str(msg)))
    try:
        out = _bench(mujoco, quick, repeats)
    finally:
        mujoco.set_mju_user_warning(previous)
    out["mujoco_warnings"] = len(warned)
    return out


def _bench(mujoco, quick: bool, repeats: int) -> dict:
    T = 0.2 if quick else 1.0
    T_time = 0.2 if quick else 2.0
    reps = 2 if quick else repeats
    out: dict = {
        "mujoco_version": mujoco.__version__,
        "mujoco_accuracy_tol_rad": TOL,
        "mujoco_accuracy_window_s": T,
        "mujoco_friction": "viscous (rotor damping = f_v)",
    }
    out["mujoco_dynamics_agreement"] = dynamics_agreement()
    progress(f"mujoco comparison: reference flexjoint rk4 h = {H_REF:g} s over {T:g} s")
    ref = flexjoint_trajectory(int(round(1 / H_REF)), "rk4", T)
    mj_ref, warn = mujoco_trajectory(int(round(1 / H_REF)), "RK4", T)
    out["mujoco_rk4_fine_vs_reference_rad"] = error(mj_ref, ref)
    out["mujoco_rk4_fine_warnings"] = warn
    out["mujoco_motion_amplitude_rad"] = float(np.max(np.abs(ref - ref[0])))
    found = find_steps(T, ref)
    out["mujoco_steps"] = found
    tp: dict[str, float | None] = {}
    for key, best in found.items():
        if best is None:
            tp[key] = None
            continue
        sim, integ = key.split("_", 1)
        tp[key] = throughput(sim, integ, best["rate_hz"], T_time, reps)
    out["mujoco_throughput_sim_s_per_wall_s"] = tp
    measured = {k: v for k, v in tp.items() if v}  # the configurations that ran (in order)
    fj = [v for k, v in measured.items() if k.startswith("flexjoint")]
    mj = [v for k, v in measured.items() if k.startswith("mujoco")]
    best_fj = max(fj) if fj else None
    best_mj = max(mj) if mj else None
    out["mujoco_best_flexjoint"] = max(
        (k for k in measured if k.startswith("flexjoint")), key=measured.__getitem__, default=None
    )
    out["mujoco_best_mujoco"] = max(
        (k for k in measured if k.startswith("mujoco")), key=measured.__getitem__, default=None
    )
    out["mujoco_speedup_unpaired"] = best_fj / best_mj if best_fj and best_mj else None
    # The headline ratio from interleaved rounds (flexjoint, MuJoCo, flexjoint, ...) of
    # the two winners, one ratio per round, the median reported: a drift of the shared
    # machine's speed hits both sides of each ratio alike.
    kf, km = out["mujoco_best_flexjoint"], out["mujoco_best_mujoco"]
    if kf and km:
        ratios = []
        for _ in range(reps if quick else 2 * reps + 1):
            sim_f, integ_f = kf.split("_", 1)
            sim_m, integ_m = km.split("_", 1)
            a = throughput(sim_f, integ_f, found[kf]["rate_hz"], T_time, 1)
            b = throughput(sim_m, integ_m, found[km]["rate_hz"], T_time, 1)
            ratios.append(a / b)
        out["mujoco_speedup_rounds"] = ratios
        out["mujoco_speedup"] = median(ratios)
    else:
        out["mujoco_speedup"] = None
    # the same step for all, regardless of accuracy
    same = {}
    for sim, integ in PAIRS:
        same[f"{sim}_{integ}"] = throughput(sim, integ, 10000, T_time, reps)
    out["mujoco_same_step_throughput"] = same
    out["mujoco_speedup_same_step"] = same["flexjoint_semi_implicit"] / same["mujoco_Euler"]
    out["mujoco_speedup_same_step_rk4"] = same["flexjoint_rk4"] / same["mujoco_RK4"]
    return out
