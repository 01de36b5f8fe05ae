"""Sensors of the digital controller (per joint), sampled at the fastest block rate."""

from __future__ import annotations

from dataclasses import dataclass

from flexjoint.errors import (
    ParameterError,
    check_finite,
    check_int,
    check_nonnegative,
    check_positive,
)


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

    theta_resolution: float = 0.0
    q_resolution: float = 0.0
    theta_noise: float = 0.0
    q_noise: float = 0.0
    tau_noise: float = 0.0
    tau_bias: float = 0.0
    exact_velocity: bool = True

    def __post_init__(self) -> None:
        for name, unit in (
            ("theta_resolution", "rad"),
            ("q_resolution", "rad"),
            ("theta_noise", "rad"),
            ("q_noise", "rad"),
            ("tau_noise", "Nm"),
        ):
            object.__setattr__(
                self, name, check_nonnegative(f"sensors.{name}", getattr(self, name), unit)
            )
        object.__setattr__(self, "tau_bias", check_finite("sensors.tau_bias", self.tau_bias, "Nm"))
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
        for name in (
            "theta_resolution",
            "q_resolution",
            "theta_noise",
            "q_noise",
            "tau_noise",
            "tau_bias",
            "exact_velocity",
        ):
            setattr(s, name, getattr(self, name))
        return s
