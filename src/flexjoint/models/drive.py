"""Per-joint drive: reflected motor inertia, joint stiffness and damping, torque limit."""

from __future__ import annotations

import math
from dataclasses import dataclass

from flexjoint.errors import ParameterError, check_nonnegative, check_positive, is_number


@dataclass(frozen=True)
class Drive:
    """Elastic drive of one joint (Spong's model), motor side reflected to the link.

    Parameters
    ----------
    B : float
        Reflected motor (rotor + gear) inertia [kg m^2], > 0.
    K : float
        Joint stiffness [Nm/rad], > 0; ``tau_s = K (theta - q) + D (dtheta - dq)``.
    D : float
        Joint damping [Nm s/rad], >= 0 (default 0).
    tau_max : float
        Actuator torque limit [Nm], > 0; ``inf`` (default) for no saturation.

    Examples
    --------
    >>> Drive(B=2.3, K=2e4, D=17.0).natural_frequency_hz(link_inertia=1.0)  # doctest: +ELLIPSIS
    26.96...
    """

    B: float
    K: float
    D: float = 0.0
    tau_max: float = math.inf

    def __post_init__(self) -> None:
        object.__setattr__(self, "B", check_positive("drive.B", self.B, "kg m^2"))
        object.__setattr__(self, "K", check_positive("drive.K", self.K, "Nm/rad"))
        object.__setattr__(self, "D", check_nonnegative("drive.D", self.D, "Nm s/rad"))
        tm = self.tau_max
        if not is_number(tm) or not float(tm) > 0:
            raise ParameterError("drive.tau_max", tm, "a positive number or inf [Nm]")
        object.__setattr__(self, "tau_max", float(tm))

    def natural_frequency_hz(self, link_inertia: float) -> float:
        """Joint-mode frequency [Hz] of the free motor-spring-link system:
        ``sqrt(K (1/B + 1/J)) / (2 pi)``."""
        J = check_positive("link_inertia", link_inertia, "kg m^2")
        return math.sqrt(self.K * (1.0 / self.B + 1.0 / J)) / (2.0 * math.pi)

    def damping_ratio(self, link_inertia: float) -> float:
        """Damping ratio of the joint mode: ``D / (2 sqrt(K m))`` with the reduced inertia
        ``m = B J / (B + J)``."""
        J = check_positive("link_inertia", link_inertia, "kg m^2")
        m = self.B * J / (self.B + J)
        return self.D / (2.0 * math.sqrt(self.K * m))

    @staticmethod
    def damping_for_ratio(zeta: float, B: float, K: float, link_inertia: float) -> float:
        """Joint damping D [Nm s/rad] that gives the joint mode the damping ratio ``zeta``."""
        m = B * link_inertia / (B + link_inertia)
        return 2.0 * zeta * math.sqrt(K * m)

    def to_core(self):
        from flexjoint import _core

        d = _core.DriveParams()
        d.B, d.K, d.D = self.B, self.K, self.D
        d.tau_max = 0.0 if math.isinf(self.tau_max) else self.tau_max
        return d
