"""Motor-side friction: viscous, Coulomb, Stribeck and LuGre with load dependence.

Static models (``kind`` viscous / coulomb / stribeck)::

    tau_f = -(f_v v + g(v, tau_s) tanh(v / v_eps))

LuGre (Canudas de Wit et al. 1995; load-dependent level as in Le-Tien &
Albu-Schaeffer, Table II)::

    dz/dt = v - sigma0 |v| z / g(v, tau_s)
    g     = f_c + f_l |tau_s| + (f_s - f_c) exp(-(v / v_s)^2)
    tau_f = -(sigma0 z + sigma1 dz/dt + f_v v),   v = dtheta

All torques in Nm on the link side of the gear.
"""

from __future__ import annotations

import typing
from dataclasses import dataclass

from flexjoint.errors import (
    ParameterError,
    check_choice,
    check_int,
    check_nonnegative,
    check_positive,
)

KINDS = ("none", "viscous", "coulomb", "stribeck", "lugre")

# Le-Tien & Albu-Schaeffer, Table II (DLR medical robot), columns f_c [Nm], f_l [-],
# f_v [Nm s/rad], sigma0 [Nm/rad], sigma1 [Nm s/rad].
LETIEN_TABLE_II = (
    (2.451, 0.1263, 9.2123, 278.8535, 28.29),
    (10.51, 0.1525, 14.556, 5033.382, 317.6),
    (10.35, 0.1432, 15.484, 5423.556, 286.5),
    (3.719, 0.1118, 8.7484, 1768.911, 69.76),
    (4.618, 0.0758, 8.6934, 1540.362, 67.13),
    (0.680, 0.0324, 0.3744, 190.8693, 10.00),
    (0.331, 0.0169, 0.1267, 191.0897, 10.67),
)


@dataclass(frozen=True)
class Friction:
    """Friction of one motor/gear unit.

    Parameters
    ----------
    kind : {"none", "viscous", "coulomb", "stribeck", "lugre"}
    f_v : viscous coefficient [Nm s/rad], >= 0
    f_c : Coulomb level [Nm], >= 0
    f_s : static (breakaway) level [Nm], >= f_c; defaults to f_c
    v_s : Stribeck velocity [rad/s], > 0
    f_l : load dependence [-], >= 0 (level grows by f_l |tau_s|)
    sigma0 : LuGre bristle stiffness [Nm/rad], > 0 for LuGre
    sigma1 : LuGre bristle damping [Nm s/rad], >= 0
    v_eps : smoothing velocity of sgn(v) in the static models [rad/s], > 0

    Examples
    --------
    >>> f = Friction.lugre(f_c=12.0, f_s=14.0, v_s=0.05, sigma0=5e3, sigma1=50.0)
    >>> round(f.steady_state(1.0), 6)
    -12.0
    """

    kind: str = "none"
    f_v: float = 0.0
    f_c: float = 0.0
    f_s: float | None = None
    v_s: float = 0.01
    f_l: float = 0.0
    sigma0: float = 0.0
    sigma1: float = 0.0
    v_eps: float = 1e-3

    def __post_init__(self) -> None:
        check_choice("friction.kind", self.kind, KINDS)
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        set_("f_v", check_nonnegative("friction.f_v", self.f_v, "Nm s/rad"))
        set_("f_c", check_nonnegative("friction.f_c", self.f_c, "Nm"))
        fs = self.f_c if self.f_s is None else check_nonnegative("friction.f_s", self.f_s, "Nm")
        if fs < self.f_c:
            raise ParameterError(
                "friction.f_s", fs, f"a static level >= the Coulomb level f_c = {self.f_c} [Nm]"
            )
        set_("f_s", fs)
        set_("v_s", check_positive("friction.v_s", self.v_s, "rad/s"))
        set_("f_l", check_nonnegative("friction.f_l", self.f_l, "-"))
        set_("sigma1", check_nonnegative("friction.sigma1", self.sigma1, "Nm s/rad"))
        set_("v_eps", check_positive("friction.v_eps", self.v_eps, "rad/s"))
        if self.kind == "lugre":
            set_("sigma0", check_positive("friction.sigma0", self.sigma0, "Nm/rad"))
            if self.f_c + typing.cast(float, self.f_s) <= 0 and self.f_l <= 0:
                raise ParameterError(
                    "friction.f_c", self.f_c, "a positive Coulomb level for LuGre [Nm]"
                )
        else:
            set_("sigma0", check_nonnegative("friction.sigma0", self.sigma0, "Nm/rad"))

    # -- constructors -------------------------------------------------------------
    @classmethod
    def none(cls) -> Friction:
        return cls("none")

    @classmethod
    def viscous(cls, f_v: float) -> Friction:
        return cls("viscous", f_v=f_v)

    @classmethod
    def coulomb(cls, f_c: float, f_v: float = 0.0, v_eps: float = 1e-3) -> Friction:
        return cls("coulomb", f_v=f_v, f_c=f_c, v_eps=v_eps)

    @classmethod
    def stribeck(cls, f_c, f_s, v_s, f_v=0.0, f_l=0.0, v_eps=1e-3) -> Friction:
        return cls("stribeck", f_v=f_v, f_c=f_c, f_s=f_s, v_s=v_s, f_l=f_l, v_eps=v_eps)

    @classmethod
    def lugre(cls, f_c, sigma0, sigma1=0.0, f_v=0.0, f_s=None, v_s=0.01, f_l=0.0) -> Friction:
        return cls(
            "lugre", f_v=f_v, f_c=f_c, f_s=f_s, v_s=v_s, f_l=f_l, sigma0=sigma0, sigma1=sigma1
        )

    @classmethod
    def letien(cls, joint: int, v_s: float = 0.01, f_s_over_f_c: float = 1.0) -> Friction:
        """LuGre parameters of joint ``joint`` (1..7) of Le-Tien & Albu-Schaeffer, Table II.

        The table gives no static level or Stribeck velocity: ``f_s = f_s_over_f_c * f_c``.
        """
        joint = check_int("joint", joint, 1, 7, "an integer 1..7 (Le-Tien Table II)")
        f_c, f_l, f_v, s0, s1 = LETIEN_TABLE_II[joint - 1]
        return cls.lugre(
            f_c=f_c, f_l=f_l, f_v=f_v, sigma0=s0, sigma1=s1, v_s=v_s, f_s=f_c * f_s_over_f_c
        )

    # -- evaluation ----------------------------------------------------------------
    # Both evaluate the native core's implementation (cpp/include/flexjoint/friction.hpp),
    # the same code the plant, its integrators and the friction compensation run.
    def level(self, v, tau_s=0.0):
        """g(v, tau_s) [Nm]; v and tau_s are numbers or arrays (broadcast)."""
        from flexjoint import _core

        return _elementwise(_core.friction_level, self.to_core(), v, tau_s)

    def steady_state(self, v, tau_s=0.0):
        """Steady sliding friction torque [Nm] at constant velocity v (the Stribeck curve
        for LuGre), sign opposite to v; v and tau_s are numbers or arrays (broadcast)."""
        from flexjoint import _core

        return _elementwise(_core.steady_friction, self.to_core(), v, tau_s)

    def scaled(self, factor: float) -> Friction:
        """The same model with every level and coefficient scaled by ``factor`` (for
        robustness sweeps); bristle stiffness and velocities unchanged."""
        from dataclasses import replace

        k = check_nonnegative("factor", factor)
        return replace(
            self,
            f_v=self.f_v * k,
            f_c=self.f_c * k,
            f_s=typing.cast(float, self.f_s) * k,
            f_l=self.f_l * k,
            sigma1=self.sigma1 * k,
        )

    def to_core(self):
        from flexjoint import _core

        p = _core.FrictionParams()
        p.kind = getattr(_core.FrictionKind, self.kind)
        p.f_v, p.f_c, p.f_s, p.v_s = self.f_v, self.f_c, self.f_s, self.v_s
        p.f_l, p.sigma0, p.sigma1, p.v_eps = self.f_l, self.sigma0, self.sigma1, self.v_eps
        return p


def _elementwise(fn, p, v, tau_s):
    """fn(p, v, tau_s) of the core over broadcast arrays; a float for scalar inputs."""
    import numpy as np

    va, ta = np.broadcast_arrays(np.asarray(v, dtype=float), np.asarray(tau_s, dtype=float))
    out = np.asarray(fn(p, np.ascontiguousarray(va).ravel(), np.ascontiguousarray(ta).ravel()))
    return float(out[0]) if va.ndim == 0 else out.reshape(va.shape)
