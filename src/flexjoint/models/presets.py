"""Ready-made robots: Le-Tien & Albu-Schaeffer's joint-1 testbed and a Panda-like FJR.

The Franka Panda's drive parameters are not public; :func:`panda_fjr` puts LWR-class
elastic drives (Le-Tien & Albu-Schaeffer, Tables I-II) under the Panda URDF with one
documented rule, so that every joint resembles the paper's testbed (Table I:
B = 0.6322 kg m^2, K = 7743 Nm/rad, link 0.3405 kg m^2: inertia ratio 0.54, joint mode
29.8 Hz).
"""

from __future__ import annotations

import math

from flexjoint.errors import ParameterError, check_nonnegative
from flexjoint.models.drive import Drive
from flexjoint.models.friction import Friction
from flexjoint.models.robots import FlexibleJointRobot, InertiaLinks, UrdfRobot

__all__ = [
    "letien_joint1",
    "panda_fjr",
    "PANDA_B",
    "PANDA_K",
    "PANDA_TAU_MAX",
    "PANDA_MODE_HZ",
    "PANDA_WORST_M",
    "PANDA_FRICTION_SCALE",
    "PANDA_READY",
]

#: Worst-case diagonal link inertia max_q M_ii(q) of the Panda URDF [kg m^2]
#: (2000 configurations uniformly in the joint limits; joint 7 includes the hand).
PANDA_WORST_M = (3.66, 3.69, 1.50, 1.04, 0.0588, 0.0554, 0.00668)
#: Reflected motor inertias B_i [kg m^2]: ~1.4-2x the worst-case link inertia (rounded),
#: i.e. link/motor ratios 0.45-0.74 like the testbed's 0.54.
PANDA_B = (5.0, 5.0, 2.5, 2.0, 0.1, 0.1, 0.015)
#: Joint-mode frequencies sqrt(K (1/B + 1/M_wc)) / 2 pi [Hz] at the worst-case inertia:
#: softer proximal (16 Hz), stiffer distal (35 Hz), the 10-30 Hz LWR class.
PANDA_MODE_HZ = (16.0, 16.0, 20.0, 20.0, 28.0, 28.0, 35.0)
#: Joint stiffnesses K_i = (2 pi f_i)^2 / (1/B_i + 1/M_wc,i) [Nm/rad] (rounded).
PANDA_K = (21400.0, 21500.0, 14800.0, 10800.0, 1150.0, 1100.0, 224.0)
#: Franka's published joint torque limits [Nm].
PANDA_TAU_MAX = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)
#: Scale of Le-Tien Table II row i for Panda joint i: row 5 (f_c = 4.6 Nm, f_v = 8.7
#: Nm s/rad) belongs to a large drive of the medical robot and is scaled to a quarter
#: for the 12 Nm wrist drive (f_c 1.15 Nm, ~10 % of tau_max); the others are kept.
PANDA_FRICTION_SCALE = (1.0, 1.0, 1.0, 1.0, 0.25, 1.0, 1.0)
#: Franka's "ready" pose [rad]: away from q2 = 0, where joints 1 and 3 are collinear.
PANDA_READY = (0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398)


def letien_joint1(friction: str | Friction | None = "letien") -> FlexibleJointRobot:
    """The joint-1 testbed of Le-Tien & Albu-Schaeffer (Table I): link inertia 0.3405
    kg m^2, motor inertia B = 0.6322 kg m^2, stiffness K = 7743 Nm/rad, no damping.

    Parameters
    ----------
    friction : "letien" (Table II row 1, LuGre), None / "none", or a Friction
    """
    f = _friction_arg(friction, 1, (1.0,))
    return FlexibleJointRobot(InertiaLinks((0.3405,)), Drive(0.6322, 7743.0), f)


def panda_fjr(
    friction: str | Friction | None = "letien",
    damping_ratio: float = 0.0,
    torque_limits: bool = True,
) -> FlexibleJointRobot:
    """Franka Panda URDF (7 arm joints) with LWR-class elastic drives.

    Derivation (per joint ``i``, ``M_wc`` = :data:`PANDA_WORST_M`):

    - ``B_i`` (:data:`PANDA_B`) is chosen so that ``M_wc / B`` is 0.45-0.74, the range
      of the testbed (0.54).  Reason: the cascade's pole placement with the Table III pole
      pattern (:func:`flexjoint.design.cascade_gains.default_poles`) has positive gains
      and satisfies the Lyapunov conditions only for ``0.3 <~ M/B <~ 0.9``: heavier links
      need ``K_T < 0``, much lighter ones violate (29).  Reflected inertias of 2-5 kg m^2
      (gear ratio 100-160, rotor 1-3e-4 kg m^2) for the 87 Nm drives and 0.015-0.1 kg m^2
      for the 12 Nm wrist drives are in the range of harmonic-drive arms.
    - ``K_i = (2 pi f_i)^2 / (1/B_i + 1/M_wc)`` with the joint-mode frequencies
      :data:`PANDA_MODE_HZ` (16-35 Hz at the worst-case inertia): 21 kNm/rad for the
      shoulder (LWR class) down to 224 Nm/rad for the light wrist joint 7 (a 12 Nm drive
      then deflects by <= 0.05 rad).
    - ``D_i = damping_ratio`` of critical at ``M_wc`` (default 0, as the testbed).
    - ``tau_max``: Franka's 87/87/87/87/12/12/12 Nm (``torque_limits=False``: none).
    - friction: Table II row i with :data:`PANDA_FRICTION_SCALE` (row 5 quartered).

    Note: at ``q2 ~ 0`` joints 1 and 3 are collinear and their anti-phase mode reaches
    ~160 Hz (locked motors, link inertia ~0.04 kg m^2), much faster than the designed
    16-20 Hz; start trajectories away from it (e.g. :data:`PANDA_READY`).

    Parameters
    ----------
    friction : "letien" (scaled Table II), None / "none", a Friction for every joint, or 7
    damping_ratio : joint damping as a fraction of critical [-], >= 0
    torque_limits : apply :data:`PANDA_TAU_MAX`
    """
    z = check_nonnegative("damping_ratio", damping_ratio)
    tm = PANDA_TAU_MAX if torque_limits else (math.inf,) * 7
    drives = [
        Drive(b, k, Drive.damping_for_ratio(z, b, k, m) if z > 0 else 0.0, t)
        for b, k, m, t in zip(PANDA_B, PANDA_K, PANDA_WORST_M, tm)
    ]
    f = _friction_arg(friction, 7, PANDA_FRICTION_SCALE)
    return FlexibleJointRobot(UrdfRobot.panda(), tuple(drives), f)


def _friction_arg(friction, n, scales):
    if friction is None or friction == "none":
        return Friction()
    if isinstance(friction, str):
        if friction != "letien":
            raise ParameterError("friction", friction, '"letien", "none", None or a Friction')
        out = []
        for i in range(n):
            f = Friction.letien(i + 1)
            out.append(f if scales[i] == 1.0 else f.scaled(scales[i]))
        return tuple(out)
    if isinstance(friction, Friction):
        return friction
    items = tuple(friction)
    if len(items) != n or not all(isinstance(x, Friction) for x in items):
        raise ParameterError("friction", friction, f'"letien", "none", a Friction or {n} of them')
    return items
