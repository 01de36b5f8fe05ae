"""Benchmark 2: the 7-DOF Franka Panda as a flexible-joint robot with LuGre friction.

Model: the Panda's 7 arm joints from the ``example-robot-data`` URDF (fingers locked),
gravity -9.81 m/s^2 along z, with the drives and LuGre friction of the project's preset
:func:`flexjoint.models.presets.panda_fjr` (the robot of the letien-7dof scenario: per-joint
B and K giving 16-35 Hz joint modes, Table II friction), starting at ``PANDA_READY``.
The MuJoCo comparison (:mod:`flexjoint.bench.mujoco_fjr`) uses its own viscous-friction
variant, :func:`robot` ("viscous"), with B = (1.0, 1.0, 0.8, 0.8, 0.5, 0.5, 0.5) kg m^2,
K = 1e4 Nm/rad and D = 20 Nm s/rad, at the pose ``Q0``.

Controllers: an outer loop at 1 kHz and an inner loop at 3 kHz.  A 3 kHz controller
does not divide the issue's 10 kHz physics rate (10000 / 3000 is not an integer), so the
main figures use h = 1/12000 s (12 kHz): 12 and 4 physics steps per tick.  A pure 10 kHz
figure (h = 1e-4 s) with a single 1 kHz controller is reported as well.

When :mod:`flexjoint.sim.controllers.cascade` provides the cascade of Le-Tien &
Albu-Schaeffer, the controller is their controller 5 (cascade with integrators and
friction observer, ``letien_controller(5, robot)``); otherwise two motor PD blocks (1 kHz outer,
3 kHz inner, the inner one writes the command) stand in with the same rates; the report
says which (``panda_controllers``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from flexjoint.bench._common import median, progress

H12 = 1.0 / 12000.0  #: physics step with 1 kHz and 3 kHz controllers [s]
H10 = 1e-4  #: the issue's 10 kHz physics step [s]
DURATION = 10.0  #: simulated time [s]
B = (1.0, 1.0, 0.8, 0.8, 0.5, 0.5, 0.5)
K = 1e4
D = 20.0
Q0 = np.array([0.0, -0.4, 0.0, -2.2, 0.0, 1.9, 0.8])  #: a "ready" pose [rad]
STEP = 0.2  #: amplitude of the reference moves [rad]


def robot(friction: str = "lugre"):
    """The flexible-joint Panda: "lugre" is the preset ``panda_fjr()`` (Table II LuGre);
    "viscous" / "none" the MuJoCo-comparison arm (viscous f_v of Table II, or none)."""
    from flexjoint.models import Drive, FlexibleJointRobot, Friction, UrdfRobot

    if friction == "lugre":
        from flexjoint.models.presets import panda_fjr

        return panda_fjr()
    links = UrdfRobot.panda()
    drives = [Drive(B=b, K=K, D=D) for b in B]
    if friction == "lugre":
        fr = [Friction.letien(j + 1) for j in range(7)]
    elif friction == "viscous":
        fr = [Friction.viscous(Friction.letien(j + 1).f_v) for j in range(7)]
    else:
        fr = [Friction.none() for _ in range(7)]
    return FlexibleJointRobot(links, drives, fr)


def _cascade_specs(rb):
    """Le-Tien & Albu-Schaeffer's controller 5 (cascade with integrators + friction
    observer, outer 1 kHz, inner 3 kHz) if the cascade module exists; else (None, why)."""
    try:
        from flexjoint.sim.controllers import cascade
    except ImportError as e:
        return None, f"no cascade module ({e})"
    try:
        return cascade.letien_controller(
            5, rb, outer_rate_hz=1000.0, inner_rate_hz=3000.0, Kq="auto", Lambda=5.0
        ), ""
    except Exception as e:  # a design that fails its checks: say so, fall back
        return None, f"cascade design failed: {e}"


def controllers(rb, h: float, cascade: bool = False):
    """(block specs, label) for the benchmark at physics step ``h``.

    The engine figures use the engine's basic blocks at the DLR cascade's rates: motor
    PDs at 1 kHz and 3 kHz (h = 1/12000 s), or one at 1 kHz (h = 1e-4 s).  With
    ``cascade`` (h = 1/12000 s), Le-Tien & Albu-Schaeffer's controller 5 (cascade with
    integrators and friction observer), whose outer loop adds the rigid-body computations.
    """
    from flexjoint.sim.blocks import MotorPD

    kc, kd = 2000.0, 80.0
    if cascade:
        specs, why = _cascade_specs(rb)
        if specs is None:
            raise RuntimeError(f"the Le-Tien cascade is not available: {why}")
        return specs, (
            "Le-Tien controller 5: cascade + friction observer ("
            + ", ".join(f"{s.name} {s.rate_hz:g} Hz" for s in specs)
            + ")"
        )
    if abs(h - H12) < 1e-15:
        return (
            [MotorPD(Kc=kc, Kd=kd, rate_hz=1000.0), MotorPD(Kc=kc, Kd=kd, rate_hz=3000.0)],
            "motor_pd 1 kHz + motor_pd 3 kHz",
        )
    return [MotorPD(Kc=kc, Kd=kd, rate_hz=1000.0)], "motor_pd 1 kHz"


def reference():
    """Quintic moves of STEP rad on every joint between 0.5 s and 2.5 s, from PANDA_READY."""
    from flexjoint.models import Quintic
    from flexjoint.models.presets import PANDA_READY

    return [Quintic(t0=0.5, t1=2.5, y0=float(q), y1=float(q) + STEP) for q in PANDA_READY]


def build_simulator(
    rb,
    specs,
    h: float,
    integrator: str,
    feedforward=None,
    x0=None,
    ext_motor=None,
    ref=None,
    log_every: int = 1,
):
    """A native simulator, set up as :func:`flexjoint.simulate` does (for step timing
    without logging)."""
    from flexjoint import _core
    from flexjoint.models import Sensors
    from flexjoint.sim.simulate import period_steps

    sim = _core.Simulator(
        rb.links.build(),
        [d.to_core() for d in rb.drives],
        [f.to_core() for f in rb.friction],
        [Sensors().to_core() for _ in range(rb.n)],
        h,
        getattr(_core.Integrator, integrator),
        int(log_every),
        1e6,
        0,
        0,
    )
    periods = []
    for i, c in enumerate(specs):
        k = period_steps(c.rate_hz, h, f"controllers[{i}]")
        sim.add_block(c.build(rb), k)
        periods.append(k)
    for j, s in enumerate(ref or []):
        sim.set_reference(j, s.to_core())
    for j, s in enumerate(feedforward or []):
        sim.set_feedforward(j, s.to_core())
    for j, s in enumerate(ext_motor or []):
        sim.set_external_torque(j, True, s.to_core())
    if x0 is not None:
        sim.set_initial_state(np.asarray(x0, float))
    return sim, periods


def initial_state(rb):
    """Links at PANDA_READY at rest, motors wound up to hold gravity:
    theta = q + K^-1 g(q)."""
    from flexjoint.models.presets import PANDA_READY

    q0 = np.asarray(PANDA_READY, float)
    g = rb.links.gravity(q0)
    x0 = np.zeros(5 * 7)
    x0[:7] = q0
    x0[14:21] = q0 + g / np.array([d.K for d in rb.drives])
    return x0, g


def bench(quick: bool = False, repeats: int = 5) -> dict:
    """Step cost relative to one native ABA call, and the real-time factor."""
    from flexjoint.models import Constant
    from flexjoint.sim.simulate import simulate

    rb = robot("lugre")
    # The yardstick is one call of Pinocchio's ABA; the simulation itself runs on the
    # default backend (flexjoint's revolute-tree dynamics for the Panda).
    link = dataclasses.replace(rb.links, dynamics="pinocchio").build()
    native = rb.links.build()
    x0, g = initial_state(rb)
    ff = [Constant(float(v)) for v in g]
    ref = reference()
    dq = np.full(7, 0.1)
    tau = g.copy()
    out: dict = {}
    steps = 3000 if quick else 30000
    aba_calls = 20000 if quick else 100000
    sims = {}
    configs = ((H12, "", False), (H10, "_10khz", False), (H12, "_cascade", True))
    for h, tag, casc in configs:
        specs, label = controllers(rb, h, casc)
        out["panda_controllers" + tag] = label
        for integ in ("semi_implicit", "rk4"):
            sims[(tag, integ)] = build_simulator(
                rb, specs, h, integ, feedforward=ff, x0=x0, ref=ref
            )[0]
    # Interleave ABA and step timings so that a drift of the machine hits both alike;
    # each ratio is formed per round, the median over the rounds is reported.
    ratios: dict = {k: [] for k in sims}
    ratios_native: dict = {k: [] for k in sims}
    aba_times, native_times = [], []
    rounds = 3 if quick else repeats
    progress(f"panda: {rounds} rounds of ABA / step timings")
    for _ in range(rounds):
        aba = link.time_forward_dynamics(x0[:7], dq, tau, aba_calls)
        aba_times.append(aba)
        native_fd = native.time_forward_dynamics(x0[:7], dq, tau, aba_calls)
        native_times.append(native_fd)
        for key, sim in sims.items():
            step = sim.time_steps(steps) / steps
            ratios[key].append(step / aba)
            ratios_native[key].append(step / native_fd)
            out.setdefault("_step_" + key[0] + key[1], []).append(step)
    out["panda_aba_us"] = median(aba_times) * 1e6
    out["panda_native_fd_us"] = median(native_times) * 1e6
    for (tag, integ), r in ratios.items():
        name = (
            "panda" + tag + ("_step_over_aba" if integ == "semi_implicit" else "_rk4_step_over_aba")
        )
        out[name] = median(r)
        # the same step over flexjoint's own forward dynamics: what the step adds to the
        # dynamics it integrates, independent of which ABA is faster
        out[name.replace("_over_aba", "_over_native_fd")] = median(ratios_native[(tag, integ)])
        out["panda" + tag + f"_{integ}_step_us"] = median(out.pop("_step_" + tag + integ)) * 1e6
    # Real-time factor: full runs through simulate() (logging every 1 ms included).
    duration = 1.0 if quick else DURATION
    for h, tag, casc in configs:
        specs, _ = controllers(rb, h, casc)
        for integ in ("semi_implicit", "rk4"):
            import time

            walls, cpus = [], []
            for _ in range(1 if quick else 3):
                t0 = time.perf_counter()
                c0 = time.thread_time()
                r = simulate(
                    rb,
                    specs,
                    duration,
                    h=h,
                    integrator=integ,
                    reference=ref,
                    feedforward=ff,
                    q0=x0[:7],
                    theta0=x0[14:21],
                    log_every=int(round(1e-3 / h)),
                )
                walls.append(time.perf_counter() - t0)
                cpus.append(time.thread_time() - c0)
            rtf_key = (
                "panda"
                + tag
                + ("_realtime_factor" if integ == "semi_implicit" else "_rk4_realtime_factor")
            )
            out[rtf_key] = duration / median(walls)
            # simulated seconds per CPU second of the simulating thread: the target
            out[rtf_key + "_cpu"] = duration / median(cpus)
            if integ == "rk4" and tag == "_cascade":
                out["panda_tracking_error_max_rad"] = float(np.max(np.abs(r.q - r.q_d)))
    out["panda_h_s"] = H12
    out["panda_simulated_s"] = duration
    return out
