"""Friction from any motion: a time-domain fit over the log's own trajectory.

A real robot's log rarely has velocity plateaus: the joint follows a trajectory, the
time stamps jitter (4 ms with occasional 6 ms steps), and the torque carries an offset
(a sensor offset, a gravity-model residual).  This estimator fits the friction models
to such a log directly, at the actual stamps:

    u - tau_s = B theta'' + F(v) + bias,
    F(v) = sgn(v) (f_c + f_l |tau_s| + (f_s - f_c) exp(-(v/v_s)^2)) + f_v v

with ``u`` the motor torque command *held* over each tick (it acts from its stamp to
the next one), ``theta`` the measured motor angle and ``tau_s`` the joint torque (when
logged).  ``B`` is the motor inertia (given, or estimated with the rest).

How (all on the actual, uneven stamps):

- **One smoothing operator for every term.**  Every term of the equation is smoothed by
  one kernel, ``k(s) = 35/32 (1 - s^2)^3`` over a half-width ``T``, at the actual
  stamps: the held command is integrated exactly over each tick (so its half-sample is
  accounted for), ``theta''`` comes from the kernel's second derivative by parts (the
  kernel and its slope vanish at the window's ends), ``tau_s`` and every regressor
  (``sgn v``, ``v``, ...) by the trapezoidal rule, the weights corrected to be exact on
  quadratics.  Both sides of the equation see the same filter, so the friction step at
  a reversal does not leak into the residual.  The velocity in the regressors is the
  measured one, or a local quadratic fit of the angle.
- **Physics as constraints.**  ``f_c >= 0``, ``f_s >= f_c``, ``f_v >= 0``, ``f_l >= 0``,
  ``B > 0`` by bounded linear least squares; ``v_s`` by a one-dimensional search on a
  log scale (variable projection).  An estimate that ends at its bound is reported as
  such, with a warning; never an unphysical number.
- **Only sliding rows.**  Rows whose smoothing window holds a velocity reversal are
  left out: there the bristles' pre-sliding transient (LuGre) is not a static map of
  the velocity, and fitting it with one biases ``f_c`` and ``f_v``.
- **Intervals** from the sandwich covariance with the residual's own correlation
  (Newey-West, :func:`flexjoint.identify.stats.hac_covariance`) or a delete-a-block
  jackknife over 20 contiguous stretches (Student-t quantile), whichever is wider, on
  the parameters that are not at a bound; for the Stribeck model widened by the
  uncertainty of ``v_s``; plus a **timing bound** (:func:`timing_bias`): the change of
  each estimate when the command moves against the measurements by half a tick (the
  delay is whole samples) plus the stamps' RMS jitter, reported in
  ``MotionFit.systematic``.
- **Model choice** by the held-out error when held-out logs are given, otherwise by
  the Bayesian information criterion; the reason is part of the result.

Example
-------
>>> import numpy as np
>>> rng = np.random.default_rng(0)
>>> t = np.cumsum(rng.uniform(0.004, 0.006, 4000))     # jittered stamps [s]
>>> theta = 0.8 * np.sin(2 * np.pi * 0.3 * t)            # a trajectory, no plateaus
>>> v = np.gradient(theta, t)
>>> u = 0.4 + 1.2 * np.sign(v) + 0.3 * v                 # offset + Coulomb + viscous
>>> fit = fit_motion_friction(t, u, theta, B=0.0, models=("coulomb",))[0]
>>> round(fit.estimates["f_c"], 2), round(fit.estimates["f_v"], 2), round(fit.estimates["bias"], 2)
(1.2, 0.3, 0.4)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexjoint.errors import ParameterError

from .data import GAP, stamp_stats
from .stats import Z95, hac_covariance

__all__ = [
    "MOTION_MODELS",
    "MotionFit",
    "MotionSignals",
    "prepare_motion",
    "fit_motion_friction",
    "choose_model",
]

#: the friction models fitted from motion, simplest first
MOTION_MODELS = ("coulomb", "stribeck")

#: the physical lower bound of each parameter (None: free)
_LOWER = {"B": 1e-12, "f_c": 0.0, "df": 0.0, "f_v": 0.0, "f_l": 0.0, "bias": None}


@dataclass(frozen=True)
class MotionSignals:
    """A log prepared for the motion fit: every term of the equation smoothed by one
    kernel, at the stamps at least one kernel half-width from either end.

    Attributes
    ----------
    t : stamps of the rows [s] (physical time, after the delay shift)
    v : motor velocity at those stamps [rad/s] (measured, or a local quadratic fit)
    a : the smoothed acceleration ``L[theta'']`` [rad/s^2]
    y : the smoothed ``L[u - tau_s]`` [Nm], the held command integrated exactly
    y_raw : ``u - tau_s`` at the stamps, unsmoothed [Nm]
    load : ``|tau_s|`` at the stamps [Nm] (zeros without a joint torque)
    v_all, load_all : velocity and load at every stamp (the smoother's input)
    sliding : rows whose smoothing window holds no velocity reversal (and no gap):
        there the friction is a static map of the velocity (in LuGre too); at a reversal
        the bristles' pre-sliding transient is not, so the static fits leave those rows
        out
    gap_rows : rows whose smoothing window spans a gap of the log (a step over
        ``data.GAP`` median steps): left out of every fit
    has_load : whether ``tau_s`` was logged
    stamps : statistics of the stamps (median, min, max step [s], jitter, gaps)
    u_rate : time derivative of the smoothed command ``L[u]`` at the rows [Nm/s]: the
        change of the target when the measurements move in time against the command
    timing_s : the timing uncertainty of the measurements against the command [s]
        (:func:`timing_uncertainty`)
    """

    t: np.ndarray
    v: np.ndarray
    a: np.ndarray
    y: np.ndarray
    y_raw: np.ndarray
    load: np.ndarray
    v_all: np.ndarray
    load_all: np.ndarray
    kernel: Any
    sliding: np.ndarray
    has_load: bool
    gap_rows: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    stamps: dict = field(default_factory=dict)
    u_rate: np.ndarray = field(default_factory=lambda: np.zeros(0))
    timing_s: float = 0.0
    cache: dict = field(default_factory=dict, repr=False, compare=False)

    def smooth(self, x: np.ndarray) -> np.ndarray:
        """The smoothing kernel applied to a signal given at every stamp."""
        return self.kernel(x)


def timing_uncertainty(stamps: dict) -> float:
    """How far the measurements may sit in time from where the fit puts them [s]:
    half the median step (the delay is a whole number of samples, ``--delay``; a
    sensor's latency within the tick is not known) plus the stamps' RMS jitter (a stamp
    is when the sample was written, not when the encoder latched it)."""
    return 0.5 * float(stamps["median_step_s"]) + float(stamps["jitter_rms_s"])


def timing_bias(X: np.ndarray, rate: np.ndarray, delta: float, solve) -> np.ndarray:
    """Bound of the parameters' bias from a timing error of ``delta`` seconds between
    the measurements and the command: the fit repeated on the target moved by
    ``delta`` in time (to first order ``y + delta y'``, ``rate = y'`` on the fit's
    rows), ``|p(delta) - p(0)|``.  ``solve(db)`` is the change of the parameters when
    ``X' y`` changes by ``db`` (the bounded fit repeated, or ``H^-1 db``)."""
    db = np.einsum("ni,n->i", X, rate) * delta
    return np.abs(solve(db))


def _K(s: np.ndarray) -> np.ndarray:
    """Antiderivative of the kernel ``k(s) = 35/32 (1 - s^2)^3`` on [-1, 1] (clipped),
    with ``K(1) - K(-1) = 1``."""
    s = np.clip(s, -1.0, 1.0)
    s2 = s * s
    return (35.0 / 32.0) * s * (1.0 + s2 * (-1.0 + s2 * (0.6 - s2 / 7.0)))


def _k(s: np.ndarray, deriv: int = 0) -> np.ndarray:
    """The kernel and its second derivative (in ``s``), zero outside [-1, 1]."""
    s2 = s * s
    q = np.maximum(1.0 - s2, 0.0)  # zero outside [-1, 1]
    if deriv == 0:
        val = q * q * q
    else:  # d2/ds2 (1 - s^2)^3 = -6 (1 - s^2)^2 + 24 s^2 (1 - s^2)
        val = q * (24.0 * s2 - 6.0 * q)
    return (35.0 / 32.0) * val


def _lp_derivative(t: np.ndarray, x: np.ndarray, w: int) -> np.ndarray:
    """First derivative of a local quadratic fit over ``2 w + 1`` samples (uneven
    stamps; windows shifted inwards at the ends)."""
    n = t.size
    m = 2 * w + 1
    start = np.clip(np.arange(n) - w, 0, n - m)
    idx = start[:, None] + np.arange(m)[None, :]
    tau = t[idx] - t[:, None]
    scale = np.max(np.abs(tau), axis=1, keepdims=True)
    s = tau / scale
    X = np.stack([np.ones_like(s), s, s * s], axis=2)
    G = np.einsum("nmi,nmj->nij", X, X)
    coef = np.linalg.solve(G, np.einsum("nmi,nm->ni", X, x[idx])[..., None])[..., 0]
    return coef[:, 1] / scale[:, 0]


def _exact_moments(w: np.ndarray, s: np.ndarray, shape: np.ndarray, target) -> np.ndarray:
    """``w`` changed by ``shape * (l0 + l1 s + l2 s^2)`` per row so that its moments
    ``sum w s^i`` (i = 0, 1, 2) equal ``target``."""
    pw = [np.ones_like(s), s, s * s]
    pw += [pw[2] * s, pw[2] * pw[2]]
    mom = np.stack([np.sum(shape * x, axis=1) for x in pw], axis=1)  # sum shape s^k, k 0..4
    M = np.stack([mom[:, i : i + 3] for i in range(3)], axis=1)  # Hankel: M_ij = mom_{i+j}
    r = np.asarray(target, float)[None, :] - np.stack(
        [np.sum(w * pw[i], axis=1) for i in range(3)], axis=1
    )
    lam = np.linalg.solve(M, r[..., None])[..., 0]
    return w + shape * (lam[:, :1] + lam[:, 1:2] * s + lam[:, 2:3] * pw[2])


class _Kernel:
    """The smoothing operator ``L[x](t_c) = integral k_T(tau) x(t_c + tau) d tau`` at
    the centres ``t_c`` (stamps at least ``T`` from either end), by the trapezoidal rule
    on the uneven stamps; exact for a held signal; ``L[x'']`` by parts from the
    kernel's second derivative (the kernel and its first derivative vanish at +-T)."""

    def __init__(self, t: np.ndarray, T: float):
        n = t.size
        dt = np.diff(t)
        m = int(math.ceil(T / float(dt.min()))) + 1
        centres = np.flatnonzero((t >= t[0] + T) & (t <= t[-1] - T))
        if centres.size < 16:
            raise ParameterError(
                "smooth_s", T, f"a window shorter than a quarter of the log ({t[-1] - t[0]:.3g} s)"
            )
        off = np.arange(-m, m + 1)
        idx = np.clip(centres[:, None] + off[None, :], 0, n - 1)
        valid = (centres[:, None] + off[None, :] >= 0) & (centres[:, None] + off[None, :] < n)
        tau = t[idx] - t[centres][:, None]
        s = tau / T
        # trapezoid weights of each stamp: half the span to its neighbours
        span = np.empty(n)
        span[1:-1] = 0.5 * (t[2:] - t[:-2])
        span[0], span[-1] = 0.5 * dt[0], 0.5 * dt[-1]
        base = np.where(valid, span[idx], 0.0)
        self.idx = idx
        self.centres = centres
        # The trapezoidal rule on uneven stamps does not keep the kernel's moments, and
        # the second-derivative weights are large and cancel: correct both, by the least
        # change shaped like the kernel, so that they are exact on quadratics (1, tau,
        # tau^2 give 1, 0, mu2 T^2 and 0, 0, 2: the two operators agree on them).
        shape = _k(s) * base
        mu2 = (35.0 / 32.0) * (2.0 / 3.0 - 6.0 / 5.0 + 6.0 / 7.0 - 2.0 / 9.0)
        self.w0 = _exact_moments(_k(s) / T * base, s, shape, (1.0, 0.0, mu2))
        self.w2 = _exact_moments(_k(s, 2) / T**3 * base, s, shape, (0.0, 0.0, 2.0 / T**2))
        # a held signal x[j] over [t_j, t_j+1): the exact integral of the kernel
        t_next = np.append(t[1:], t[-1] + float(np.median(dt)))
        lo = (t[idx] - t[centres][:, None]) / T
        hi = (t_next[idx] - t[centres][:, None]) / T
        self.wh = np.where(valid, _K(hi) - _K(lo), 0.0)
        # the three operators as sparse matrices (a row a centre; a plain loop in row
        # order, the same sums on every machine)
        from scipy.sparse import csr_matrix

        rows, width = idx.shape
        ptr = np.arange(0, rows * width + 1, width)

        def sparse(w: np.ndarray):
            return csr_matrix((w.ravel(), idx.ravel(), ptr), shape=(rows, n))

        self._W0, self._Wh, self._W2 = sparse(self.w0), sparse(self.wh), sparse(self.w2)
        self._t, self._T, self._n = t, T, n
        self._shifted: dict[float, Any] = {}

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return self._W0 @ x

    def held(self, x: np.ndarray, shift: float = 0.0) -> np.ndarray:
        """``L[x]`` of a held signal; ``shift`` [s]: the signal changes that long after
        each stamp (a command against measurements latched before their stamps)."""
        if shift == 0.0:
            return self._Wh @ x
        if shift not in self._shifted:
            if len(self._shifted) >= 4:  # a fit asks for a few shifts (±timing): keep those
                self._shifted.clear()
            self._shifted[shift] = self._held_matrix(shift)
        return self._shifted[shift] @ x

    def _held_matrix(self, shift: float):
        """The exact kernel integral of a signal held over ``[t_j + shift, t_j+1 +
        shift)``, at the centres (two more stamps either side: the shifted intervals
        may reach into the window)."""
        from scipy.sparse import csr_matrix

        t, T, n = self._t, self._T, self._n
        c = self.centres
        half = (self.idx.shape[1] - 1) // 2 + 2
        off = np.arange(-half, half + 1)
        raw = c[:, None] + off[None, :]
        valid = (raw >= 0) & (raw < n)
        idx = np.clip(raw, 0, n - 1)
        t_next = np.append(t[1:], t[-1] + float(np.median(np.diff(t))))
        lo = (t[idx] + shift - t[c][:, None]) / T
        hi = (t_next[idx] + shift - t[c][:, None]) / T
        w = np.where(valid, _K(hi) - _K(lo), 0.0)
        rows, width = idx.shape
        ptr = np.arange(0, rows * width + 1, width)
        return csr_matrix((w.ravel(), idx.ravel(), ptr), shape=(rows, n))

    def second_derivative(self, x: np.ndarray) -> np.ndarray:
        return self._W2 @ x


def _sliding(L: _Kernel, v: np.ndarray) -> np.ndarray:
    sg = np.sign(v)[L.idx]
    inside = L.w0 != 0.0
    hi = np.where(inside, sg, -2.0).max(axis=1)
    lo = np.where(inside, sg, 2.0).min(axis=1)
    return (hi == lo) & (hi != 0.0)


_KERNELS: dict = {}


def _kernel(t: np.ndarray, T: float) -> _Kernel:
    """The smoothing operator of the stamps ``t`` (cached by their content: the joints
    of one log, or of one bag, share their stamps and so their operator)."""
    import hashlib

    key = (hashlib.sha1(np.ascontiguousarray(t).tobytes()).hexdigest(), t.size, float(T))
    if key not in _KERNELS:
        if len(_KERNELS) >= 8:
            _KERNELS.pop(next(iter(_KERNELS)))
        _KERNELS[key] = _Kernel(t, T)
    return _KERNELS[key]


def prepare_motion(
    t,
    u,
    theta,
    tau_s=None,
    dtheta=None,
    delay: int = 0,
    smooth_s: float | None = None,
    shift_s: float = 0.0,
    timing_s: float | None = None,
) -> MotionSignals:
    """Smooth and differentiate a log for :func:`fit_motion_friction`.

    Parameters
    ----------
    t : stamps [s], strictly increasing (uneven is fine)
    u : motor torque command [Nm], held from its stamp to the next
    theta : measured motor angle [rad]
    tau_s : joint torque [Nm] or None
    dtheta : measured motor velocity [rad/s] or None (then from ``theta``)
    delay : measurement delay [samples]: row ``i`` of ``theta``, ``tau_s``, ``dtheta``
        was measured at the stamp of row ``i - delay``
    smooth_s : half-width ``T`` of the smoothing kernel [s] (default: 10 median steps,
        within 10..100 ms): longer averages the encoder's quantisation better, shorter
        keeps more of the log's ends and costs less
    shift_s : the measurements were latched that long before the stamps ``delay`` rows
        back [s] (a stated sub-tick latency, 0 <= shift_s < one step): the command is
        integrated as acting ``shift_s`` after each stamp, exactly
    timing_s : the timing uncertainty of the measurements against the command [s]
        (default :func:`timing_uncertainty`: half a step plus the stamps' RMS jitter;
        a stated latency's tolerance)
    """
    t = np.asarray(t, float)
    u = np.asarray(u, float)
    theta = np.asarray(theta, float)
    n = t.size
    for name, arr in (("u", u), ("theta", theta)):
        if arr.shape != t.shape:
            raise ParameterError(name, f"{arr.size} values", f"{n} (one per stamp)")
    if isinstance(delay, bool) or not isinstance(delay, (int, np.integer)) or delay < 0:
        raise ParameterError("delay", delay, "a whole number of samples >= 0")
    if n - delay < 64:
        raise ParameterError("t", f"{n} samples", f"at least {64 + delay} for a motion fit")
    dt = np.diff(t)
    if not np.all(np.isfinite(t)) or np.any(dt <= 0):
        raise ParameterError("t", "non-increasing or non-finite stamps", "increasing times")
    med = float(np.median(dt))
    if smooth_s is None:
        T = min(max(10.0 * med, 0.01), 0.1)
    else:
        if isinstance(smooth_s, bool) or not (
            isinstance(smooth_s, (int, float)) and math.isfinite(smooth_s) and smooth_s > 0
        ):
            raise ParameterError("smooth_s", smooth_s, "a positive number [s]")
        T = float(smooth_s)
    T = max(T, 2.5 * med)
    m = n - delay
    tk = t[:m]
    th = theta[delay:]
    L = _kernel(tk, T)
    c = L.centres
    if dtheta is not None:
        v_all = np.asarray(dtheta, float)[delay:]
    else:
        v_all = _lp_derivative(tk, th, 2)
    a = L.second_derivative(th)
    y = L.held(u[:m], float(shift_s))
    u_rate = np.gradient(y, tk[c]) if c.size > 1 else np.zeros(c.size)
    if tau_s is not None:
        ts = np.asarray(tau_s, float)[delay:]
        y = y - L(ts)
        load_all = np.abs(ts)
        y_raw = u[:m][c] - ts[c]
    else:
        load_all = np.zeros(m)
        y_raw = u[:m][c].copy()
    # rows whose smoothing window spans a gap of the log: nothing is smoothed across it
    cut = np.flatnonzero(np.diff(tk) > GAP * med)
    gap_rows = np.zeros(c.size, bool)
    if cut.size:
        j = np.searchsorted(tk[cut], tk[c] + T) - 1
        gap_rows = (j >= 0) & (tk[cut + 1][np.maximum(j, 0)] > tk[c] - T)
    return MotionSignals(
        t=tk[c],
        v=v_all[c],
        a=a,
        y=y,
        y_raw=y_raw,
        load=load_all[c],
        v_all=v_all,
        load_all=load_all,
        kernel=L,
        sliding=_sliding(L, v_all) & ~gap_rows,
        gap_rows=gap_rows,
        has_load=tau_s is not None,
        stamps=(st := stamp_stats(t)),
        u_rate=u_rate,
        timing_s=timing_uncertainty(st) if timing_s is None else float(timing_s),
    )


@dataclass
class MotionFit:
    """One friction model fitted from motion.

    Attributes
    ----------
    kind : ``"coulomb"`` or ``"stribeck"``
    estimates : ``f_c, f_s, v_s, f_v, f_l, bias, B`` (``nan`` where not part of the
        model or not determined)
    ci : 95 % intervals of the estimates
    at_bound : parameters whose estimate sits at its physical bound
    rms : in-sample RMS of the smoothed residual [Nm]
    bic : Bayesian information criterion of the fit
    n_params : number of fitted parameters
    warnings : what the data do not show
    determined : False when the model's own parameters are not determined by the
        motion (a Stribeck hump that is not resolved): :func:`choose_model` skips it
    systematic : the bound of each estimate's bias from the timing uncertainty
        (:func:`timing_bias`), part of ``ci``
    """

    kind: str
    estimates: dict[str, float]
    ci: dict[str, tuple[float, float]]
    at_bound: list[str]
    rms: float
    bic: float
    n_params: int
    warnings: list[str] = field(default_factory=list)
    determined: bool = True
    combined_level: float = math.nan
    systematic: dict[str, float] = field(default_factory=dict)

    def friction(self, v, load=0.0) -> np.ndarray:
        """The fitted friction torque at velocity ``v`` [Nm] (without the bias)."""
        e = self.estimates
        v = np.asarray(v, float)
        f_l = e["f_l"] if math.isfinite(e["f_l"]) else 0.0
        if not math.isfinite(e["f_c"]):  # one direction: the fitted level with the bias
            return self.combined_level * np.sign(v) + f_l * np.sign(v) * load + e["f_v"] * v
        level = e["f_c"] + f_l * np.asarray(load, float)
        if self.kind == "stribeck":
            level = level + (e["f_s"] - e["f_c"]) * np.exp(-((v / e["v_s"]) ** 2))
        return np.sign(v) * level + e["f_v"] * v

    def predict(self, sig: MotionSignals) -> np.ndarray:
        """Predicted ``u - tau_s`` of a prepared log (smoothed like ``sig.y``) [Nm]."""
        B = self.estimates["B"]
        F = sig.smooth(self.friction(sig.v_all, sig.load_all))
        bias = self.estimates["bias"]
        return F + B * sig.a + (bias if math.isfinite(bias) else 0.0)

    def rms_on(self, sig: MotionSignals) -> float:
        """RMS prediction error on a prepared log (e.g. a held-out one) [Nm]."""
        e = sig.y - self.predict(sig)
        return float(np.sqrt(np.mean(e * e)))

    def friction_params(self) -> dict[str, float]:
        """Keyword arguments of the :class:`flexjoint.models.Friction` constructors
        (``coulomb`` or ``stribeck``; ``{"kind": "viscous", "f_v": ...}`` for
        ``Friction(**kw)`` when ``f_c`` is not determined); always physical, so the
        model loads."""
        e = self.estimates
        if not math.isfinite(e["f_c"]):  # not determined: the viscous part alone
            return {"kind": "viscous", "f_v": max(e["f_v"], 0.0)}  # type: ignore[dict-item]
        kw = {"f_c": max(e["f_c"], 0.0), "f_v": max(e["f_v"], 0.0)}
        if math.isfinite(e["f_l"]):
            kw["f_l"] = max(e["f_l"], 0.0)
        if self.kind == "stribeck":
            kw["f_s"] = max(e["f_s"], kw["f_c"])
            kw["v_s"] = e["v_s"]
        return kw


def _fixed(sig: MotionSignals, with_load: bool, B, bias: bool):
    """The regressors that do not depend on ``v_s`` on the sliding rows, the target,
    and their cross products: computed once per log and model set (the ``v_s`` search
    changes one column only)."""
    key = ("fixed", with_load, B, bias)
    if key not in sig.cache:
        v = sig.v_all
        sgn = np.sign(v)
        cols = {"f_c": sig.smooth(sgn), "f_v": sig.smooth(v)}
        if with_load:
            cols["f_l"] = sig.smooth(sgn * sig.load_all)
        if B is None:
            cols["B"] = sig.a
        if bias:
            cols["bias"] = np.ones_like(sig.v)
        m = sig.sliding
        names = list(cols)
        X = np.column_stack([cols[k][m] for k in names])
        y = (sig.y if B is None else sig.y - B * sig.a)[m]
        G = np.einsum("ni,nj->ij", X, X)
        b = np.einsum("ni,n->i", X, y)
        sig.cache[key] = (names, X, y, G, b, float(np.einsum("i,i", y, y)))
    return sig.cache[key]


def _stribeck_column(sig: MotionSignals, v_s: float) -> np.ndarray:
    v = sig.v_all
    return sig.smooth(np.sign(v) * np.exp(-((v / v_s) ** 2)))[sig.sliding]


class _Singular(Exception):
    """The motion does not separate the model's terms (e.g. three speeds for the four
    terms of a Stribeck model)."""


def _bounded_solve(G: np.ndarray, b: np.ndarray, names: list[str]) -> np.ndarray:
    """Least squares with the physical lower bounds from the normal equations
    ``G = X' X``, ``b = X' y``: with ``G = R' R`` the problem is
    ``min |R p - R^-T b|`` (p x p), the same minimiser as on the long ``X``."""
    from scipy.optimize import lsq_linear

    scale = np.sqrt(np.clip(np.diag(G), 0.0, np.inf))
    scale[scale == 0] = 1.0
    Gs = G / np.outer(scale, scale)
    try:
        R = np.linalg.cholesky(Gs).T
    except np.linalg.LinAlgError:
        raise _Singular() from None
    rhs = np.linalg.solve(R.T, b / scale)
    # without a bias column (a motion in one direction) the f_c column carries
    # f_c + bias, which has no sign
    free = {"f_c", "df"} if "bias" not in names else set()
    lo = np.array([-np.inf if _LOWER[k] is None or k in free else _LOWER[k] for k in names])
    res = lsq_linear(R, rhs, bounds=(lo * scale, np.full(len(names), np.inf)), method="bvls")
    return res.x / scale


def _system(sig, kind, v_s, with_load, B, bias):
    """(names, G, b, y'y, column) of a model: the fixed part and, for Stribeck, the
    ``v_s`` column appended last."""
    names, _X, y, G, b, yy = _fixed(sig, with_load, B, bias)
    if kind != "stribeck":
        return list(names), G, b, yy, None
    c = _stribeck_column(sig, v_s)
    Xc = np.einsum("ni,n->i", _X, c)
    Gx = np.empty((G.shape[0] + 1,) * 2)
    Gx[:-1, :-1] = G
    Gx[-1, :-1] = Gx[:-1, -1] = Xc
    Gx[-1, -1] = float(np.einsum("i,i", c, c))
    bx = np.append(b, float(np.einsum("i,i", c, y)))
    return list(names) + ["df"], Gx, bx, yy, c


def _rss(G, b, yy, p) -> float:
    return max(yy - 2.0 * float(b @ p) + float(p @ G @ p), 0.0)


def _fit_one(sig, kind, v_s, with_load, B, bias=True):
    names, G, b, _yy, c = _system(sig, kind, v_s, with_load, B, bias)
    p = _bounded_solve(G, b, names)
    _n, X, y, *_ = _fixed(sig, with_load, B, bias)
    if c is not None:
        X = np.column_stack([X, c])
    e = y - np.einsum("ni,i->n", X, p)
    return names, X, y, p, e


def fit_motion_friction(
    t,
    u,
    theta,
    tau_s=None,
    dtheta=None,
    B: float | None = None,
    delay: int = 0,
    models: Sequence[str] = MOTION_MODELS,
    smooth_s: float | None = None,
    signals: MotionSignals | None = None,
) -> list[MotionFit]:
    """Fit the friction models of ``models`` to a log of any motion.

    Parameters are those of :func:`prepare_motion` plus ``B`` (motor inertia
    [kg m^2]; None: estimated) and ``models`` (from :data:`MOTION_MODELS`).  The load
    term ``f_l`` is fitted when ``tau_s`` is given and varies.  Returns one
    :class:`MotionFit` a model, in the order asked.
    """
    for mdl in models:
        if mdl not in MOTION_MODELS:
            raise ParameterError("models", mdl, f"one of {', '.join(MOTION_MODELS)}")
    if B is not None and not (
        isinstance(B, (int, float)) and not isinstance(B, bool) and math.isfinite(B) and B >= 0
    ):
        raise ParameterError("B", B, "None or a motor inertia >= 0 [kg m^2]")
    sig = signals or prepare_motion(t, u, theta, tau_s, dtheta, delay, smooth_s)
    vmax = float(np.max(np.abs(sig.v)))
    if vmax <= 0:
        raise ParameterError("theta", "no motion", "a log in which the motor moves")
    both = bool(
        np.count_nonzero(sig.v > 0.05 * vmax) > 10 and np.count_nonzero(sig.v < -0.05 * vmax) > 10
    )
    with_load = sig.has_load and float(np.ptp(sig.load)) > 1e-6
    out = []
    for kind in models:
        warnings: list[str] = []
        determined = True
        v_s = math.nan
        try:
            if kind == "stribeck":
                v_s = _search_vs(sig, with_load, B, vmax, both)
            names, X, y, p, e = _fit_one(sig, kind, v_s, with_load, B, bias=both)
        except _Singular:
            if kind == "stribeck" and len(models) > 1:
                continue  # reported by choose_model's callers as not fitted
            raise ParameterError(
                "theta",
                "a motion that does not separate the friction terms",
                "a motion with many different speeds in both directions",
            ) from None
        at_bound = [
            k
            for k, val in zip(names, p)
            if _at_bound(k, float(val)) and (both or k not in ("f_c", "df"))
        ]
        free = [i for i, k in enumerate(names) if k not in at_bound]
        std = np.full(len(names), math.nan)
        if free:
            Xf = X[:, free]
            cov = hac_covariance(Xf, e)
            std[free] = np.sqrt(np.clip(np.diag(cov), 0.0, np.inf))
            # the sandwich alone is optimistic here (errors in the velocity regressors,
            # slow drifts): a delete-a-block jackknife over contiguous stretches of the
            # log, with its Student-t quantile, is taken where it is wider
            std = np.fmax(std, _jackknife_std(X, y, names))
        if kind == "stribeck":
            # the width of the v_s valley adds to the other intervals
            std = _widen_for_vs(sig, with_load, B, v_s, names, p, std, both)
        # the systematic part: a timing error of the measurements against the command
        sysb = np.zeros(len(names))
        if sig.u_rate.size == sig.y.size and sig.timing_s > 0:
            G = np.einsum("ni,nj->ij", X, X)
            b0 = np.einsum("ni,n->i", X, y)
            sysb = timing_bias(
                X,
                sig.u_rate[sig.sliding],
                sig.timing_s,
                lambda db, G=G, b0=b0, names=names, p=p: _bounded_solve(G, b0 + db, names) - p,
            )
        est = dict.fromkeys(("f_c", "f_s", "v_s", "f_v", "f_l", "bias", "B"), math.nan)
        ci: dict[str, tuple[float, float]] = {}
        val = dict(zip(names, p))
        sd = dict(zip(names, std))
        sy = dict(zip(names, sysb))
        for k in ("f_c", "f_v", "f_l", "bias", "B"):
            if k in val:
                est[k] = float(val[k])
                ci[k] = _interval(k, val[k], sd[k], sy[k])
        if B is not None:
            est["B"] = float(B)
        if kind == "stribeck":
            est["f_s"] = float(val["f_c"] + val["df"])
            s = math.hypot(sd["f_c"], sd["df"]) if math.isfinite(sd["df"]) else sd["f_c"]
            sy_s = abs(float(sy["f_c"] + sy["df"]))
            ci["f_s"] = (est["f_s"] - Z95 * s - sy_s, est["f_s"] + Z95 * s + sy_s)
            est["v_s"] = float(v_s)
            lo_vs, hi_vs = _vs_range(vmax)
            df_std = sd["df"]
            if "df" in at_bound or not (val["df"] > 2.0 * df_std):
                determined = False
                warnings.append(
                    f"no Stribeck effect resolved in this motion (f_s - f_c = {val['df']:.3g}"
                    f" +- {Z95 * df_std:.2g} Nm): the Coulomb + viscous model is the one the "
                    "data support (slow passes below v_s would show it)"
                )
            elif not (lo_vs + 0.05 < math.log(v_s) < hi_vs - 0.05):
                determined = False
                warnings.append(
                    f"v_s = {v_s:.3g} rad/s at the end of its search range "
                    f"[{math.exp(lo_vs):.3g}, {math.exp(hi_vs):.3g}]: not determined by this "
                    "motion"
                )
        else:
            est["f_s"] = est["f_c"]
        for k in at_bound:
            shown = "f_s - f_c" if k == "df" else k
            if k != "df":
                warnings.append(
                    f"{shown} = {_LOWER[k]:g} at its physical bound: the data push it lower "
                    "(an unmodelled effect, or a motion that does not excite it)"
                )
        combined = math.nan
        if not both:
            combined = est["f_c"]
            warnings.append(
                "the motion runs in one direction only: f_c and the bias are not separable "
                f"(their sum in this direction is {combined:.4g} Nm); f_c, f_s and the bias "
                "are not determined (record both directions)"
            )
            for k in ("f_c", "f_s", "bias"):
                est[k] = math.nan
                ci.pop(k, None)
            at_bound = [k for k in at_bound if k not in ("f_c", "df")]
            determined = kind == "coulomb"
        n = y.size
        rss = float(np.einsum("i,i", e, e))
        k_par = len(names) + (1 if kind == "stribeck" else 0)
        bic = n * math.log(max(rss / n, 1e-300)) + k_par * math.log(n)
        out.append(
            MotionFit(
                kind=kind,
                estimates=est,
                ci=ci,
                at_bound=["f_s" if k == "df" else k for k in at_bound],
                rms=math.sqrt(rss / n),
                bic=bic,
                n_params=k_par,
                warnings=warnings,
                determined=determined,
                combined_level=combined,
                systematic={
                    k: (sy_s if k == "f_s" else float(sy[k]))
                    for k in ci
                    if k in sy or (k == "f_s" and kind == "stribeck")
                },
            )
        )
    return out


#: contiguous blocks of the delete-a-block jackknife, and the 97.5 % Student-t quantile
#: of its degrees of freedom (19) over the normal one: the factor on its spread
JACKKNIFE_BLOCKS = 20
_T19_OVER_Z = 2.093024 / Z95


def _jackknife_std(X: np.ndarray, y: np.ndarray, names: list[str]) -> np.ndarray:
    """Delete-a-block jackknife standard errors of the bounded fit (scaled by the
    Student-t over the normal quantile, so that ``Z95`` times it is a 95 % interval)."""
    nb = JACKKNIFE_BLOCKS
    if y.size < 20 * nb:
        return np.full(len(names), math.nan)
    # each block's cross products once; a fit without block b is the whole sum minus
    # block b's (the same normal equations as on the remaining rows, a pass over the
    # log instead of twenty)
    edges = [int(b[0]) for b in np.array_split(np.arange(y.size), nb)] + [y.size]
    Gb = [np.einsum("ni,nj->ij", X[a:c], X[a:c]) for a, c in zip(edges[:-1], edges[1:])]
    bb = [np.einsum("ni,n->i", X[a:c], y[a:c]) for a, c in zip(edges[:-1], edges[1:])]
    G_all, b_all = np.sum(Gb, axis=0), np.sum(bb, axis=0)
    ps = []
    for Gk, bk in zip(Gb, bb):
        ps.append(_bounded_solve(G_all - Gk, b_all - bk, names))
    P = np.array(ps)
    var = (nb - 1) / nb * np.sum((P - P.mean(axis=0)) ** 2, axis=0)
    return np.sqrt(var) * _T19_OVER_Z


def _at_bound(name: str, value: float) -> bool:
    low = _LOWER[name]
    return low is not None and value <= low + 1e-12


def _interval(name: str, value: float, std: float, sys: float = 0.0) -> tuple[float, float]:
    """The 95 % interval: the statistical half-width ``Z95 std`` plus the systematic
    bound ``sys`` (timing), clipped at the physical bound."""
    if not math.isfinite(std):
        return (float(value), float(value))
    half = Z95 * std + (abs(sys) if math.isfinite(sys) else 0.0)
    lo = value - half
    if _LOWER.get(name) is not None:
        lo = max(lo, float(_LOWER[name]))  # type: ignore[arg-type]
    return (float(lo), float(value + half))


def _rss_vs(sig, with_load, B, log_vs: float, bias: bool = True) -> float:
    names, G, b, yy, _c = _system(sig, "stribeck", math.exp(log_vs), with_load, B, bias)
    try:
        p = _bounded_solve(G, b, names)
    except _Singular:
        return math.inf
    return _rss(G, b, yy, p)


def _vs_range(vmax: float) -> tuple[float, float]:
    """Search range of ``log v_s``: a Stribeck velocity near the largest speed of the
    log is indistinguishable from the Coulomb and viscous terms (the hump spans the
    whole motion), so it must stay below a quarter of it."""
    return math.log(max(vmax * 1e-3, 1e-9)), math.log(0.25 * vmax)


def _search_vs(sig, with_load, B, vmax: float, bias: bool = True) -> float:
    from scipy.optimize import minimize_scalar

    lo, hi = _vs_range(vmax)
    grid = np.linspace(lo, hi, 15)
    costs = [_rss_vs(sig, with_load, B, g, bias) for g in grid]
    if not np.isfinite(min(costs)):
        raise _Singular()
    i = int(np.argmin(costs))
    res = minimize_scalar(
        lambda g: _rss_vs(sig, with_load, B, g, bias),
        bounds=(grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]),
        method="bounded",
        options={"xatol": 1e-4},
    )
    return math.exp(float(res.x))


def _widen_for_vs(sig, with_load, B, v_s, names, p, std, bias=True):
    """Add the uncertainty of ``v_s`` (profile curvature) to the linear parameters: the
    sensitivity of each to ``log v_s`` times the interval of ``log v_s``."""
    h = 0.02
    lv = math.log(v_s)
    c0 = _rss_vs(sig, with_load, B, lv, bias)
    cp = _rss_vs(sig, with_load, B, lv + h, bias)
    cm = _rss_vs(sig, with_load, B, lv - h, bias)
    curv = (cp + cm - 2 * c0) / (h * h)
    n = sig.y.size
    s2 = c0 / max(n - len(names) - 1, 1)
    if not math.isfinite(curv) or curv <= 0:
        return std
    var_log = 2.0 * s2 / curv
    pp = _fit_one(sig, "stribeck", math.exp(lv + h), with_load, B, bias)[3]
    pm = _fit_one(sig, "stribeck", math.exp(lv - h), with_load, B, bias)[3]
    sens = (pp - pm) / (2 * h)
    return np.sqrt(np.where(np.isfinite(std), std**2, 0.0) + sens**2 * var_log)


def choose_model(
    fits: Sequence[MotionFit], held_out: Sequence[MotionSignals] = ()
) -> tuple[MotionFit, str]:
    """The model to report and why: the smallest held-out RMS when held-out logs are
    given (a more complex model must win by 2 %), otherwise the smallest BIC; a model
    whose parameters the motion does not determine is chosen only if nothing else
    is."""
    if not fits:
        raise ParameterError("fits", "none", "at least one fitted model")
    skipped = [f.kind for f in fits if not f.determined]
    if len(skipped) < len(fits):
        fits = [f for f in fits if f.determined]
    note = f"; {', '.join(skipped)} not determined by the motion" if skipped else ""
    if held_out:
        scores = [float(np.mean([f.rms_on(s) for s in held_out])) for f in fits]
        best = 0
        for i in range(1, len(fits)):
            if scores[i] < 0.98 * scores[best]:
                best = i
        why = (
            "smallest held-out RMS ("
            + ", ".join(f"{f.kind} {s:.4g} Nm" for f, s in zip(fits, scores))
            + ")"
        )
        return fits[best], why + note
    i = int(np.argmin([f.bic for f in fits]))
    why = "smallest BIC (" + ", ".join(f"{f.kind} {f.bic:.1f}" for f in fits) + ")"
    return fits[i], why + note


def summary(fits: Sequence[MotionFit], held_out: dict[str, MotionSignals] | None = None) -> Any:
    """One row a model: parameters, in-sample RMS and held-out RMS per file."""
    rows = []
    for f in fits:
        row: dict[str, Any] = {"model": f.kind}
        row.update({k: v for k, v in f.estimates.items() if math.isfinite(v)})
        row["rms_in_sample"] = f.rms
        for name, s in (held_out or {}).items():
            row[f"rms_{name}"] = f.rms_on(s)
        rows.append(row)
    return rows
