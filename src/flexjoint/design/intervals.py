"""Largest Q time constant that keeps the DOB loop stable for an interval plant.

Every plant whose coefficients lie in a box is checked (vertices plus sampled
edges), over a scanned and bisected range of ``τ``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexjoint.errors import ParameterError, check_positive

from . import _poly as P
from .qfilter import c_from_q
from .qfilter import q_family as make_family

__all__ = ["IntervalResult", "max_tau_for_interval_plant"]


@dataclass(frozen=True)
class IntervalResult:
    """Result of :func:`max_tau_for_interval_plant`.

    Attributes
    ----------
    tau_max : float
        Largest admissible time constant [s] (``inf`` if none of the tested
        ``τ`` up to the search limit is unstable).
    tau_min : float
        Smallest ``τ`` tested (all plants stable there).
    worst_plant : tuple or None
        ``(num, den)`` of a plant that is unstable just above ``tau_max``.
    n_plants : int
        Number of plants checked per ``τ`` (vertices and edge points).
    """

    tau_max: float
    tau_min: float
    worst_plant: tuple[tuple[float, ...], tuple[float, ...]] | None
    n_plants: int


def _box_points(bounds: Sequence[tuple[float, float]], edge_points: int):
    lo = np.array([b[0] for b in bounds], dtype=float)
    hi = np.array([b[1] for b in bounds], dtype=float)
    free = [i for i in range(len(bounds)) if hi[i] > lo[i]]
    pts = []
    for corner in itertools.product((0, 1), repeat=len(free)):
        x = lo.copy()
        for j, i in enumerate(free):
            x[i] = hi[i] if corner[j] else lo[i]
        pts.append(x)
    ts = np.linspace(0.0, 1.0, edge_points + 2)[1:-1]
    for corner in itertools.product((0, 1), repeat=max(len(free) - 1, 0)):
        for i in free:
            others = [f for f in free if f != i]
            for t in ts:
                x = lo.copy()
                for j, o in enumerate(others):
                    x[o] = hi[o] if corner[j] else lo[o]
                x[i] = lo[i] + t * (hi[i] - lo[i])
                pts.append(x)
    return pts


def _parse_bounds(bounds: Any, name: str) -> list:
    out = []
    try:
        for b in bounds:
            if np.ndim(b) == 0:
                lo = hi = float(b)
            else:
                lo, hi = float(b[0]), float(b[1])
            if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
                raise ValueError
            out.append((lo, hi))
    except (TypeError, ValueError, IndexError):
        raise ParameterError(
            name, bounds, "a list of numbers or (low, high) pairs, highest power first"
        ) from None
    if not out:
        raise ParameterError(name, bounds, "at least one coefficient")
    return out


def max_tau_for_interval_plant(
    q_family: str | Callable[[float], Any],
    Pn: Any,
    num_bounds: Any,
    den_bounds: Any,
    controller: Any = None,
    tau_search: tuple[float, float] = (1e-4, 10.0),
    edge_points: int = 3,
    Bn: float | None = None,
    Dn: float | None = None,
) -> IntervalResult:
    r"""Largest Q time constant that keeps the DOB stable for an interval plant.

    The real plant is ``P(s) = N(s)/D(s)`` with every coefficient in an
    interval.  Without ``controller`` the loop checked is the DOB inner loop
    in Kim & Chung's equivalent form (Fig. 2b), with characteristic polynomial

    .. math::

        \chi = D_P D_C + N_P N_C,\qquad C = \frac{Q}{P_n(1-Q)}

    (common factors of ``C`` cancelled, so a plant integrator shared with
    ``P_n`` does not show up as a spurious marginal pole).  With an outer
    controller ``K = N_K/D_K`` (acting on the measured output) the whole
    classic-DOB loop of Lee & Jung Fig. 7 is checked:

    .. math::

        \chi = (D_Q-N_Q) D_P N_n D_K + N_Q N_P D_n D_K + N_P N_K D_Q N_n .

    Every vertex of the coefficient box and ``edge_points`` points on each
    edge are tested (a sampled version of the edge theorem; exact for the
    vertices), over a log grid of ``τ`` refined by bisection.  The returned
    ``τ_max`` is the upper end of the stable interval that starts at the
    smallest ``τ``.

    Parameters
    ----------
    q_family : str or callable
        ``tau -> Q(s)``, or a spec such as ``"binomial:3,1"`` /
        ``"kim:3-1"`` (then ``Bn``, ``Dn`` are needed).
    Pn : control.TransferFunction
        Nominal plant.
    num_bounds, den_bounds : sequence
        For each coefficient of ``N`` and ``D`` (highest power first) a number
        or a ``(low, high)`` pair.
    controller : control.TransferFunction, optional
        Outer controller ``K(s)`` (needed when ``P_n`` is unstable).
    tau_search : (float, float)
        Search range for ``τ`` [s].
    edge_points : int
        Interior points tested on each edge of the box.
    Bn, Dn : float, optional
        Nominal parameters for a Kim & Chung spec.

    Returns
    -------
    IntervalResult

    Raises
    ------
    ParameterError
        Bad bounds, a leading denominator interval containing 0, an unstable
        loop already at the smallest ``τ`` (e.g. an unstable ``P_n`` without
        ``controller``).

    References
    ----------
    Kim & Chung eq. (5), Fig. 2; Lee & Jung Fig. 7; V. L. Kharitonov /
    Bartlett-Hollot-Lin edge theorem (robust stability of polytopes).

    Examples
    --------
    >>> import control
    >>> Pn = control.tf([1.0], [2.3, 0.01, 0.0])
    >>> r = max_tau_for_interval_plant("binomial:2,0", Pn, [1.0], [(1.0, 5.0), (0.0, 0.5), 0.0])
    >>> r.tau_max
    inf
    """
    family = make_family(q_family, "q_family", Bn, Dn)
    nb = _parse_bounds(num_bounds, "num_bounds")
    db = _parse_bounds(den_bounds, "den_bounds")
    if db[0][0] <= 0.0 <= db[0][1]:
        raise ParameterError(
            "den_bounds[0]", db[0], "an interval not containing 0 (leading coefficient)"
        )
    npn, dpn = P.tf_coeffs(Pn, "Pn")
    lo_t, hi_t = float(tau_search[0]), float(tau_search[1])
    check_positive("tau_search[0]", lo_t, "s")
    if not hi_t > lo_t:
        raise ParameterError("tau_search", tau_search, "(low, high) with high > low")
    # (num, den) of the outer controller, None without one
    k_coeffs = None if controller is None else P.tf_coeffs(controller, "controller")
    pts = _box_points(nb + db, edge_points)
    plants = [(p[: len(nb)], p[len(nb) :]) for p in pts]

    def stable_all(tau: float):
        Q = family(tau)
        qn, qd = P.tf_coeffs(Q, "Q")
        if k_coeffs is None:
            C = c_from_q(Q, Pn)
            cn, cd = P.tf_coeffs(C)
        for n_p, d_p in plants:
            if k_coeffs is None:
                chi = P.polyadd(P.polymul(d_p, cd), P.polymul(n_p, cn))
            else:
                k_num, k_den = k_coeffs
                t1 = P.polymul(P.polymul(P.polysub_clean(qd, qn), d_p), P.polymul(npn, k_den))
                t2 = P.polymul(P.polymul(qn, n_p), P.polymul(dpn, k_den))
                t3 = P.polymul(P.polymul(n_p, k_num), P.polymul(qd, npn))
                chi = P.polyadd(P.polyadd(t1, t2), t3)
            chi = P.trim(chi)
            if len(chi) > 1:
                r = np.roots(chi)
                if np.max(r.real) >= -1e-9 * max(1.0, float(np.max(np.abs(r)))):
                    return False, (tuple(map(float, n_p)), tuple(map(float, d_p)))
        return True, None

    ok, bad = stable_all(lo_t)
    if not ok:
        raise ParameterError(
            "tau_search[0]",
            lo_t,
            "a time constant at which every plant of the box is stable "
            "(is Pn unstable without an outer controller, or the box too wide?)",
        )
    grid = np.logspace(math.log10(lo_t), math.log10(hi_t), 41)
    last_ok = lo_t
    first_bad = None
    worst = None
    for t in grid[1:]:
        ok, bad = stable_all(float(t))
        if ok:
            last_ok = float(t)
        else:
            first_bad, worst = float(t), bad
            break
    if first_bad is None:
        return IntervalResult(math.inf, lo_t, None, len(plants))
    a, b = last_ok, first_bad
    while b / a > 1.0 + 1e-6:
        mid = math.sqrt(a * b)
        ok, bad = stable_all(mid)
        if ok:
            a = mid
        else:
            b, worst = mid, bad
    return IntervalResult(a, lo_t, worst, len(plants))
