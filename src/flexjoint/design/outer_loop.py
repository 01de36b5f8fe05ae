"""Stability of a PD outer loop on the nominal plant (Lee & Jung eq. 9-12).

With a DOB the outer loop sees ``P_n``, so a PD that does not stabilise ``P_n``
is not rescued by the DOB.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexjoint.errors import ParameterError

from . import _poly as P

__all__ = ["OuterLoop", "pd_outer_loop"]


@dataclass(frozen=True)
class OuterLoop:
    """Result of :func:`pd_outer_loop`.

    Attributes
    ----------
    poles : numpy.ndarray
        Closed-loop poles [rad/s].
    stable : bool
    kp_min : float or None
        Smallest ``K_p`` giving stability for this ``K_d`` (second-order plants
        with a constant numerator), else None.
    kd_min : float or None
        Smallest ``K_d`` (same condition).
    message : str
        One-line verdict.
    """

    poles: np.ndarray
    stable: bool
    kp_min: float | None
    kd_min: float | None
    message: str


def pd_outer_loop(Pn: Any, Kp: float, Kd: float) -> OuterLoop:
    r"""Stability of the PD outer loop ``u = K_p e + K_d \dot e`` on ``P_n``.

    Closed-loop characteristic polynomial ``D_n(s) + N_n(s)(K_d s + K_p)``.
    Lee & Jung (eq. 10) use ``K_p = 4``, ``K_d = 0.4`` on
    ``10.5 θ̈ - 58.5 θ = τ``: the polynomial ``10.5 s^2 + 0.4 s - 54.5`` has a
    root at ``s = +2.26`` -- the loop is unstable; ``K_p > 58.5`` N m/rad is
    needed (with the DOB, the plant seen by the PD loop is ``P_n``, so the
    DOB does not fix this).

    Parameters
    ----------
    Pn : control.TransferFunction
        Nominal plant [rad/(N m)].
    Kp : float
        Proportional gain [N m/rad].
    Kd : float
        Derivative gain [N m s/rad].

    Returns
    -------
    OuterLoop

    References
    ----------
    Lee & Jung, eq. (9)-(12).

    Examples
    --------
    >>> import control
    >>> r = pd_outer_loop(control.tf([1], [10.5, 0, -58.5]), 4, 0.4)
    >>> r.stable, round(r.kp_min, 2), round(float(max(r.poles.real)), 2)
    (False, 58.5, 2.26)
    """
    Kp = float(Kp)
    Kd = float(Kd)
    if not (math.isfinite(Kp) and math.isfinite(Kd)):
        raise ParameterError("Kp/Kd", (Kp, Kd), "finite gains")
    num, den = P.tf_coeffs(Pn, "Pn")
    chi = P.polyadd(den, P.polymul(num, np.array([Kd, Kp])))
    poles = np.roots(chi) if len(chi) > 1 else np.array([])
    stable = bool(poles.size == 0 or np.max(poles.real) < 0)
    kp_min = kd_min = None
    if len(den) == 3 and len(num) == 1:
        a2, a1, a0 = den / num[0]
        sign = 1.0 if a2 > 0 else -1.0
        kp_min = float(-a0 * sign) + 0.0 if sign > 0 else None
        kd_min = float(-a1 * sign) + 0.0 if sign > 0 else None
    verdict = "stable" if stable else "UNSTABLE"
    msg = f"PD Kp={Kp:g}, Kd={Kd:g}: closed loop {verdict}, poles " + ", ".join(
        f"{p.real:.4g}{p.imag:+.4g}j" for p in poles
    )
    if kp_min is not None:
        msg += f"; stability needs Kp > {kp_min:.6g} and Kd > {kd_min:.6g}"
    return OuterLoop(poles, stable, kp_min, kd_min, msg)
