"""Benchmark 1: the 1-DOF testbed of Kim & Chung (IROS 2014) in the native engine.

Model (SPEC, "notes from an independent prototype"): link inertia J = 1.0 kg m^2, drive
B = 2.3 kg m^2, K = 2e4 Nm/rad, D = 17 Nm s/rad (about 7 % of critical damping of the
27 Hz joint mode), LuGre motor friction f_c = 12 Nm, f_s = 14 Nm, v_s = 0.05 rad/s,
sigma0 = 5e3 Nm/rad, sigma1 = 50 Nm s/rad, f_v = 0.5 Nm s/rad; motor PD
``u = -50 theta - 5 dtheta`` at 500 Hz; external link torque +15 Nm on 5-10 s and
-15 Nm on 20-25 s with 1 s ramps (a hand pushing); 30 s simulated with RK4 at
h = 1e-4 s (10 kHz), one log sample every 100 steps.
"""

from __future__ import annotations

from dataclasses import dataclass

from flexjoint.bench._common import median_time

DURATION = 30.0  #: simulated time [s]
H = 1e-4  #: physics step [s]
RATE_HZ = 500.0  #: controller rate [Hz]
LOG_EVERY = 100


@dataclass(frozen=True)
class Testbed:
    """Parameters of the 1-DOF testbed (shared with the plain-Python baseline)."""

    J: float = 1.0
    B: float = 2.3
    K: float = 2e4
    D: float = 17.0
    f_c: float = 12.0
    f_s: float = 14.0
    v_s: float = 0.05
    sigma0: float = 5e3
    sigma1: float = 50.0
    f_v: float = 0.5
    Kc: float = 50.0
    Kd: float = 5.0
    load: float = 15.0  #: external link torque amplitude [Nm]
    ramp: float = 1.0  #: ramp time of the load [s]
    pulses: tuple = ((5.0, 10.0, 1.0), (20.0, 25.0, -1.0))  #: (t_on, t_off, sign)


TESTBED = Testbed()


def robot(tb: Testbed = TESTBED):
    from flexjoint.models import Drive, FlexibleJointRobot, Friction, InertiaLinks

    return FlexibleJointRobot(
        InertiaLinks((tb.J,)),
        Drive(B=tb.B, K=tb.K, D=tb.D),
        Friction.lugre(
            f_c=tb.f_c, f_s=tb.f_s, v_s=tb.v_s, sigma0=tb.sigma0, sigma1=tb.sigma1, f_v=tb.f_v
        ),
    )


def external_torque(tb: Testbed = TESTBED):
    from flexjoint.models import Pulse, Signal

    terms = [Pulse(sign * tb.load, t_on, t_off, ramp=tb.ramp) for t_on, t_off, sign in tb.pulses]
    sig: Signal = terms[0]
    for t in terms[1:]:
        sig = sig + t
    return sig


def run(duration: float = DURATION, tb: Testbed = TESTBED, log_every: int = LOG_EVERY):
    """One simulation of the testbed through the public API (:func:`flexjoint.simulate`)."""
    from flexjoint.sim.blocks import MotorPD
    from flexjoint.sim.simulate import simulate

    return simulate(
        robot(tb),
        MotorPD(Kc=tb.Kc, Kd=tb.Kd, rate_hz=RATE_HZ),
        duration,
        h=H,
        integrator="rk4",
        external_torque_link=external_torque(tb),
        log_every=log_every,
    )


def bench(repeats: int = 7) -> dict:
    """Median wall time and CPU time [s] of the full 30 s run (Python set-up included).
    The target is judged on the CPU time of the calling thread (the engine runs in it):
    a loaded, shared machine stretches the wall time, not the work."""
    import time

    wall = median_time(lambda: run(DURATION), repeats)
    cpu = median_time(lambda: run(DURATION), repeats, clock=time.thread_time)
    r = run(DURATION)
    return {
        "fjr1_wall_s": wall,
        "fjr1_cpu_s": cpu,
        "fjr1_steps": int(round(DURATION / H)),
        "fjr1_ns_per_step": wall / (DURATION / H) * 1e9,
        "fjr1_final_theta": float(r.theta[-1, 0]),
    }
