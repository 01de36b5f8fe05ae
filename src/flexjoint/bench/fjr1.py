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

import typing
from dataclasses import dataclass

from flexjoint.bench._common import median_time
from flexjoint.models import Drive, Friction, InertiaLinks
from flexjoint.sim.blocks import MotorPD

DURATION = 30.0  #: simulated time [s]
H = 1e-4  #: physics step [s]
RATE_HZ = 500.0  #: controller rate [Hz]
LOG_EVERY = 100


@dataclass(frozen=True)
class Testbed:
    """The 1-DOF testbed as the toolkit's model objects.  The engine runs them; the
    plain-Python baselines and the C reference loop read their numbers from them."""

    links: InertiaLinks = InertiaLinks((1.0,))
    drive: Drive = Drive(B=2.3, K=2e4, D=17.0)
    friction: Friction = Friction.lugre(
        f_c=12.0, f_s=14.0, v_s=0.05, sigma0=5e3, sigma1=50.0, f_v=0.5
    )
    pd: MotorPD = MotorPD(Kc=50.0, Kd=5.0, rate_hz=RATE_HZ)
    load: float = 15.0  #: external link torque amplitude [Nm]
    ramp: float = 1.0  #: ramp time of the load [s]
    pulses: tuple = ((5.0, 10.0, 1.0), (20.0, 25.0, -1.0))  #: (t_on, t_off, sign)

    def numbers(self) -> tuple[float, ...]:
        """``(J, B, K, D, f_c, f_s, v_s, sigma0, sigma1, f_v)`` of the plant."""
        d, f = self.drive, self.friction
        J = float(self.links.J[0])
        f_s = typing.cast(float, f.f_s)  # Friction's check sets it (f_c when not given)
        return (J, d.B, d.K, d.D, f.f_c, f_s, f.v_s, f.sigma0, f.sigma1, f.f_v)


TESTBED = Testbed()


def robot(tb: Testbed = TESTBED):
    from flexjoint.models import FlexibleJointRobot

    return FlexibleJointRobot(tb.links, tb.drive, tb.friction)


def external_torque(tb: Testbed = TESTBED):
    from flexjoint.models import Pulse, Signal

    terms = [Pulse(sign * tb.load, t_on, t_off, ramp=tb.ramp) for t_on, t_off, sign in tb.pulses]
    sig: Signal = terms[0]
    for t in terms[1:]:
        sig = sig + t
    return sig


def run(duration: float = DURATION, tb: Testbed = TESTBED, log_every: int = LOG_EVERY):
    """One simulation of the testbed through the public API (:func:`flexjoint.simulate`)."""
    from flexjoint.sim.simulate import simulate

    return simulate(
        robot(tb),
        tb.pd,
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
