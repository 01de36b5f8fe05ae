"""The Nyquist curve of an open loop on an indented contour, and its encirclements of -1.

One computation for every view of a Nyquist plot (:func:`flexjoint.plot.nyquist`, the
app's loop view): :func:`nyquist_data` evaluates ``L`` on the Nyquist contour -- the
imaginary axis ``s = jω`` for a continuous loop, the unit circle ``z = e^{jωTs}`` for a
discrete one -- bent around the open-loop poles on it (integrators at ``s = 0`` or
``z = 1``, undamped modes) by a small half circle to the right (outside the unit
circle), as python-control's ``nyquist_response`` does.  The clockwise encirclements
``N`` of -1 then give the closed-loop poles outside the stable region,
``Z = N + P`` (``P``: open-loop poles strictly outside it).

Far-out parts of the curve (``|L| > max_magnitude``, the image of the indentations) are
also returned compressed onto a ring just outside ``max_magnitude``, so that a plot keeps
a readable scale instead of axes to 1e8.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexjoint.errors import ParameterError, check_positive

from . import _poly as P

__all__ = ["NyquistData", "nyquist_data"]


@dataclass(frozen=True)
class NyquistData:
    """Result of :func:`nyquist_data`.

    Attributes
    ----------
    omega : numpy.ndarray
        The contour's frequency parameter [rad/s], from ``-ω_max`` to ``ω_max``
        (``ω_max = π/Ts`` for a discrete loop); an indentation keeps the ``ω`` of its
        pole.
    contour : numpy.ndarray
        The contour points (``s``, or ``z`` for a discrete loop).
    response : numpy.ndarray
        ``L`` on the contour (complex).
    scaled : numpy.ndarray
        ``response`` with every point beyond ``max_magnitude`` put on the ring
        ``max_magnitude * (1 + 0.25 tanh(log10(|L|/max_magnitude)))``, its angle kept.
    far : numpy.ndarray
        Boolean mask of the compressed points.
    count : int
        Clockwise encirclements ``N`` of -1 (python-control's ``count``).
    open_loop_unstable : int
        ``P``: open-loop poles with ``Re s > 0`` (``|z| > 1``) off the indentations.
    closed_loop_unstable : int
        ``Z = N + P``.
    indented : numpy.ndarray
        The open-loop poles the contour was bent around.
    max_magnitude : float
    dt : float
        Sampling period (0 for a continuous loop).
    """

    omega: np.ndarray
    contour: np.ndarray
    response: np.ndarray
    scaled: np.ndarray
    far: np.ndarray
    count: int
    open_loop_unstable: int
    closed_loop_unstable: int
    indented: np.ndarray
    max_magnitude: float
    dt: float

    @property
    def stable(self) -> bool:
        """The closed loop ``L/(1 + L)`` has no pole outside the stable region."""
        return self.closed_loop_unstable == 0


def _splane(roots: Any, dt: float) -> np.ndarray:
    """Roots mapped to the ``s`` plane (``ln(z)/Ts``; the origin of ``z`` left out)."""
    p = np.atleast_1d(np.asarray(roots, dtype=complex))
    if not dt:
        return p
    p = p[np.abs(p) > 1e-12]
    return np.log(p) / dt


def _evaluate(L: Any, x: np.ndarray) -> np.ndarray:
    """``L(x)`` at every point (a state-space loop by one batched solve)."""
    import control

    if isinstance(L, control.StateSpace):
        A, B, C, D = (np.asarray(m, dtype=float) for m in control.ssdata(L))
        n = A.shape[0]
        if n == 0:
            return np.full(x.shape, complex(D.reshape(-1)[0]))
        M = x[:, None, None] * np.eye(n)[None, :, :] - A[None, :, :]
        v = np.linalg.solve(M, np.broadcast_to(B[:, 0].astype(complex), (len(x), n))[..., None])
        return v[..., 0] @ C[0] + D.reshape(-1)[0]
    return np.asarray(L(x), dtype=complex).reshape(-1)


def nyquist_data(
    L: Any,
    *,
    omega_limits: Any = None,
    points: int = 1500,
    indent_radius: float = 1e-4,
    max_magnitude: float = 20.0,
) -> NyquistData:
    r"""The Nyquist curve of the open loop ``L`` and its encirclement count.

    Parameters
    ----------
    L : control.TransferFunction or StateSpace
        A proper SISO open loop (continuous, or discrete with a given ``dt``); the closed
        loop is the negative feedback ``L/(1 + L)``.
    omega_limits : (lo, hi), optional
        Frequency range [rad/s] of the log-spaced grid of each half of the contour
        (default: the poles' and zeros' magnitudes +- 2 decades; up to ``π/Ts`` for a
        discrete loop).
    points : int
        Grid points of each half of the contour (indentations add their own).
    indent_radius : float
        Radius [rad/s] of the half circles around the poles on the contour (in the
        ``s`` plane; a discrete loop's poles are mapped by ``s = ln(z)/Ts``).
    max_magnitude : float
        ``|L|`` beyond which :attr:`NyquistData.scaled` compresses the curve.

    Returns
    -------
    NyquistData

    Raises
    ------
    ParameterError
        Not a SISO python-control system, an improper ``L``, or a bad option.

    Examples
    --------
    >>> import control
    >>> d = nyquist_data(control.tf([4.0], [1.0, 1.0, 0.0]))   # 4 / (s (s + 1))
    >>> d.count, d.open_loop_unstable, d.closed_loop_unstable, d.indented.tolist()
    (0, 0, 0, [0j])
    >>> d = nyquist_data(control.tf([2.0], [1.0, -1.0]))       # 2 / (s - 1)
    >>> d.count, d.open_loop_unstable, d.stable
    (-1, 1, True)
    """
    import control

    if not isinstance(L, (control.TransferFunction, control.StateSpace)):
        raise ParameterError("L", L, "a control.TransferFunction or StateSpace (one loop)")
    num, den, _ = P.tf_parts(L, "L")
    if len(num) > len(den):
        raise ParameterError("L", P.tf_repr(L), "a proper open loop")
    dt = P.timebase(L)
    r = check_positive("indent_radius", indent_radius, "rad/s")
    R = check_positive("max_magnitude", max_magnitude)
    if isinstance(points, bool) or not isinstance(points, int) or points < 10:
        raise ParameterError("points", points, "an integer >= 10")
    poles = _splane(L.poles(), dt)
    zeros = _splane(np.roots(num), dt) if len(num) > 1 else np.zeros(0, complex)
    top = math.pi / dt if dt else None
    if omega_limits is None:
        mags = np.abs(np.concatenate([poles, zeros]))
        mags = mags[(mags > 10 * r) & np.isfinite(mags)]
        lo = float(mags.min()) / 100 if mags.size else 1e-2
        hi = float(mags.max()) * 100 if mags.size else 1e2
        if top is not None:
            hi = top
            lo = min(lo, top / 1e4)
    else:
        lim = np.asarray(omega_limits, dtype=float)
        if lim.shape != (2,) or not np.all(np.isfinite(lim)) or not 0 < lim[0] < lim[1]:
            raise ParameterError("omega_limits", omega_limits, "(lo, hi) with 0 < lo < hi [rad/s]")
        lo, hi = float(lim[0]), float(lim[1])
        if top is not None:
            hi = min(hi, top)
            lo = min(lo, hi / 10)
    lo = max(lo, 2 * r)
    w = np.logspace(math.log10(lo), math.log10(hi), points)
    # poles on the contour: |Re s| <= r (each imaginary part, and its mirror)
    on = poles[np.abs(poles.real) <= r]
    axis = sorted({round(float(abs(p.imag)), 12) for p in on})
    if top is not None:
        axis = [min(a, top) for a in axis]
    dense = [w]
    for a in axis:
        dense.append(a + r * np.sin(np.linspace(-0.5 * math.pi, 0.5 * math.pi, 201)))
        dense.append(a + r * np.geomspace(1.0, 100.0, 40))
        dense.append(a - r * np.geomspace(1.0, 100.0, 40))
    half = np.concatenate(dense)
    half = half[half > 0]
    if top is not None:
        half = half[half <= top]
        half = np.append(half, top)
    half = np.unique(half)
    wfull = np.concatenate([-half[::-1], [0.0], half])
    s = 1j * wfull
    # bend the contour to the right of every pole within r of it (python-control's rule)
    targets = [complex(0.0, sgn * a) for a in axis for sgn in (1.0, -1.0)]
    for p in targets:
        near = np.abs(s - p) < r
        if np.any(near):
            d = s[near] - p
            s[near] = s[near] + (np.sqrt(np.maximum(r * r - d.imag**2, 0.0)) - d.real)
    contour = np.exp(s * dt) if dt else s
    resp = _evaluate(L, contour)
    if not np.all(np.isfinite(resp)):
        raise ParameterError(
            "indent_radius", r, "a radius that keeps the contour off the poles of L"
        )
    g = resp + 1.0
    ang = np.unwrap(np.angle(g))
    turn = float(ang[-1] - ang[0])
    # close the contour: the arc at infinity (continuous, L -> D there) or nothing
    closing = float(np.angle(g[0] / g[-1]))
    count = int(round(-(turn + closing) / (2 * math.pi)))
    unstable = int(np.sum(poles.real > r))
    mag = np.abs(resp)
    far = mag > R
    scaled = resp.copy()
    if np.any(far):
        ring = R * (1.0 + 0.25 * np.tanh(np.log10(mag[far] / R)))
        scaled[far] = resp[far] / mag[far] * ring
    ind = (np.exp(on * dt) if dt else on).astype(complex)
    return NyquistData(
        omega=wfull,
        contour=contour,
        response=resp,
        scaled=scaled,
        far=far,
        count=count,
        open_loop_unstable=unstable,
        closed_loop_unstable=count + unstable,
        indented=ind,
        max_magnitude=R,
        dt=dt,
    )
