"""Friction from a rig's log: the static map from velocity plateaus, LuGre's bristle
parameters from pre-sliding.

**Static map.**  At a constant motor speed ``v`` the motor torque minus the joint
torque is the friction (``B theta'' = 0``), the Stribeck curve with load term of
:class:`~flexjoint.models.Friction`:

    F(v) = sgn(v) (f_c + f_l |tau_s| + (f_s - f_c) exp(-(v/v_s)^2)) + f_v v.

Each plateau gives one point (mean of ``u - tau_s`` and the plateau's speed, from the
angle travelled); ``f_c``, ``f_s - f_c``, ``f_v`` (and ``f_l`` when the plateaus carry
different loads ``|tau_s|``) enter linearly, ``v_s`` by a one-dimensional search
(variable projection); intervals from the Jacobian of all five.  Without plateaus
below and around ``v_s`` the Stribeck part is not determined and the map falls back to
Coulomb + viscous.

**Pre-sliding.**  Under a small torque oscillation the motor does not slide: the
bristles deflect, ``z`` follows the LuGre law ``dz/dt = v - sigma0 |v| z / g(v)`` (with
the identified level ``g``) and the friction is ``sigma0 z + sigma1 dz/dt + f_v v``.
The windows are found where the torque oscillates below the friction level and the
motor does not travel (:func:`find_presliding`: its net displacement within half its
range plus a few encoder counts; the range itself is not bounded), or given (the
segments of a plan, ``--plan plan.json``).  With the measured motion, ``z`` is
integrated at the actual stamps for a trial ``sigma0`` (the chord velocity of the
angle, so the linear part is the displacement itself), and
``u - tau_s = B theta'' + sigma0 z + sigma1 dz/dt + f_v v + c`` is solved for
``sigma1``, ``B`` and ``c`` after the smoothing kernel of
:mod:`flexjoint.identify.motion` is applied to every term (the held command integrated
exactly over each tick, so its half-sample does not bias ``sigma1``; the measurements
taken ``delay`` rows late); ``sigma0`` minimises the residual.  LuGre is reported only
when the data support it (a pre-sliding window, a displacement of many encoder counts,
determined intervals); otherwise the result is a Stribeck (or Coulomb) model and a
warning says why.

**LuGre from motion.**  A log without plateaus is fitted over its own motion
(:mod:`flexjoint.identify.motion`); when it holds velocity reversals, the bristle state
is integrated over the whole log and ``sigma0``, ``sigma1`` are fitted on every row
(:func:`_lugre_from_motion`), otherwise they are reported as not determined.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from flexjoint.errors import ParameterError

from .data import MeasuredData
from .motion import _T19_OVER_Z, JACKKNIFE_BLOCKS, timing_bias
from .numerics import gram, lstsq, pinv_sym
from .result import Identification
from .stats import Z95, hac_covariance, resolution

__all__ = [
    "identify_friction",
    "identify_friction_motion",
    "find_plateaus",
    "find_presliding",
    "Plateau",
    "stribeck",
]

#: shortest usable plateau [s]
MIN_PLATEAU = 0.4


class Plateau(tuple):
    """``(t0, t1, v, F, load, sigma_F)``: window [s], speed [rad/s], friction [Nm],
    mean ``|tau_s|`` [Nm], standard error of ``F`` [Nm]."""

    __slots__ = ()

    @property
    def v(self) -> float:
        return self[2]

    @property
    def F(self) -> float:
        return self[3]


def stribeck(v, f_c, f_s, v_s, f_v, f_l=0.0, load=0.0) -> np.ndarray:
    """Steady friction magnitude with the sign of ``v`` (the motor torque needed to hold
    speed ``v``): ``sgn(v) (f_c + f_l load + (f_s - f_c) e^{-(v/v_s)^2}) + f_v v``."""
    v = np.asarray(v, float)
    return (
        np.sign(v) * (f_c + f_l * np.asarray(load, float) + (f_s - f_c) * np.exp(-((v / v_s) ** 2)))
        + f_v * v
    )


def _friction_signal(data: MeasuredData, delay: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(theta, F, tau_s)`` aligned: the measured angle and joint torque shifted back by
    ``delay`` samples against the command, ``F = u - tau_s``."""
    n = len(data) - delay
    th = data.theta[delay : delay + n]
    ts = data.tau_s[delay : delay + n] if data.tau_s is not None else np.zeros(n)
    return th, data.u[:n] - ts, ts


def find_plateaus(
    t: np.ndarray, theta: np.ndarray, F: np.ndarray, tau_s: np.ndarray, windows=None
) -> list[Plateau]:
    """Plateaus of constant speed: the given ``windows`` (``(t0, t1)`` pairs), or runs of
    at least :data:`MIN_PLATEAU` seconds where the speed over 0.1 s windows stays within
    3 % (plus two encoder counts) of its median.  The first half and the last 5 % of each
    run are dropped (the friction settles over a few bristle deflections after the speed
    is reached), and so is a plateau whose friction still drifts between its
    two halves (the bristles have not reached steady sliding)."""
    Ts = float(t[1] - t[0])
    q = resolution(theta)
    out: list[Plateau] = []
    if windows is None:
        W = max(int(round(0.1 / Ts)), 2)
        if theta.size < 4 * W:
            return []
        v = (theta[W:] - theta[:-W]) / (W * Ts)
        tv = t[: v.size] + 0.5 * W * Ts
        steady = np.zeros(v.size, bool)
        dv = np.abs(v[W:] - v[:-W])
        tol = 0.03 * np.abs(v[W:]) + 2.0 * q / (W * Ts) + 1e-12
        steady[W:] = (dv < tol) & (np.abs(v[W:]) > 10.0 * q / (W * Ts) + 1e-12)
        runs = []
        k = 0
        while k < steady.size:
            if steady[k]:
                j = k
                while j < steady.size and steady[j] and np.sign(v[j]) == np.sign(v[k]):
                    j += 1
                runs.append((float(tv[k]), float(tv[j - 1])))
                k = j
            else:
                k += 1
        windows = [(a, b) for a, b in runs if b - a >= MIN_PLATEAU]
    for a, b in windows:
        span = b - a
        a2, b2 = a + 0.5 * span, b - 0.05 * span
        k = (t >= a2) & (t <= b2)
        if k.sum() < 20:
            continue
        idx = np.flatnonzero(k)
        dt = t[idx[-1]] - t[idx[0]]
        vv = (theta[idx[-1]] - theta[idx[0]]) / dt
        if abs(vv) * dt < 20 * q:  # fewer than 20 counts travelled: no plateau
            continue
        Fk = F[k]
        n_eff = max(k.sum() / 50.0, 2.0)
        half = Fk.size // 2
        se = float(Fk.std() / math.sqrt(n_eff)) + 1e-9
        drift = abs(float(Fk[half:].mean() - Fk[:half].mean()))
        if drift > 4.0 * se * math.sqrt(2.0) and drift > 0.01 * abs(float(Fk.mean())):
            continue  # the friction is still settling (bristles not in steady sliding)
        out.append(
            Plateau(
                (
                    float(a2),
                    float(b2),
                    float(vv),
                    float(Fk.mean()),
                    float(np.mean(np.abs(tau_s[k]))),
                    se,
                )
            )
        )
    return out


def _fit_static(pl: list[Plateau], with_load: bool) -> dict[str, Any]:
    from scipy.optimize import minimize_scalar

    v = np.array([p[2] for p in pl])
    F = np.array([p[3] for p in pl])
    ld = np.array([p[4] for p in pl])
    sg = np.array([p[5] for p in pl])
    sgn = np.sign(v)

    def design(vs: float) -> np.ndarray:
        cols = [sgn, sgn * np.exp(-((v / vs) ** 2)), v]
        if with_load:
            cols.append(sgn * ld)
        return np.column_stack(cols) / sg[:, None]

    def cost(logvs: float) -> float:
        X = design(math.exp(logvs))
        p, _ = lstsq(X, F / sg)
        e = F / sg - np.einsum("ij,j->i", X, p)
        return float(np.einsum("i,i", e, e))

    av = np.abs(v)
    lo, hi = math.log(av.min() * 0.3), math.log(av.max() * 0.5)
    grid = np.linspace(lo, hi, 40)
    costs = [cost(g) for g in grid]
    i = int(np.argmin(costs))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    res = minimize_scalar(cost, bounds=(a, b), method="bounded", options={"xatol": 1e-6})
    vs = math.exp(float(res.x))
    X = design(vs)
    lin, _ = lstsq(X, F / sg)
    f_c, dfs, f_v = (float(x) for x in lin[:3])
    f_l = float(lin[3]) if with_load else 0.0
    theta = np.array([f_c, f_c + dfs, vs, f_v, f_l])

    def model(th: np.ndarray) -> np.ndarray:
        return stribeck(v, th[0], th[1], th[2], th[3], th[4], ld) / sg

    r0 = F / sg - model(theta)
    J = np.zeros((v.size, 5))
    for j in range(5):
        hj = 1e-6 * max(abs(theta[j]), 1e-6)
        tp = theta.copy()
        tp[j] += hj
        J[:, j] = -(model(tp) - model(theta)) / hj
    if not with_load:
        J = J[:, :4]
    dof = max(v.size - J.shape[1], 1)
    s2 = max(float(np.einsum("i,i", r0, r0)) / dof, 1.0)
    cov = pinv_sym(gram(J)) * s2
    std = np.sqrt(np.clip(np.diag(cov), 0, np.inf))
    if not with_load:
        std = np.r_[std, math.nan]
    return {"theta": theta, "std": std, "chi2_dof": s2, "grid_cost": (grid, costs)}


#: the net travel a pre-sliding window may show, in encoder counts (beyond half its range)
PRESLIDING_COUNTS = 3
#: the largest torque span of a pre-sliding window, in friction levels: an oscillation
#: of up to half the break-away torque spans one level; a reversal while sliding spans
#: 2 f_c, at least 1.33 levels for f_s up to 1.5 f_c
SPAN = 1.2


def find_presliding(
    t: np.ndarray,
    theta: np.ndarray,
    F: np.ndarray,
    f_level: float,
    windows=None,
    quantum: float = 0.0,
) -> list[tuple[float, float]]:
    """Pre-sliding windows: the given ones, or runs of at least 2 s in which

    - the torque oscillates: its standard deviation is above 5 % of the friction level
      ``f_level`` and, averaged over 50 ms, it crosses its median four times or more
      (two cycles; a reversal crosses it once),
    - it stays below the level: its span (0.5 to 99.5 percentile) is below
      :data:`SPAN` levels, so the motor cannot break away (a reversal while sliding
      swings the friction by ``2 f_c``), and
    - the motor does not travel: the net displacement (means of the first and the last
      0.1 s) is at most half the run's range plus :data:`PRESLIDING_COUNTS` encoder
      counts (``quantum``, the encoder resolution [rad]).

    The range of the motion itself is not bounded: a soft bristle under half the
    break-away torque may deflect by hundreds of counts."""
    if windows is not None:
        return list(windows)
    Ts = float(np.median(np.diff(t)))
    W = max(int(round(1.0 / Ts)), 16)
    edge = max(int(round(0.1 / Ts)), 2)
    slack = PRESLIDING_COUNTS * max(quantum, 0.0)

    box = np.ones(max(int(round(0.05 / Ts)), 1))
    box /= box.size

    def still(k: int, j: int) -> bool:
        th, f = theta[k:j], F[k:j]
        lo, hi = np.percentile(f, [0.5, 99.5])
        net = abs(float(np.mean(th[-edge:]) - np.mean(th[:edge])))
        return bool(hi - lo < SPAN * f_level and net <= 0.5 * float(np.ptp(th)) + slack)

    def oscillates(k: int, j: int) -> bool:
        f = F[k:j]
        if not np.std(f) > 0.05 * f_level:
            return False
        sm = np.convolve(f - np.median(f), box, mode="valid")
        sm = sm[sm != 0.0]
        return int(np.count_nonzero(np.diff(np.sign(sm)))) >= 4

    out = []
    k = 0
    while k + 2 * W <= theta.size:
        j = k + 2 * W
        if oscillates(k, j) and still(k, j):
            while j + W <= theta.size and still(k, j + W):
                j += W
            out.append((float(t[k]), float(t[j - 1])))
            k = j
        else:
            k += W
    return out


def _lugre_z(dtheta: np.ndarray, dt: np.ndarray, a: np.ndarray, z0: float) -> np.ndarray:
    """Bristle deflection at the stamps: ``dz/dt = v - a z`` integrated exactly over each
    interval with the chord velocity ``v = dtheta / dt`` of the measured angle held over
    it (so that the linear part is the displacement itself, the encoder's quantisation
    not accumulated) and the decay rate ``a = sigma0 |v| / g`` of each interval."""
    ad = a[:-1] * dt
    e = np.exp(-ad)
    small = ad < 1e-9
    gain = np.where(small, 1.0, (1.0 - e) / np.where(small, 1.0, ad))  # per unit dtheta
    # z[k+1] = e[k] z[k] + inc[k] for every k at once: a prefix scan (log2 n passes) of
    # the affine steps, (A2, B2) after (A1, B1) = (A2 A1, A2 B1 + B2)
    A, Bc = e.copy(), gain * dtheta
    d = 1
    while d < A.size:
        Bc[d:] = A[d:] * Bc[:-d] + Bc[d:]
        A[d:] = A[d:] * A[:-d]
        d *= 2
    z = np.empty(dt.size + 1)
    z[0] = z0
    z[1:] = A * z0 + Bc
    return z


def _profile_sigma0(regress, s_guess: float, span: float, points: int):
    """``sigma0`` by variable projection: the residual of ``regress(sigma0)`` (linear in
    the other parameters) on a log grid ``s_guess / span .. s_guess * span``, refined by
    a bounded search; returns ``(s0, p, e, X, H, std, rel)`` with ``std`` the sandwich
    standard deviations of ``p`` and ``rel`` the relative standard deviation of the
    effective stiffness ``s0 p[0]``."""
    from scipy.optimize import minimize_scalar

    def cost(logs0: float) -> float:
        _p, e, _, _ = regress(math.exp(logs0))
        # p[0] multiplies sigma0 z: at the optimum it is 1 (the bristle force itself)
        return float(np.einsum("i,i", e, e))

    grid = np.linspace(math.log(s_guess / span), math.log(s_guess * span), points)
    costs = [cost(gv) for gv in grid]
    i = int(np.argmin(costs))
    res = minimize_scalar(
        cost,
        bounds=(grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]),
        method="bounded",
        options={"xatol": 1e-5},
    )
    s0 = math.exp(float(res.x))
    p, e, X, H = regress(s0)
    # the bristle force enters as c * sigma0 z: the effective stiffness is c * sigma0 at
    # small deflection; report sigma0 c and its interval from the sandwich covariance
    cov = hac_covariance(X, e, H)
    std = np.sqrt(np.clip(np.diag(cov), 0, np.inf))
    # the width of the cost valley in sigma0 (profile) adds to the interval
    c0 = float(res.fun)
    dof = max(e.size - X.shape[1] - 1, 1)
    s2 = c0 / dof
    h = 0.02
    cp = cost(float(res.x) + h)
    cm = cost(float(res.x) - h)
    curv = (cp + cm - 2 * c0) / (h * h)
    var_log = 2.0 * s2 / curv if curv > 0 else math.inf
    if i in (0, grid.size - 1):  # the valley's floor is outside the grid
        var_log = math.inf
    # the residual is strongly coloured (the deflection is a slow signal): the profile's
    # white-noise variance is widened by the residual's correlation length; the
    # coefficient's own variance is already the sandwich (Newey-West) one
    n_corr = _corr_len(e)
    rel = math.sqrt(var_log * n_corr + (std[0] / max(abs(p[0]), 1e-12)) ** 2)
    return s0, p, e, X, H, std, rel


def _fit_presliding(
    data: MeasuredData, windows, static: dict, B: float | None, delay: int, timing=(0.0, None)
) -> dict[str, Any] | None:
    """LuGre's ``sigma0``, ``sigma1`` (and ``B``, an offset) from the pre-sliding
    windows, with the smoothing kernel of :mod:`flexjoint.identify.motion` at the actual
    stamps: the held command integrated exactly over each tick (its half-sample), the
    measurements taken ``delay`` rows late, ``theta''`` by parts, and every regressor
    (the bristle force ``sigma0 z``, its rate, ``f_v v``) smoothed by the same kernel."""

    from .motion import _lp_derivative, prepare_motion

    f_c, f_s, v_s, f_v, f_l = static["values"]
    rows = []
    for a, b in windows:
        k = np.flatnonzero((data.t >= a) & (data.t <= b))
        if k.size < 200:
            continue
        sl = slice(int(k[0]), min(int(k[-1]) + 1 + delay, len(data)))
        ts_w = None if data.tau_s is None else data.tau_s[sl]
        try:
            sig = prepare_motion(
                data.t[sl],
                data.u[sl],
                data.theta[sl],
                ts_w,
                None,
                delay,
                shift_s=timing[0],
                timing_s=timing[1],
            )
        except ParameterError:
            continue
        m = sig.v_all.size
        tk = data.t[sl][:m]
        th = data.theta[sl][delay : delay + m]
        load = sig.load_all
        w = max(2, int(round(0.5 * sig.kernel.idx.shape[1] / 2)))
        v_sm = _lp_derivative(tk, th, min(w, (m - 1) // 2))
        g = f_c + f_l * load + (f_s - f_c) * np.exp(-((v_sm / v_s) ** 2))
        g = np.maximum(g, 1e-9)
        c = sig.kernel.centres
        target = sig.y - f_v * sig.smooth(sig.v_all)
        rows.append(
            {
                "sig": sig,
                "dth": np.diff(th),
                "dt": np.diff(tk),
                "v_sm": v_sm,
                "g": g,
                "F0": float(
                    np.mean(
                        (data.u[sl][:m] - (0.0 if ts_w is None else ts_w[delay : delay + m]))[:20]
                    )
                ),
                "target": target,
                "rate": sig.u_rate,
                "plot": (th[c], sig.v, sig.a, g[c], target),
            }
        )
    if not rows:
        return None
    rng = max(float(np.ptp(r["plot"][0])) for r in rows)

    def regress(sigma0: float):
        Xs, Ys = [], []
        for r in rows:
            sig, g0 = r["sig"], float(r["g"][0])
            z0 = float(np.clip(r["F0"] / sigma0, -0.9 * g0 / sigma0, 0.9 * g0 / sigma0))
            decay = sigma0 * np.abs(r["v_sm"]) / r["g"]
            z = _lugre_z(r["dth"], r["dt"], decay, z0)
            zd = sig.v_all - decay * z
            cols = [sigma0 * sig.smooth(z), sig.smooth(zd), np.ones_like(sig.y)]
            Y = r["target"]
            if B is None:
                cols.insert(2, sig.a)
            else:
                Y = Y - B * sig.a
            Xs.append(np.column_stack(cols))
            Ys.append(Y)
        X = np.vstack(Xs)
        Y = np.concatenate(Ys)
        p, H = lstsq(X, Y)
        e = Y - np.einsum("ij,j->i", X, p)
        return p, e, X, H

    # the scale of sigma0: the force amplitude over the displacement amplitude
    F_amp = max(float(np.ptp(r["target"])) for r in rows)
    s0, p, e, X, H, std, rel = _profile_sigma0(regress, F_amp / max(rng, 1e-12), 30.0, 31)
    sigma0 = s0 * float(p[0])
    sigma1 = float(p[1])
    s1_std = float(std[1])
    # the timing bound: the coefficients' change when the measurements move by the
    # timing uncertainty against the command (at the fitted sigma0)
    delta = max(float(r["sig"].timing_s) for r in rows)
    dp = timing_bias(X, np.concatenate([r["rate"] for r in rows]), delta, _solver(H))
    out = {
        "sigma0": sigma0,
        "sigma0_std": abs(sigma0) * rel,
        "sigma0_sys": abs(s0 * float(dp[0])),
        "sigma1": sigma1,
        "sigma1_std": s1_std,
        "sigma1_sys": float(dp[1]),
        "timing_s": delta,
        "range": rng,
        "B": float(p[2]) if B is None else B,
        "windows": windows,
        "rows": [r["plot"] for r in rows],
        "rms": math.sqrt(float(np.einsum("i,i", e, e)) / e.size),
    }
    return out


def _lugre_intervals(lugre: dict) -> dict[str, tuple[float, float]]:
    """95 % intervals of sigma0, sigma1: the statistical half-width plus the timing
    bound (:func:`flexjoint.identify.motion.timing_bias`)."""
    out = {}
    for k in ("sigma0", "sigma1"):
        half = Z95 * lugre[k + "_std"] + abs(lugre.get(k + "_sys", 0.0))
        out[k] = (lugre[k] - half, lugre[k] + half)
    return out


def _systematic_note(lugre: dict) -> dict[str, float]:
    return {
        "timing_s": float(lugre["timing_s"]),
        "sigma0": abs(float(lugre["sigma0_sys"])),
        "sigma1": abs(float(lugre["sigma1_sys"])),
    }


def _solver(H: np.ndarray):
    """``db -> H^-1 db`` (the change of an unconstrained least-squares fit with the
    information matrix ``H`` when its ``X' y`` changes by ``db``)."""
    Hi = pinv_sym(H)
    return lambda db: np.einsum("ij,j->i", Hi, db)


def _corr_len(e: np.ndarray) -> float:
    x = e - e.mean()
    n = x.size
    f = np.fft.rfft(x, n=2 * n)
    acf = np.fft.irfft(f * np.conj(f))[: min(n, 5000)]
    if acf[0] <= 0:
        return 1.0
    acf = acf / acf[0]
    below = np.flatnonzero(acf < 0.05)
    l0 = int(below[0]) if below.size else acf.size
    return float(1.0 + 2.0 * np.sum(acf[1:l0]))


def identify_friction(
    data: MeasuredData,
    B: float | None = None,
    delay: int | None = None,
    plateaus: list[tuple[float, float]] | None = None,
    presliding: list[tuple[float, float]] | None = None,
    motion: bool = True,
    held_out: Sequence[MeasuredData] = (),
    latency_s: float | None = None,
    latency_tol_s: float | None = None,
) -> Identification:
    """Identify the motor friction from ``data`` (see the module docstring).

    A log without a plateau experiment (fewer than 3 plateaus, or plateaus of one sign
    only) is fitted over its own motion instead (:func:`identify_friction_motion`,
    unless ``motion=False``); ``held_out`` logs then choose the model.

    Parameters
    ----------
    data : a log with plateaus (and optionally a pre-sliding part) and ``tau_s``
    B : motor inertia [kg m^2] (default: estimated in the pre-sliding fit)
    delay : measurement delay [samples] (default 1, or the whole samples of ``latency_s``)
    latency_s : the known latency of the measurements [s] (sub-tick allowed): ``delay``
        rows plus the rest within the tick, by which the command is moved exactly
    latency_tol_s : its tolerance [s] (default a tenth of a step): the timing bound of
        the intervals, instead of half a step plus the stamps' jitter
    plateaus, presliding : time windows ``(t0, t1)`` [s] (default: found in the data,
        or the segments a simulated rig recorded)

    Returns
    -------
    Identification with ``f_c, f_s, v_s, f_v, f_l, sigma0, sigma1`` (``nan`` where not
    determined) and ``objects["friction"]``, a :class:`~flexjoint.models.Friction`
    (LuGre, Stribeck or Coulomb, whichever the data support).
    """
    from flexjoint.models.friction import Friction

    delay, timing = _timing(data, delay, latency_s, latency_tol_s)
    warnings: list[str] = []
    if data.tau_s is None:
        warnings.append(
            "no tau_s column: the friction is read as u alone (a motor without a load "
            "on the bench; with a link attached its reaction is counted as friction)"
        )
    th, F, ts = _friction_signal(data, delay)
    t = data.t[: th.size]
    segs = data.meta.get("segments") or []
    if plateaus is None and segs:
        plateaus = [(a, b) for name, a, b in segs if str(name).startswith("plateau")]
    if presliding is None and segs:
        presliding = [(a, b) for name, a, b in segs if str(name).startswith("presliding")]
        presliding = presliding or None
    pl = find_plateaus(t, th, F, ts, plateaus or None)
    est = dict.fromkeys(("f_c", "f_s", "v_s", "f_v", "f_l", "sigma0", "sigma1"), math.nan)
    ci: dict[str, tuple[float, float]] = {}
    info: dict[str, Any] = {"delay_samples": delay, "plateaus": len(pl)}
    plots: dict[str, Any] = {"plateaus": pl}
    both_signs = any(p[2] > 0 for p in pl) and any(p[2] < 0 for p in pl)
    motion_failed = ""
    if (len(pl) < 3 or not both_signs) and plateaus is None and motion:
        # no plateau experiment in this log: fit over its own motion
        why = (
            f"{len(pl)} velocity plateaus found"
            if len(pl) < 3
            else f"{len(pl)} velocity plateaus of one sign only (f_c is not separable from a "
            "torque offset)"
        )
        try:
            return identify_friction_motion(
                data,
                B=B,
                delay=delay,
                held_out=held_out,
                reason=why,
                latency_s=latency_s,
                latency_tol_s=latency_tol_s,
            )
        except ParameterError as e:
            if e.name not in ("theta", "t"):
                raise
            motion_failed = f"no friction from the motion either: {e}"
    if len(pl) < 3:
        warnings.append(
            f"{len(pl)} velocity plateaus found (need 3 or more, both signs): f_c, f_s, v_s, "
            "f_v and f_l are not determined (run `flexjoint identify plan plateaus`)"
        )
        if motion_failed:
            warnings.append(motion_failed)
        return Identification("friction", est, ci, warnings, {}, {}, info, plots, "friction")
    loads = np.array([p[4] for p in pl])
    with_load = float(np.ptp(loads)) > max(0.5, 0.1 * float(np.mean(np.abs([p[3] for p in pl]))))
    st = _fit_static(pl, with_load)
    vals = st["theta"]
    std = st["std"]
    names = ("f_c", "f_s", "v_s", "f_v", "f_l")
    for i, k in enumerate(names):
        est[k] = float(vals[i])
        ci[k] = (float(vals[i] - Z95 * std[i]), float(vals[i] + Z95 * std[i]))
    speeds = np.abs([p[2] for p in pl])
    info["speeds"] = [float(x) for x in sorted(set(np.round(speeds, 6)))]
    info["static_chi2_dof"] = st["chi2_dof"]
    stribeck_ok = True
    dfs, dfs_std = vals[1] - vals[0], math.hypot(std[0], std[1])
    if not (dfs > 2.0 * dfs_std and dfs > 0.02 * vals[0]):
        stribeck_ok = False
        warnings.append(
            f"no Stribeck effect resolved (f_s - f_c = {dfs:.3g} +- {Z95 * dfs_std:.2g} Nm): "
            "v_s not determined, f_s = f_c (Coulomb + viscous)"
        )
    elif speeds.min() > 0.7 * vals[2] or Z95 * std[2] > 0.5 * vals[2]:
        stribeck_ok = False
        warnings.append(
            f"v_s = {vals[2]:.3g} rad/s not determined: the slowest plateau "
            f"({speeds.min():.3g} rad/s) must be well below it (add slower plateaus)"
        )
    if not stribeck_ok:
        st2 = _fit_static_coulomb(pl, with_load)
        est.update(st2["est"])
        ci.update(st2["ci"])
        est["v_s"] = math.nan
    if not with_load:
        est["f_l"] = math.nan
        warnings.append(
            "f_l not determined: the plateaus carry no different loads |tau_s| (repeat them "
            "with the link loaded, e.g. a constant term on signals.external_torque_link of "
            "the plan's scenario)"
        )
    # pre-sliding
    level = est["f_s"] if math.isfinite(est["f_s"]) else est["f_c"]
    q = resolution(data.theta)
    ps_windows = find_presliding(t, th, F, max(level, 1e-9), presliding, quantum=q)
    lugre = None
    if ps_windows:
        static = {
            "values": (
                est["f_c"],
                est["f_s"] if math.isfinite(est["f_s"]) else est["f_c"],
                est["v_s"] if math.isfinite(est["v_s"]) else 1.0,
                est["f_v"],
                est["f_l"] if math.isfinite(est["f_l"]) else 0.0,
            )
        }
        lugre = _fit_presliding(data, ps_windows, static, B, delay, timing)
        if lugre is not None:
            counts = lugre["range"] / q if q > 0 else math.inf
            info["presliding_range_rad"] = lugre["range"]
            info["presliding_counts"] = counts
            s0, s0s = lugre["sigma0"], lugre["sigma0_std"]
            s1, s1s = lugre["sigma1"], lugre["sigma1_std"]
            ci.update(_lugre_intervals(lugre))
            info["systematic"] = _systematic_note(lugre)
            plots["presliding"] = lugre
            if counts < 10:
                warnings.append(
                    f"the pre-sliding displacement spans {counts:.1f} encoder counts: the "
                    "encoder does not resolve the bristles; LuGre not supported"
                )
            elif not (s0 > 0 and Z95 * s0s < 0.5 * s0):
                warnings.append(
                    f"sigma0 not determined (95 % interval +-{Z95 * s0s / max(abs(s0), 1e-12):.0%})"
                    "; LuGre not supported"
                )
            else:
                est["sigma0"] = s0
                if s1 > 0 and Z95 * s1s < 0.5 * s1:
                    est["sigma1"] = s1
                else:
                    warnings.append(
                        f"sigma1 not determined by the pre-sliding damping ({s1:.3g} +- "
                        f"{Z95 * s1s:.2g} Nm s/rad)"
                    )
    else:
        warnings.append(
            "no pre-sliding window (a small torque oscillation with the motor at rest): "
            "sigma0, sigma1 not determined (run `flexjoint identify plan presliding`)"
        )
    objects: dict[str, Any] = {}
    kw = {
        "f_c": max(est["f_c"], 0.0),
        "f_v": max(est["f_v"], 0.0),
        "f_l": max(est["f_l"], 0.0) if math.isfinite(est["f_l"]) else 0.0,
    }
    try:
        if math.isfinite(est["sigma0"]):
            objects["friction"] = Friction.lugre(
                sigma0=est["sigma0"],
                sigma1=max(est["sigma1"], 0.0) if math.isfinite(est["sigma1"]) else 0.0,
                f_s=max(est["f_s"], kw["f_c"]) if math.isfinite(est["v_s"]) else None,
                v_s=est["v_s"] if math.isfinite(est["v_s"]) else 0.01,
                **kw,
            )
            info["kind"] = "lugre"
        elif math.isfinite(est["v_s"]):
            objects["friction"] = Friction.stribeck(
                f_s=max(est["f_s"], kw["f_c"]), v_s=est["v_s"], **kw
            )
            info["kind"] = "stribeck"
        else:
            objects["friction"] = Friction.coulomb(f_c=kw["f_c"], f_v=kw["f_v"])
            info["kind"] = "coulomb"
    except ParameterError as e:
        warnings.append(f"no friction model built: {e}")
    info["toml_extra"] = {"kind": info.get("kind", "none")}
    return Identification("friction", est, ci, warnings, objects, {}, info, plots, "friction")


def _fit_static_coulomb(pl: list[Plateau], with_load: bool) -> dict[str, Any]:
    v = np.array([p[2] for p in pl])
    F = np.array([p[3] for p in pl])
    ld = np.array([p[4] for p in pl])
    sg = np.array([p[5] for p in pl])
    cols = [np.sign(v), v] + ([np.sign(v) * ld] if with_load else [])
    X = np.column_stack(cols) / sg[:, None]
    p, H = lstsq(X, F / sg)
    e = F / sg - np.einsum("ij,j->i", X, p)
    s2 = max(float(np.einsum("i,i", e, e)) / max(v.size - X.shape[1], 1), 1.0)
    std = np.sqrt(np.clip(np.diag(pinv_sym(H)) * s2, 0, np.inf))
    est = {"f_c": float(p[0]), "f_s": float(p[0]), "f_v": float(p[1])}
    ci = {
        "f_c": (p[0] - Z95 * std[0], p[0] + Z95 * std[0]),
        "f_s": (p[0] - Z95 * std[0], p[0] + Z95 * std[0]),
        "f_v": (p[1] - Z95 * std[1], p[1] + Z95 * std[1]),
    }
    if with_load:
        est["f_l"] = float(p[2])
        ci["f_l"] = (p[2] - Z95 * std[2], p[2] + Z95 * std[2])
    return {"est": est, "ci": {k: (float(a), float(b)) for k, (a, b) in ci.items()}}


def _motion_signals(data: MeasuredData, delay: int, timing=(0.0, None)):
    """The motion fit's signals; ``timing``: ``(shift_s, timing_s)``, a stated
    latency's part within the tick and its tolerance (None: half a step + jitter)."""
    from .motion import prepare_motion

    return prepare_motion(
        data.t,
        data.u,
        data.theta,
        data.tau_s,
        data.dtheta,
        delay=delay,
        shift_s=timing[0],
        timing_s=timing[1],
    )


def _timing(data: MeasuredData, delay, latency_s, latency_tol_s) -> tuple[int, tuple]:
    """``(delay, (shift_s, timing_s))`` of the friction fits: a stated latency as whole
    rows and the rest (``delay``, if also given, must be its whole rows), or ``delay``
    (default 1) with the half-step timing uncertainty."""
    from .data import check_latency, latency_rows

    latency_s, latency_tol_s = check_latency(latency_s, latency_tol_s, data)
    if latency_s is None:
        return (1 if delay is None else int(delay)), (0.0, None)
    d, shift = latency_rows(latency_s, data.Ts, delay)
    return d, (shift, latency_tol_s)


#: velocity reversals a motion log needs before LuGre is fitted from it
MIN_REVERSALS = 4
#: the most rows of the LuGre fit from motion (a longer log is thinned evenly)
MAX_LUGRE_ROWS = 6000


def _lugre_from_motion(data: MeasuredData, sig, best, B: float | None, delay: int):
    """LuGre from a motion log with velocity reversals (the pre-sliding content of a
    trajectory): ``K[u] - K[tau_s] = B K[theta''] + K[sigma0 z] + sigma1 K[z'] +
    f_v K[v] + bias`` on every row, smoothed by the motion kernel ``sig``, with the
    bristle state ``z`` integrated over the log at the actual stamps (the chord velocity
    of the measured angle held over each interval, both in ``z``'s input and in its
    decay ``sigma0 |v| / g(v)``; ``z'`` the mean rate over each interval, smoothed as a
    held signal).  The level ``g = f_c (1 + df exp(-(v/v_s)^2)) + f_l |tau_s|`` keeps
    ``f_c`` and ``f_l`` of the static fit ``best``; ``sigma0``, ``v_s`` and ``df`` are
    searched (Nelder-Mead on their logarithms, from three ``v_s``), the rest is
    linear.  Intervals: the statistical part is the widest of the sandwich variance of
    the linear coefficients plus the curvature of the cost in the searched parameters
    (widened by the residual's correlation length), the sandwich on the joint Jacobian
    in both, and a linearised block jackknife (:func:`_linear_jackknife`); plus the
    timing bound.  None without :data:`MIN_REVERSALS` reversals or a Coulomb level."""
    from scipy.optimize import minimize

    e = best.estimates
    f_c = e["f_c"]
    if not (math.isfinite(f_c) and f_c > 0):
        return None
    f_l = e["f_l"] if math.isfinite(e.get("f_l", math.nan)) else 0.0
    m = sig.v_all.size
    tk = data.t[:m]
    th = data.theta[delay : delay + m]
    dth, dt = np.diff(th), np.diff(tk)
    v_ch = dth / dt
    moving = v_ch[v_ch != 0.0]
    reversals = int(np.count_nonzero(np.diff(np.sign(moving))))
    if reversals < MIN_REVERSALS:
        return None
    load_mid = 0.5 * (sig.load_all[1:] + sig.load_all[:-1])
    # the rows of the fit: every centre up to MAX_LUGRE_ROWS, else every k-th (the kernel
    # spans many stamps, so the rows left out repeat the information of their neighbours)
    usable = np.flatnonzero(~sig.gap_rows) if sig.gap_rows.size else np.arange(sig.y.size)
    rows = usable[:: max(1, math.ceil(usable.size / MAX_LUGRE_ROWS))]
    W0, Wh = sig.kernel._W0[rows], sig.kernel._Wh[rows]
    kv = W0 @ sig.v_all
    acc = sig.a[rows]
    Y = (sig.y if B is None else sig.y - B * sig.a)[rows]
    rate = sig.u_rate[rows]

    def regress(x, Yv=Y):
        s0, v_s, df = (math.exp(float(c)) for c in x)
        g = f_c * (1.0 + df * np.exp(-((v_ch / v_s) ** 2))) + f_l * load_mid
        decay = np.append(s0 * np.abs(v_ch) / np.maximum(g, 1e-12), 0.0)
        z = _lugre_z(dth, dt, decay, float(np.sign(v_ch[0]) * g[0] / s0))
        cols = [s0 * (W0 @ z), Wh @ np.append(np.diff(z) / dt, 0.0), kv]
        if B is None:
            cols.append(acc)
        cols.append(np.ones_like(Yv))
        X = np.column_stack(cols)
        p, H = lstsq(X, Yv)
        return p, Yv - np.einsum("ij,j->i", X, p), X, H

    def cost(x, Yv=Y) -> float:
        _p, r, _X, _H = regress(x, Yv)
        return float(np.einsum("i,i", r, r))

    v_s0 = e["v_s"] if math.isfinite(e.get("v_s", math.nan)) else 0.1 * float(np.max(np.abs(v_ch)))
    df0 = max((e["f_s"] - f_c) / f_c, 0.05) if math.isfinite(e.get("f_s", math.nan)) else 0.2
    # a bristle deflection of one to a thousand encoder counts at the Coulomb level
    q = max(resolution(data.theta), 1e-12)
    grid = np.linspace(math.log(f_c / (1000.0 * q)), math.log(f_c / q), 9)
    costs = [cost((gs, math.log(v_s0), math.log(df0))) for gs in grid]
    i = int(np.argmin(costs))
    if i in (0, grid.size - 1):
        return None
    # the cost has more than one valley in (v_s, f_s): a Stribeck hump traded against
    # the bristles.  Short searches from three v_s (the static fit's, 1 % and 10 % of
    # the largest speed), the whole search from the best of them
    vmax = float(np.max(np.abs(v_ch)))
    starts = [math.log(v_s0)]
    for vs in (0.01 * vmax, 0.1 * vmax):
        if all(abs(math.log(vs) - s_) > 0.5 for s_ in starts):
            starts.append(math.log(vs))
    tries = [
        minimize(
            cost,
            np.array([grid[i], s_, math.log(df0)]),
            method="Nelder-Mead",
            options={"xatol": 1e-2, "fatol": 1e-7 * costs[i], "maxiter": 80},
        )
        for s_ in starts
    ]
    first = min(tries, key=lambda t_: float(t_.fun))
    res = minimize(
        cost,
        np.asarray(first.x, float),
        method="Nelder-Mead",
        options={"xatol": 1e-3, "fatol": 1e-9 * costs[i], "maxiter": 300},
    )
    x = np.asarray(res.x, float)
    p, r, X, H = regress(x)
    cov_lin = hac_covariance(X, r, H)
    std = np.sqrt(np.clip(np.diag(cov_lin), 0.0, np.inf))
    # curvature of the cost in the searched parameters (central differences)
    h = 0.02
    c0 = float(res.fun)
    Hx = np.empty((3, 3))
    for a_ in range(3):
        for b_ in range(a_, 3):
            da, db = np.eye(3)[a_] * h, np.eye(3)[b_] * h
            Hx[a_, b_] = Hx[b_, a_] = (
                cost(x + da + db) - cost(x + da - db) - cost(x - da + db) + cost(x - da - db)
            ) / (4 * h * h)
    dof = max(r.size - X.shape[1] - 3, 1)
    s2 = c0 / dof
    try:
        cov_x = 2.0 * s2 * np.linalg.inv(Hx) * _corr_len(r)
    except np.linalg.LinAlgError:
        return None
    if not np.all(np.isfinite(cov_x)) or np.any(np.diag(cov_x) < 0):
        return None
    # how sigma1 (p[1]) and the scale p[0] move with the searched parameters
    grad = np.empty((2, 3))
    for a_ in range(3):
        d = np.eye(3)[a_] * h
        grad[:, a_] = (regress(x + d)[0][:2] - regress(x - d)[0][:2]) / (2 * h)
    s0 = math.exp(float(x[0])) * float(p[0])
    var_rel0 = float(cov_x[0, 0]) + (float(std[0]) / max(abs(float(p[0])), 1e-12)) ** 2
    var_s1 = float(std[1]) ** 2 + float(grad[1] @ cov_x @ grad[1])
    # The curvature above treats the linear coefficients as profiled out and widens by
    # one correlation length: too narrow where the valley is long (on the motion
    # generator it covered 9 and 8 of 12 seeds).  The joint Jacobian of the residual in
    # (x, p) gives a sandwich variance with the residual's own correlation and a
    # delete-a-block jackknife (linearised: one Gauss-Newton step without each of 20
    # contiguous blocks, Student-t quantile); the widest of the three is reported.
    Jx = np.empty((r.size, 3))
    for a_ in range(3):
        d = np.eye(3)[a_] * h
        Jx[:, a_] = -np.einsum("ij,j->i", regress(x + d)[2] - regress(x - d)[2], p) / (2 * h)
    J = np.column_stack([Jx, -X])
    HJ = gram(J)
    g0 = np.zeros(J.shape[1])
    g0[0], g0[3] = s0, math.exp(float(x[0]))  # sigma0 = exp(x0) p0
    g1 = np.zeros(J.shape[1])
    g1[4] = 1.0  # sigma1 = p1
    cov_h = hac_covariance(J, r, HJ)
    cov_j = _linear_jackknife(J, r, HJ)
    sd0 = max(
        abs(s0) * math.sqrt(var_rel0),
        *(math.sqrt(max(float(g0 @ c @ g0), 0.0)) for c in (cov_h, cov_j)),
    )
    sd1 = max(math.sqrt(var_s1), *(math.sqrt(max(float(g1 @ c @ g1), 0.0)) for c in (cov_h, cov_j)))
    # the timing bound: the whole fit repeated (from its optimum) with the target moved
    # by the timing uncertainty either way, the larger change of each estimate (the
    # bristle fit is far from linear in a time shift: a first-order bound missed most
    # of sigma0's change on the test generator)
    sys0 = sys1 = 0.0
    for sgn in (1.0, -1.0):
        Ys = Y + sgn * sig.timing_s * rate
        rs = minimize(
            lambda xx, Ys=Ys: cost(xx, Ys),
            x,
            method="Nelder-Mead",
            options={"xatol": 1e-3, "fatol": 1e-9 * c0, "maxiter": 300},
        )
        ps = regress(np.asarray(rs.x, float), Ys)[0]
        sys0 = max(sys0, abs(math.exp(float(rs.x[0])) * float(ps[0]) - s0))
        sys1 = max(sys1, abs(float(ps[1]) - float(p[1])))
    return {
        "sigma0": s0,
        "sigma0_std": sd0,
        "sigma0_sys": sys0,
        "sigma1": float(p[1]),
        "sigma1_std": sd1,
        "sigma1_sys": sys1,
        "timing_s": sig.timing_s,
        "f_s": f_c * (1.0 + math.exp(float(x[2]))),
        "v_s": math.exp(float(x[1])),
        "reversals": reversals,
        "rms": math.sqrt(float(np.einsum("i,i", r, r)) / r.size),
    }


def _linear_jackknife(J: np.ndarray, r: np.ndarray, H: np.ndarray) -> np.ndarray:
    """Covariance of a nonlinear least-squares fit by a linearised delete-a-block
    jackknife: without block ``b`` the gradient is ``-J_b' r_b``, one Gauss-Newton step
    moves the parameters by ``(H - J_b' J_b)^-1 J_b' r_b``; the blocks' spread, scaled
    by the Student-t over the normal quantile (``nb - 1`` degrees of freedom, the
    factor ``_T19_OVER_Z`` of :data:`JACKKNIFE_BLOCKS` blocks)."""
    nb = JACKKNIFE_BLOCKS
    edges = [int(b[0]) for b in np.array_split(np.arange(r.size), nb)] + [r.size]
    steps = []
    for a, c in zip(edges[:-1], edges[1:]):
        Jb = J[a:c]
        steps.append(pinv_sym(H - gram(Jb)) @ np.einsum("ij,i->j", Jb, r[a:c]))
    D = np.array(steps)
    D = D - D.mean(axis=0)
    return (nb - 1) / nb * np.einsum("bi,bj->ij", D, D) * _T19_OVER_Z**2


def identify_friction_motion(
    data: MeasuredData,
    B: float | None = None,
    delay: int | None = None,
    held_out: Sequence[MeasuredData] = (),
    reason: str = "",
    latency_s: float | None = None,
    latency_tol_s: float | None = None,
) -> Identification:
    """Friction from the log's own motion (:mod:`flexjoint.identify.motion`): Coulomb +
    viscous and Stribeck fitted at the actual stamps with a torque ``bias``, physical
    bounds, the model chosen by the held-out logs' error or by BIC.

    Returns an Identification with ``f_c, f_s, v_s, f_v, f_l, bias`` (and ``B`` when it
    was estimated) and ``objects["friction"]``, a Coulomb or Stribeck
    :class:`~flexjoint.models.Friction` that always loads; ``info["models"]`` holds one
    row a model (parameters, in-sample RMS, held-out RMS per file).
    """
    from flexjoint.models.friction import Friction

    from .motion import choose_model, fit_motion_friction, summary

    delay, timing = _timing(data, delay, latency_s, latency_tol_s)
    sig = _motion_signals(data, delay, timing)
    fits = fit_motion_friction(None, None, None, B=B, signals=sig)
    held = {h.source: _motion_signals(h, delay, timing) for h in held_out}
    best, why = choose_model(fits, list(held.values()))
    warnings = []
    if reason:
        warnings.append(
            f"{reason}: friction fitted over the log's own motion (no plateau experiment; "
            "`flexjoint identify plan plateaus` measures f_s and v_s best)"
        )
    if data.tau_s is None:
        warnings.append(
            "no tau_s column: the friction is read as u alone (a motor without a load "
            "on the bench; with a link attached its reaction is counted as friction)"
        )
    warnings += best.warnings
    n_gap = int(np.count_nonzero(sig.gap_rows))
    if n_gap:
        warnings.append(
            f"{n_gap} rows whose smoothing window spans one of the log's "
            f"{sig.stamps['gaps']} gaps (largest {sig.stamps['largest_gap_s']:.4g} s) are left "
            "out: nothing is smoothed across a gap"
        )
    est = {k: best.estimates[k] for k in ("f_c", "f_s", "v_s", "f_v", "f_l", "bias")}
    est["sigma0"] = est["sigma1"] = math.nan
    if B is None:
        est["B"] = best.estimates["B"]
    ci = {k: v for k, v in best.ci.items() if k in est}
    lugre = _lugre_from_motion(data, sig, best, B, delay)
    lugre_info: dict[str, Any] = {}
    if lugre is None:
        warnings.append(
            f"sigma0, sigma1 not determined: the motion has fewer than {MIN_REVERSALS} "
            "velocity reversals, or no Coulomb level (run `flexjoint identify plan "
            "presliding`)"
        )
    else:
        s0, s0s, s1, s1s = (lugre[k] for k in ("sigma0", "sigma0_std", "sigma1", "sigma1_std"))
        ci.update(_lugre_intervals(lugre))
        big = [
            f"{k} +-{abs(lugre[k + '_sys']):.3g}"
            for k in ("sigma0", "sigma1")
            if abs(lugre[k + "_sys"]) > Z95 * lugre[k + "_std"]
        ]
        if big:
            warnings.append(
                f"the intervals of {', '.join(big)} are mostly the timing bound: a sensor "
                f"latency unknown within +-{1e3 * lugre['timing_s']:.2g} ms (half a tick "
                "plus the stamps' jitter) moves the bristle fit that much; a faster log or "
                "a pre-sliding test (`flexjoint identify plan presliding`) pins it better"
            )
        lugre_info = {
            "lugre": {
                k: lugre[k] for k in ("reversals", "rms", "f_s", "v_s", "sigma0_std", "sigma1_std")
            }
        }
        if not (s0 > 0 and Z95 * s0s < 0.5 * s0):
            warnings.append(
                f"sigma0, sigma1 not determined by the {lugre['reversals']} velocity "
                f"reversals (sigma0 95 % interval +-{Z95 * s0s / max(abs(s0), 1e-12):.0%}; "
                "run `flexjoint identify plan presliding`)"
            )
        else:
            est["sigma0"] = s0
            if s1 >= 0 and Z95 * s1s < 0.5 * max(s1, 1e-300):
                est["sigma1"] = s1
            else:
                warnings.append(
                    f"sigma1 not determined by the reversals ({s1:.3g} +- {Z95 * s1s:.2g} Nm s/rad)"
                )
    objects: dict[str, Any] = {}
    kw = best.friction_params()
    kind = str(kw.get("kind", best.kind))
    if math.isfinite(est["sigma0"]) and kind != "viscous" and lugre is not None:
        kind = "lugre"
        objects["friction"] = Friction.lugre(
            sigma0=est["sigma0"],
            sigma1=est["sigma1"] if math.isfinite(est["sigma1"]) else 0.0,
            f_c=float(kw["f_c"]),
            f_s=max(lugre["f_s"], float(kw["f_c"])),
            v_s=lugre["v_s"],
            f_v=float(kw["f_v"]),
            **({"f_l": float(kw["f_l"])} if "f_l" in kw else {}),
        )
    elif kind == "viscous":
        objects["friction"] = Friction(kind="viscous", f_v=float(kw["f_v"]))
    elif best.kind == "stribeck":
        objects["friction"] = Friction.stribeck(**kw)
    else:
        objects["friction"] = Friction.coulomb(**kw)
    rows = summary(fits, held)
    info: dict[str, Any] = {
        "delay_samples": delay,
        "method": "motion",
        "kind": kind,
        "choice": why,
        "stamps": sig.stamps,
        "rms_in_sample": best.rms,
        "models": rows,
        "at_bound": best.at_bound,
        "toml_extra": {"kind": kind},
        # not keys of a [friction] table: reported as comments of the fragment
        "toml_comment_only": ["bias", "B"],
        **lugre_info,
    }
    # the timing bound in the intervals, reported by itself
    systematic = {"timing_s": sig.timing_s}
    systematic.update({k: v for k, v in best.systematic.items() if k in ci})
    if lugre is not None:
        systematic.update({k: v for k, v in _systematic_note(lugre).items() if k in ci})
    info["systematic"] = systematic
    for name, s in held.items():
        info[f"rms_held_out[{name}]"] = best.rms_on(s)
    plots = {
        "motion": {
            "t": sig.t,
            "v": sig.v,
            "measured": sig.y
            - best.estimates["B"] * sig.a
            - (best.estimates["bias"] if math.isfinite(best.estimates["bias"]) else 0.0),
            "predicted": sig.smooth(best.friction(sig.v_all, sig.load_all)),
            "kind": best.kind,
            "sliding": sig.sliding,
            "curve_v": (grid := np.linspace(float(sig.v.min()), float(sig.v.max()), 801)),
            "curve_F": best.friction(grid),
        }
    }
    return Identification("friction", est, ci, warnings, objects, {}, info, plots, "friction")
