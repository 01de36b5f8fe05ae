"""Gain design of Le-Tien & Albu-Schaeffer's cascaded controller.

Sec. IV of Le-Tien & Albu-Schaeffer, *Cascaded control using a state feedback controller
with position integrator terms for elastic joint robots*.  Per joint, with the Coriolis term neglected and the worst-case (largest) link inertia
``M``, the closed loop of the inner state feedback (eq. 10) and the outer computed-torque
loop (eq. 14) is the fifth-order linear system (eqs. 30-32)::

    J e''  + K_D e' + K_P e + K_I x + (1 + K_T) e_tau + K_S e_tau' = -(tau_f - tau_f_hat)
    M s'   + K_q s = e_tau,            s = e_q' + Lambda e_q,  e_tau = K (e - e_q)
    x' = e,                            e = theta_d - theta,  e_q = q_d - q

State ``x5 = (x, e, e', e_tau/K, e_tau'/K)`` (eq. 31); its characteristic polynomial
``(J s^3 + K_D s^2 + K_P s + K_I)(M s^2 + (M Lambda + K_q) s + K_q Lambda + K)
+ K s (K_S s + 1 + K_T)(M s^2 + (M Lambda + K_q) s + K_q Lambda)`` is affine in the five
gains, so pole placement to ``(s + p)(s^2 + 2 xi1 w1 s + w1^2)(s^2 + 2 xi2 w2 s + w2^2)``
is one 5 x 5 linear solve.

Lyapunov conditions (the reconstruction of eqs. 17-29, see docs/controllers-letien.md):
with ``V = 1/(1+K_T) [1/2 J e'^2 + J Lambda e e' + 1/2 (K_P + K_D Lambda) e^2 + K_I x e
+ 1/2 K_I Lambda x^2] + 1/2 s^T M s + (1 + K_T + K_S Lambda)/(2 K (1+K_T)) e_tau^2``
one gets ``dV/dt = -z^T H z / (1 + K_T)`` with ``z = (e', e, s, e_tau)`` per joint, and

- (18) ``V > 0``:      ``K_P Lambda + K_D Lambda^2 > K_I + J Lambda^3``
- (26) ``H_a > 0``:    ``K_D + K_S K > J Lambda`` (first entry) and
- (27)                 ``det H_a > 0``
- (29) ``H_c - H_b^T H_a^-1 H_b > 0`` (Schur complement; then ``H > 0``).
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexjoint._util import ContentCache
from flexjoint.errors import ParameterError, check_positive

__all__ = [
    "LETIEN_TABLE_I",
    "LETIEN_TABLE_III",
    "CascadeGains",
    "LyapunovCheck",
    "CascadeDesign",
    "closed_loop_matrix",
    "characteristic_polynomial",
    "place_cascade_poles",
    "check_lyapunov",
    "lyapunov_matrices",
    "worst_case_link_inertia",
    "design_cascade",
    "default_poles",
    "minimal_Kq",
    "TABLE_III_PATTERN",
    "table_iii_poles",
    "design_cache_info",
]


# content-keyed memos of the designs (flexjoint._util.ContentCache)
_MINIMAL_KQ = ContentCache()
_LINK_INERTIA = ContentCache(64)
_JOINT_DESIGN = ContentCache(1024)


def design_cache_info() -> dict:
    """Hits and misses of the content-keyed gain-design caches (``minimal_Kq``,
    ``worst_case_link_inertia``)."""
    return {
        "minimal_Kq": {"hits": _MINIMAL_KQ.hits, "misses": _MINIMAL_KQ.misses},
        "worst_case_link_inertia": {"hits": _LINK_INERTIA.hits, "misses": _LINK_INERTIA.misses},
        "joint_design": {"hits": _JOINT_DESIGN.hits, "misses": _JOINT_DESIGN.misses},
    }


def _links_key(links, samples: int, seed: int):
    """The content of a link model: its fields, and for a URDF robot the file's bytes
    (a changed file is a new robot).  None when the model cannot be keyed."""
    import dataclasses

    if not dataclasses.is_dataclass(links):
        return None
    fields = tuple(
        (f.name, repr(getattr(links, f.name)))
        for f in dataclasses.fields(links)
        if f.name != "path"
    )
    path = getattr(links, "path", None)
    digest = None
    if path is not None:
        try:
            with open(path, "rb") as fh:
                digest = hashlib.sha256(fh.read()).hexdigest()
        except OSError:
            return None
    return (type(links).__qualname__, fields, digest, samples, seed)


#: Table I (joint-1 testbed): motor inertia J [kg m^2], stiffness K [Nm/rad], link inertia [kg m^2].
LETIEN_TABLE_I = {"J": 0.6322, "K": 7743.0, "M": 0.3405}

#: Table III (DLR medical robot), seven numbers a joint; the column headings were lost in
#: the extraction.  Read here as (K_I, K_P, K_D, K_T, K_S, K_q, Lambda), the order in
#: which the paper lists the gains, which gives the most plausible poles (see
#: :func:`table_iii_poles` and docs/controllers-letien.md).
LETIEN_TABLE_III = (
    (16190, 8443, 167, 1.590, 0.0068798, 5, 2),
    (10484, 7268, 301, 2.966, 0.0182072, 5, 2),
    (11107, 7714, 330, 3.461, 0.0083539, 5, 2),
    (11634, 6346, 188, 2.495, 0.0016764, 5, 2),
    (11048, 6639, 178, 4.709, 0.0221534, 5, 2),
    (1313, 683, 4.5, 1.940, 0.0060800, 1, 0.5),
    (1336, 693, 3.9, 1.521, 0.0053030, 1, 0.5),
)

GAIN_NAMES = ("KP", "KI", "KD", "KT", "KS")


@dataclass(frozen=True)
class CascadeGains:
    """Inner-loop gains of one joint: ``KP`` [Nm/rad], ``KI`` [Nm/(rad s)], ``KD``
    [Nm s/rad], ``KT`` [-], ``KS`` [s]."""

    KP: float
    KI: float
    KD: float
    KT: float
    KS: float

    def as_tuple(self) -> tuple:
        return (self.KP, self.KI, self.KD, self.KT, self.KS)


@dataclass(frozen=True)
class LyapunovCheck:
    """Result of :func:`check_lyapunov`.

    ``conditions`` is a list of ``(name, value, margin)``: ``value`` the quantity that must
    be positive (in its own units), ``margin`` a scale-free relative margin (> 0 when the
    condition holds).  ``ok`` is True when every margin is positive.
    """

    conditions: list = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return all(m > 0 for _, _, m in self.conditions)

    def failed(self) -> list:
        return [c for c in self.conditions if not c[2] > 0]

    def __str__(self) -> str:
        rows = [
            f"{'ok ' if m > 0 else 'FAIL'} {name}: value {v:.6g}, margin {m:.3g}"
            for name, v, m in self.conditions
        ]
        return "\n".join(rows)


def _joint_params(J, K, M, Kq, Lam):
    return (
        check_positive("J", J, "kg m^2"),
        check_positive("K", K, "Nm/rad"),
        check_positive("M", M, "kg m^2"),
        check_positive("Kq", Kq, "Nm s/rad"),
        check_positive("Lambda", Lam, "1/s"),
    )


def closed_loop_matrix(J, K, M, Kq, Lam, gains: CascadeGains) -> np.ndarray:
    """State matrix ``A`` of eq. (31)-(32) for one joint, state
    ``(int e, e, e', e_tau/K, e_tau'/K)`` (``e = theta_d - theta``, Coriolis neglected).

    Parameters
    ----------
    J : motor inertia [kg m^2];  K : joint stiffness [Nm/rad];  M : link inertia [kg m^2]
    Kq : outer-loop gain [Nm s/rad];  Lam : outer-loop Lambda [1/s]
    gains : the inner-loop gains
    """
    J, K, M, Kq, Lam = _joint_params(J, K, M, Kq, Lam)
    KP, KI, KD, KT, KS = gains.as_tuple()
    # motor:  J e'' = -KI x - KP e - KD e' - (1+KT) K y - KS K y',   y = e_tau / K = e - e_q
    r3 = np.array([-KI, -KP, -KD, -(1 + KT) * K, -KS * K]) / J
    # link:   M e_q'' = K y - (M Lam + Kq) e_q' - Kq Lam e_q,  e_q = e - y
    c1, c0 = Lam + Kq / M, Kq * Lam / M
    link = np.array([0.0, -c0, -c1, K / M + c0, c1])  # e_q'' in the state
    r5 = r3 - link  # y'' = e'' - e_q''
    A = np.zeros((5, 5))
    A[0, 1] = A[1, 2] = A[3, 4] = 1.0
    A[2] = r3
    A[4] = r5
    return A


def characteristic_polynomial(J, K, M, Kq, Lam, gains: CascadeGains) -> np.ndarray:
    """Monic characteristic polynomial (highest power first) of the joint's closed loop."""
    J, K, M, Kq, Lam = _joint_params(J, K, M, Kq, Lam)
    return _charpoly(J, K, M, Kq, Lam, np.asarray(gains.as_tuple(), float))


def _charpoly(J, K, M, Kq, Lam, g):
    KP, KI, KD, KT, KS = g
    A = np.array([J, KD, KP, KI])
    L = np.array([M, M * Lam + Kq, Kq * Lam])
    LK = L + np.array([0.0, 0.0, K])
    B = np.array([K * KS, K * (1.0 + KT), 0.0])
    p = np.polyadd(np.polymul(A, LK), np.polymul(B, L))
    return p / p[0]


def place_cascade_poles(J, K, M, Kq, Lam, p, w1, xi1, w2, xi2) -> CascadeGains:
    """Pole placement of one joint (Le-Tien & Albu-Schaeffer Sec. IV).

    Solves for ``K_P, K_I, K_D, K_T, K_S`` such that the characteristic polynomial of the
    fifth-order joint model (eq. 31-32) equals
    ``(s + p)(s^2 + 2 xi1 w1 s + w1^2)(s^2 + 2 xi2 w2 s + w2^2)``.

    Parameters
    ----------
    J, K, M : motor inertia [kg m^2], joint stiffness [Nm/rad], worst-case link inertia [kg m^2]
    Kq, Lam : outer-loop gains of eq. (14) [Nm s/rad], [1/s]
    p : integrator pole [rad/s], > 0
    w1, xi1, w2, xi2 : the two complex pole pairs [rad/s], [-]

    Returns
    -------
    CascadeGains

    Raises
    ------
    ParameterError
        If the poles need a negative (or non-finite) gain; the message names the gain.

    Examples
    --------
    >>> g = place_cascade_poles(0.6322, 7743.0, 0.3405, 5.0, 2.0, 2.0, 95.0, 0.76, 180.0, 0.61)
    >>> round(g.KT, 2)
    1.6
    """
    J, K, M, Kq, Lam = _joint_params(J, K, M, Kq, Lam)
    p = check_positive("poles.p", p, "rad/s")
    w1 = check_positive("poles.w1", w1, "rad/s")
    w2 = check_positive("poles.w2", w2, "rad/s")
    xi1 = check_positive("poles.xi1", xi1)
    xi2 = check_positive("poles.xi2", xi2)
    target = np.polymul(
        [1.0, p], np.polymul([1.0, 2 * xi1 * w1, w1**2], [1.0, 2 * xi2 * w2, w2**2])
    )

    # the (un-normalised) polynomial is affine in the gains: c(g) = c0 + G g
    def raw(g):
        KP, KI, KD, KT, KS = g
        A = np.array([J, KD, KP, KI])
        L = np.array([M, M * Lam + Kq, Kq * Lam])
        B = np.array([K * KS, K * (1.0 + KT), 0.0])
        return np.polyadd(np.polymul(A, L + np.array([0.0, 0.0, K])), np.polymul(B, L))

    c0 = raw(np.zeros(5))
    G = np.column_stack([raw(np.eye(5)[k]) - c0 for k in range(5)])
    rhs = target * (J * M) - c0
    g = np.linalg.solve(G[1:], rhs[1:])
    for name, v in zip(GAIN_NAMES, g):
        if not (math.isfinite(v) and v > 0):
            raise ParameterError(
                f"poles -> {name}",
                float(v),
                f"poles giving a positive {name} (p = {p:g}, w1 = {w1:g}, xi1 = {xi1:g}, "
                f"w2 = {w2:g}, xi2 = {xi2:g} rad/s are not reachable with positive gains)",
            )
    return CascadeGains(*map(float, g))


def lyapunov_matrices(J, K, Kq, Lam, gains: CascadeGains):
    """The per-joint Hessian ``H`` (4 x 4, ``z = (e', e, s, e_tau)``) of ``-dV/dt`` and
    the matrix ``P`` of ``V = 1/2 zeta^T P zeta`` in ``zeta = (int e, e, e', e_q, e_q')``,
    both multiplied by ``(1 + K_T)`` (a positive per-joint factor)."""
    J, K, _, Kq, Lam = _joint_params(J, K, 1.0, Kq, Lam)
    KP, KI, KD, KT, KS = gains.as_tuple()
    c, b = KS * K, Lam / K
    a1, a2 = KD - J * Lam, KP * Lam - KI
    a3, a4 = (1 + KT) * Kq, (1 + KT) * Lam / K
    H = np.array(
        [
            [a1 + c, c * Lam, -c / 2, -c * b],
            [c * Lam, a2 + c * Lam**2, -c * Lam / 2, -c * Lam * b],
            [-c / 2, -c * Lam / 2, a3, c * b / 2],
            [-c * b, -c * Lam * b, c * b / 2, a4 + c * b**2],
        ]
    )
    return H


def _rel_eig(Hm):
    d = np.sqrt(np.abs(np.diag(Hm)))
    d[d == 0] = 1.0
    N = Hm / np.outer(d, d)
    return float(np.min(np.linalg.eigvalsh(N)))


def check_lyapunov(J, K, Kq, Lam, gains: CascadeGains, joint: int | None = None) -> LyapunovCheck:
    """Check the stability conditions (18), (26), (27), (29) of one joint.

    See the module docstring for ``V`` and ``H``.  Conditions with ``(name, value,
    margin)``: (18) ``K_P Lambda + K_D Lambda^2 - K_I - J Lambda^3`` (margin relative to
    ``K_I + J Lambda^3``); (26) ``K_D + K_S K - J Lambda`` (relative to ``J Lambda``);
    (27) ``det H_a`` (margin: smallest eigenvalue of the diagonally normalised ``H_a``);
    (29) smallest eigenvalue of the Schur complement ``H_c - H_b^T H_a^-1 H_b`` (margin:
    the same, normalised by its diagonal).  Requires ``K_I > 0`` and ``1 + K_T > 0``.

    Examples
    --------
    >>> g = place_cascade_poles(0.6322, 7743.0, 0.3405, 5.0, 2.0, 2.0, 95.0, 0.76, 180.0, 0.61)
    >>> check_lyapunov(0.6322, 7743.0, 5.0, 2.0, g).ok
    True
    """
    J, K, _, Kq, Lam = _joint_params(J, K, 1.0, Kq, Lam)
    KP, KI, KD, KT, KS = gains.as_tuple()
    sfx = "" if joint is None else f" [joint {joint}]"
    conds = []
    lhs, rhs = KP * Lam + KD * Lam**2, KI + J * Lam**3
    conds.append(
        (
            f"(18) V > 0: K_P Lambda + K_D Lambda^2 > K_I + J Lambda^3{sfx}",
            lhs - rhs,
            (lhs - rhs) / rhs if KI > 0 else -1.0,
        )
    )
    if not KI > 0:
        conds.append((f"K_I > 0{sfx}", KI, -1.0))
    if not 1 + KT > 0:
        conds.append((f"1 + K_T > 0{sfx}", 1 + KT, -1.0))
    H = lyapunov_matrices(J, K, Kq, Lam, gains)
    Ha, Hb, Hc = H[:2, :2], H[:2, 2:], H[2:, 2:]
    v26 = KD + KS * K - J * Lam
    conds.append((f"(26) H_a > 0: K_D + K_S K > J Lambda{sfx}", v26, v26 / (J * Lam)))
    det = float(np.linalg.det(Ha))
    conds.append((f"(27) H_a > 0: det H_a > 0{sfx}", det, _rel_eig(Ha) if Ha[0, 0] > 0 else -1.0))
    if det > 0 and Ha[0, 0] > 0:
        S = Hc - Hb.T @ np.linalg.solve(Ha, Hb)
        conds.append(
            (
                f"(29) Schur complement H_c - H_b^T H_a^-1 H_b > 0{sfx}",
                float(np.min(np.linalg.eigvalsh(S))),
                _rel_eig(S),
            )
        )
    else:
        conds.append((f"(29) Schur complement H_c - H_b^T H_a^-1 H_b > 0{sfx}", float("nan"), -1.0))
    return LyapunovCheck(conds)


def worst_case_link_inertia(links, samples: int = 256, seed: int = 0) -> np.ndarray:
    """Largest diagonal entry ``M_ii(q)`` of the link mass matrix over ``samples``
    configurations drawn uniformly in [-pi, pi] (exact for independent inertias)."""
    from flexjoint.models.robots import InertiaLinks

    if isinstance(links, InertiaLinks):
        return np.asarray(links.J, float)
    key = _links_key(links, samples, seed)
    if key is None:
        return _worst_case_link_inertia(links, samples, seed)
    return _LINK_INERTIA.get(key, lambda: _worst_case_link_inertia(links, samples, seed)).copy()


def _worst_case_link_inertia(links, samples: int, seed: int) -> np.ndarray:
    model = links.build()
    rng = np.random.default_rng(seed)
    n = links.n
    best = np.diag(np.asarray(model.mass_matrix(np.zeros(n)))).copy()
    for _ in range(samples):
        q = rng.uniform(-np.pi, np.pi, n)
        best = np.maximum(best, np.diag(np.asarray(model.mass_matrix(q))))
    return best


#: The Table III pole pattern of joint 1 relative to its joint-mode frequency
#: w0 = sqrt(K (1/J + 1/M)) = 187.05 rad/s (Table I): w1 = 95.155, w2 = 179.635 rad/s.
TABLE_III_PATTERN = {
    "a": 95.155 / 187.0502,
    "xi1": 0.76090,
    "b": 179.635 / 187.0502,
    "xi2": 0.60762,
}


def default_poles(J, K, M, Lambda: float = 5.0) -> dict:
    """Default design poles of one joint: the Table III pattern scaled to the joint.

    With the joint-mode frequency ``w0 = sqrt(K (1/J + 1/M))`` [rad/s]:
    ``w1 = 0.5087 w0`` (``xi1 = 0.761``), ``w2 = 0.9604 w0`` (``xi2 = 0.608``), and the
    integrator pole ``p = Lambda`` (the paper's joint 1: ``p ~ Lambda = 2``).  On Table I
    this is exactly the pole set of Table III row 1.  The pattern gives positive gains
    and satisfies the Lyapunov conditions for link/motor inertia ratios ``M/J`` of
    about 0.3-0.9 (given a large enough ``K_q``, see :func:`minimal_Kq`); the poles stay
    below the joint mode, far below the Nyquist rate of a 3 kHz inner loop as long as
    ``w0 << 2 pi 1500``.

    Parameters
    ----------
    J, K, M : motor inertia [kg m^2], stiffness [Nm/rad], worst-case link inertia [kg m^2]
    Lambda : outer-loop Lambda [1/s]
    """
    J = check_positive("J", J, "kg m^2")
    K = check_positive("K", K, "Nm/rad")
    M = check_positive("M", M, "kg m^2")
    Lambda = check_positive("Lambda", Lambda, "1/s")
    w0 = math.sqrt(K * (1.0 / J + 1.0 / M))
    t = TABLE_III_PATTERN
    return {
        "p": float(Lambda),
        "w1": t["a"] * w0,
        "xi1": t["xi1"],
        "w2": t["b"] * w0,
        "xi2": t["xi2"],
    }


def _lyap_ok(J, K, M, Kq, Lam, poles) -> bool:
    try:
        g = place_cascade_poles(J, K, M, Kq, Lam, **poles)
    except ParameterError:
        return False
    return check_lyapunov(J, K, Kq, Lam, g).ok


def minimal_Kq(J, K, M, Lambda: float, poles: dict | None = None, margin: float = 1.5) -> float:
    """Smallest outer-loop gain ``K_q`` [Nm s/rad] for which the pole placement of one
    joint has positive gains and passes every Lyapunov condition, times ``margin``.

    Why the smallest: the Lyapunov condition (29) needs ``K_q`` above roughly
    ``K_S K / (4 (1 + K_T))`` (the paper's joint 1 with the Table III poles: 1.42; Table III
    uses 5), while the
    damping term ``K_q s`` of eq. (14), sampled at the 1 kHz outer rate, acts on the
    *smallest* effective link inertia of the joint's direction (on the Panda at q2 ~ 0
    the anti-phase mode of the collinear joints 1 and 3 has ~0.04 kg m^2 against
    M_11 = 3.6): there ``K_q / M_eff`` must stay well below the outer rate.  Found by
    bisection on a log scale over ``[1e-3, 1e3] M`` (the poles are re-placed at every
    trial; a 61-point log grid first, then bisection below the first admissible point).
    Raises ParameterError if no ``K_q`` in that range works.
    """
    J = check_positive("J", J, "kg m^2")
    K = check_positive("K", K, "Nm/rad")
    M = check_positive("M", M, "kg m^2")
    Lambda = check_positive("Lambda", Lambda, "1/s")
    margin = check_positive("margin", margin)
    P = default_poles(J, K, M, Lambda) if poles is None else poles
    try:
        pkey = tuple(sorted((str(k), float(v)) for k, v in dict(P).items()))
    except (TypeError, ValueError):
        pkey = None
    if pkey is None:
        return _minimal_Kq(J, K, M, Lambda, P, margin)
    key = (J, K, M, Lambda, pkey, margin)
    return _MINIMAL_KQ.get(key, lambda: _minimal_Kq(J, K, M, Lambda, P, margin))


def _minimal_Kq(J, K, M, Lambda, P, margin) -> float:
    grid = M * np.logspace(-3, 3, 61)
    ok = [i for i, kq in enumerate(grid) if _lyap_ok(J, K, M, kq, Lambda, P)]
    if not ok:
        raise ParameterError(
            "Kq",
            "auto",
            f"a K_q in [{grid[0]:.3g}, {grid[-1]:.3g}] Nm s/rad "
            f"satisfying the Lyapunov conditions for J = {J:g}, K = {K:g}, "
            f"M = {M:g} (none found: change the poles or the drive)",
        )
    if ok[0] == 0:
        return float(grid[0]) * margin
    lo, hi = float(grid[ok[0] - 1]), float(grid[ok[0]])
    while hi / lo > 1.001:
        mid = math.sqrt(lo * hi)
        if _lyap_ok(J, K, M, mid, Lambda, P):
            hi = mid
        else:
            lo = mid
    return hi * margin


def _legacy_poles(J, K, M, Lambda):
    """The earlier heuristic (pairs relative to sqrt(K/M) with w1 w2 = 0.75 K/M), kept as
    the fallback of :func:`design_cascade` for joints whose link/motor inertia ratio is
    outside the range of the scaled Table III pattern (e.g. M/J > 1)."""
    xi1, xi2, ab = 0.76, 0.61, 0.75
    wl = math.sqrt(K / M)
    T = 1.71 * (1.0 + M / J) - 4 * xi1 * xi2 * ab + ab**2
    b = (
        1.19
        if (T * T < 4 * ab**2 or M / J < 0.54)
        else math.sqrt((T + math.sqrt(T * T - 4 * ab**2)) / 2.0)
    )
    return {"p": 5.0, "w1": ab / b * wl, "xi1": xi1, "w2": b * wl, "xi2": xi2}


def _auto_poles(J, K, M, Lambda, Kq):
    P = default_poles(J, K, M, Lambda)
    if isinstance(Kq, str) or _lyap_ok(J, K, M, Kq, Lambda, P):
        return P
    try:
        place_cascade_poles(J, K, M, Kq, Lambda, **P)
        return P  # positive gains: let the Lyapunov check report
    except ParameterError:
        return _legacy_poles(J, K, M, Lambda)


def _joint_design(J, K, M, Kq, Lam, poles: dict, joint: int) -> tuple[CascadeGains, list]:
    """Pole placement and Lyapunov conditions of one joint (``design_cascade``'s work per
    joint), computed once per content of its inputs (:data:`_JOINT_DESIGN`): the runs of
    a sweep, and a scenario's validation and build, ask for the same joints again."""

    def compute() -> tuple[CascadeGains, tuple]:
        g = place_cascade_poles(J, K, M, Kq, Lam, **poles)
        return g, tuple(check_lyapunov(J, K, Kq, Lam, g, joint=joint).conditions)

    try:
        key = (
            *(float(v) for v in (J, K, M, Kq, Lam)),
            tuple(sorted((str(k), float(v)) for k, v in poles.items())),
            int(joint),
        )
    except (TypeError, ValueError):  # not plain numbers: computed (and checked) each time
        g, conds = compute()
    else:
        g, conds = _JOINT_DESIGN.get(key, compute)
    return g, list(conds)  # a new list: the caller's design cannot change the cached one


@dataclass(frozen=True)
class CascadeDesign:
    """Per-joint gains (arrays of n) and the Lyapunov check of every joint."""

    KP: np.ndarray
    KI: np.ndarray
    KD: np.ndarray
    KT: np.ndarray
    KS: np.ndarray
    Kq: np.ndarray
    Lambda: np.ndarray
    M: np.ndarray
    poles: tuple
    check: LyapunovCheck

    def joint(self, i: int) -> CascadeGains:
        return CascadeGains(self.KP[i], self.KI[i], self.KD[i], self.KT[i], self.KS[i])


def _vec(name, v, n, unit):
    from flexjoint.errors import check_vector

    arr = check_vector(name, v, n, unit)
    if np.any(arr <= 0):
        raise ParameterError(name, v, f"{n} positive numbers [{unit}]")
    return arr


def design_cascade(
    robot,
    Kq: Any = 5.0,
    Lambda: Any = 5.0,
    poles: Sequence[dict] | dict | None = None,
    M: Any = None,
    checked: bool = True,
    Kq_margin: float = 1.5,
) -> CascadeDesign:
    """Design the inner-loop gains of every joint of ``robot`` by pole placement.

    Parameters
    ----------
    robot : FlexibleJointRobot (J = drive.B, K = drive.K per joint)
    Kq, Lambda : outer-loop gains of eq. (14), scalar or per joint [Nm s/rad], [1/s];
        ``Kq = "auto"``: per joint ``Kq_margin`` times :func:`minimal_Kq` (the smallest
        ``K_q`` passing the Lyapunov conditions; recommended for multi-DOF arms)
    poles : one dict ``{p, w1, xi1, w2, xi2}`` for all joints, a list of n, or None for
        :func:`default_poles` of each joint (the Table III pattern scaled to the joint;
        with a numeric ``Kq`` for which that pattern needs a non-positive gain, the earlier
        heuristic relative to ``sqrt(K/M)`` is used for that joint)
    Kq_margin : factor on the minimal ``K_q`` with ``Kq = "auto"``
    M : worst-case link inertia per joint [kg m^2]; default :func:`worst_case_link_inertia`
    checked : raise :class:`ParameterError` when a Lyapunov condition fails

    Returns
    -------
    CascadeDesign
    """
    n = robot.n
    auto = isinstance(Kq, str)
    if auto and Kq != "auto":
        raise ParameterError("Kq", Kq, '"auto" or positive numbers [Nm s/rad]')
    Lam = _vec("Lambda", Lambda, n, "1/s")
    Mw = worst_case_link_inertia(robot.links) if M is None else _vec("M", M, n, "kg m^2")
    J = np.array([d.B for d in robot.drives])
    K = np.array([d.K for d in robot.drives])
    Kq_in = Kq if auto else _vec("Kq", Kq, n, "Nm s/rad")
    if poles is None:
        plist = [_auto_poles(J[i], K[i], Mw[i], Lam[i], Kq if auto else Kq_in[i]) for i in range(n)]
    elif isinstance(poles, dict):
        plist = [poles] * n
    else:
        plist = list(poles)
        if len(plist) != n:
            raise ParameterError("poles", f"{len(plist)} entries", f"{n} (one per joint)")
    for i, pi in enumerate(plist):
        if not isinstance(pi, dict) or set(pi) != {"p", "w1", "xi1", "w2", "xi2"}:
            raise ParameterError(f"poles[{i}]", pi, "a dict with keys p, w1, xi1, w2, xi2")
    Kq = (
        np.array([minimal_Kq(J[i], K[i], Mw[i], Lam[i], plist[i], Kq_margin) for i in range(n)])
        if auto
        else Kq_in
    )
    rows, conds = [], []
    for i in range(n):
        pi = plist[i]
        if not isinstance(pi, dict) or set(pi) != {"p", "w1", "xi1", "w2", "xi2"}:
            raise ParameterError(f"poles[{i}]", pi, "a dict with keys p, w1, xi1, w2, xi2")
        g, joint_conds = _joint_design(J[i], K[i], Mw[i], Kq[i], Lam[i], pi, i)
        rows.append(g.as_tuple())
        conds += joint_conds
    check = LyapunovCheck(conds)
    if checked and not check.ok:
        name, value, margin = check.failed()[0]
        raise ParameterError(
            "gains",
            f"{name}: value {value:.6g}, margin {margin:.3g}",
            "gains satisfying the Lyapunov conditions (18), (26), (27), (29)",
        )
    G = np.array(rows)  # one row (KP, KI, KD, KT, KS) per joint
    KP, KI, KD, KT, KS = (G[:, k].copy() for k in range(5))
    return CascadeDesign(KP, KI, KD, KT, KS, Kq, Lam, Mw, tuple(plist), check)


def table_iii_poles(
    row: Sequence[float], J: float, K: float, M: float, order: str = "KI,KP,KD,KT,KS,Kq,Lambda"
) -> np.ndarray:
    """Closed-loop poles of one Table III row read in the given column ``order``, with the
    joint parameters ``J, K, M`` (Table I for joint 1)."""
    names = [s.strip() for s in order.split(",")]
    if sorted(names) != sorted(["KI", "KP", "KD", "KT", "KS", "Kq", "Lambda"]) or len(row) != 7:
        raise ParameterError(
            "order", order, "a permutation of KI,KP,KD,KT,KS,Kq,Lambda for 7 numbers"
        )
    v = dict(zip(names, map(float, row)))
    g = CascadeGains(v["KP"], v["KI"], v["KD"], v["KT"], v["KS"])
    return np.roots(characteristic_polynomial(J, K, M, v["Kq"], v["Lambda"], g))
