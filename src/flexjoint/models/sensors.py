"""Sensors of the digital controller (per joint), sampled at the fastest block rate."""

from __future__ import annotations

from dataclasses import dataclass, fields

from flexjoint.errors import (
    ParameterError,
    check_finite,
    check_int,
    check_nonnegative,
    check_positive,
)
from flexjoint.models._fields import check_fields, checked


@dataclass(frozen=True)
class Sensors:
    """Motor encoder, link encoder and joint-torque sensor of one joint.

    Parameters
    ----------
    theta_resolution : motor encoder quantum [rad] (0 = ideal)
    q_resolution : link encoder quantum [rad] (0 = ideal)
    theta_noise, q_noise : encoder noise standard deviation [rad]
    tau_noise : JTS noise standard deviation [Nm]
    tau_bias : JTS bias [Nm]
    exact_velocity : if False, velocities (and the torque rate) seen by the controller are
        backward differences of the sampled, quantised signals.

    The measurement delay (in sensor samples) is a property of the whole sensor bus and is
    given to :func:`flexjoint.simulate` as ``sensor_delay``.
    """

    theta_resolution: float = checked(check_nonnegative, "rad", default=0.0)
    q_resolution: float = checked(check_nonnegative, "rad", default=0.0)
    theta_noise: float = checked(check_nonnegative, "rad", default=0.0)
    q_noise: float = checked(check_nonnegative, "rad", default=0.0)
    tau_noise: float = checked(check_nonnegative, "Nm", default=0.0)
    tau_bias: float = checked(check_finite, "Nm", default=0.0)
    exact_velocity: bool = True

    def __post_init__(self) -> None:
        check_fields(self, "sensors")
        if not isinstance(self.exact_velocity, bool):
            raise ParameterError("sensors.exact_velocity", self.exact_velocity, "true or false")

    @classmethod
    def encoder_counts(cls, counts_per_rev: int, gear_ratio: float = 1.0, **kw) -> Sensors:
        """Sensors with a motor encoder of ``counts_per_rev`` counts per motor revolution
        behind a gear of ``gear_ratio`` (resolution on the link side 2 pi / (counts N))."""
        import math

        counts = check_int("counts_per_rev", counts_per_rev, 1, what="a positive integer")
        ratio = check_positive("gear_ratio", gear_ratio)
        return cls(theta_resolution=2 * math.pi / (counts * ratio), **kw)

    def to_core(self):
        from flexjoint import _core

        s = _core.SensorParams()
        for f in fields(self):
            setattr(s, f.name, getattr(self, f.name))
        return s
