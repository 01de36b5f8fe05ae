"""Parametric fits of a model form: filtered least squares, output error, frequency domain.

All three work on the *aligned* channels of :func:`align`: the measurements shifted by
the sensor delay, and the input ``w`` a held (zero-order-hold) torque, so that the
discrete model is the exact ZOH equivalent of ``P(s)``:

- :func:`fit_fls` -- time-domain equation error with a state-variable filter
  ``F(s) = (lam / (s + lam))^(n+1)``: ``sum_j p_j F R_j = F T`` solved by least squares
  (``F s^k y`` discretised as first-order hold of the sampled output, ``F s^k w`` as
  zero-order hold of the held input, both exact for their signal class), plus a constant
  (torque offset);
- :func:`fit_oe` -- output error: the ZOH model simulated from ``w``, its initial
  conditions and an input offset fitted linearly (variable projection), the parameters
  by Levenberg-Marquardt;
- :func:`fit_frequency` -- weighted nonlinear least squares between the measured
  response and the ZOH model on the unit circle, each point weighted by its variance
  from the coherence (:func:`~flexjoint.identify.frequency.variance_of_G`).

Confidence intervals come from the Jacobian (information matrix) of each fit.  The time
domain residuals are coloured, so their covariance is the sandwich
``(J'J)^-1 (sum_l w_l Gamma_l) (J'J)^-1`` with Bartlett weights (Newey & West), the lag
window chosen from the residual's autocorrelation.

Examples
--------
>>> import numpy as np
>>> from flexjoint.identify.forms import form
>>> rng = np.random.default_rng(1)
>>> Ts = 1e-3; w = np.repeat(rng.standard_normal(4000), 5)
>>> import scipy.signal as ss
>>> b, a, _ = ss.cont2discrete(([2.0], [1.0, 3.0]), Ts, "zoh")
>>> y = ss.lfilter(np.ravel(b), a, w) + 1e-4 * rng.standard_normal(w.size)
>>> fit = fit_fls(Channels(w, y, None, Ts, 0), form("tf", 0, 1), lam=2 * np.pi * 20)
>>> [round(float(x), 2) for x in fit.p[:2]]
[3.0, 2.0]
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from flexjoint.errors import ParameterError

from . import _lin as L
from .forms import Form, Term
from .frequency import FrequencyResponse, variance_of_G

__all__ = [
    "Channels",
    "Fit",
    "align",
    "fit_fls",
    "fit_oe",
    "fit_frequency",
    "zoh_model",
    "simulate_output",
    "hac_covariance",
    "fit_percent",
    "Z95",
    "smooth_correction",
    "is_stable_form",
]

#: two-sided 95 % normal quantile
Z95 = 1.959963984540054


@dataclass(frozen=True)
class Channels:
    """Aligned input and output of a fit: ``w`` held over each sample period, ``y`` the
    output at the same instants, ``r`` the excitation (or None)."""

    w: np.ndarray
    y: np.ndarray
    r: np.ndarray | None
    Ts: float
    delay: int

    def __len__(self) -> int:
        return int(self.w.size)

    def window(self, k0: int, k1: int) -> Channels:
        return Channels(
            self.w[k0:k1],
            self.y[k0:k1],
            None if self.r is None else self.r[k0:k1],
            self.Ts,
            self.delay,
        )


@dataclass(frozen=True)
class Fit:
    """One parametric fit.

    Attributes
    ----------
    method : ``"fls"``, ``"oe"`` or ``"frequency"``
    names : parameter names
    p : estimates
    cov : their covariance
    rms : RMS of the residual (target units for fls, output units for oe, normalised
        for frequency)
    n : number of residuals
    cond : condition number of the column-scaled information matrix
    notes : remarks of the fit (delay chosen, filter bandwidth, ...)
    """

    method: str
    names: tuple[str, ...]
    p: np.ndarray
    cov: np.ndarray
    rms: float
    n: int
    cond: float
    notes: tuple[str, ...] = field(default=())

    @property
    def std(self) -> np.ndarray:
        return np.sqrt(np.clip(np.diag(self.cov), 0.0, np.inf))

    def ci(self) -> np.ndarray:
        """95 % confidence intervals, one ``(low, high)`` row a parameter."""
        s = self.std
        return np.c_[self.p - Z95 * s, self.p + Z95 * s]

    def as_dict(self) -> dict:
        ci = self.ci()
        return {
            "estimates": {k: float(v) for k, v in zip(self.names, self.p)},
            "ci": {k: [float(a), float(b)] for k, (a, b) in zip(self.names, ci)},
            "rms": float(self.rms),
            "condition": float(self.cond),
            "notes": list(self.notes),
        }


def align(
    u: np.ndarray,
    y: np.ndarray,
    Ts: float,
    delay: int,
    tau_s: np.ndarray | None = None,
    r: np.ndarray | None = None,
) -> Channels:
    """Undo a measurement delay of ``delay`` samples and build the held input.

    ``y[k + delay]`` was measured at tick ``k``; the held input over ``[t_k, t_k+1)`` is
    ``u[k]`` minus the mean joint torque over the interval (the trapezoid
    ``(tau_s[k] + tau_s[k+1]) / 2`` of the samples after :func:`smooth_correction`).
    """
    if not isinstance(delay, (int, np.integer)) or delay < 0:
        raise ParameterError("delay", delay, "an integer >= 0 [samples]")
    n = u.size - delay - 1
    if n < 16:
        raise ParameterError("samples", u.size, f"more than {delay + 17} samples")
    ya = y[delay : delay + n]
    w = u[:n].astype(float).copy()
    if tau_s is not None:
        ta = smooth_correction(tau_s[delay : delay + n + 1].astype(float))
        w -= 0.5 * (ta[:-1] + ta[1:])
    ra = None if r is None else r[:n]
    return Channels(w, ya.astype(float), ra, Ts, int(delay))


# --------------------------------------------------------------------------- helpers
def smooth_correction(x: np.ndarray) -> np.ndarray:
    """``x - delta^2 x / 12``: samples whose linear interpolation (first-order hold, or
    the trapezoid mean over a period) matches the smooth signal to O((omega Ts)^4)
    instead of O((omega Ts)^2) (the interpolation's response is ``sinc^2(omega Ts/2)
    ~ 1 - (omega Ts)^2 / 12``)."""
    if x.size < 3:
        return x.copy()
    d2 = np.empty_like(x)
    d2[1:-1] = x[2:] - 2.0 * x[1:-1] + x[:-2]
    d2[0], d2[-1] = d2[1], d2[-2]
    return x - d2 / 12.0


def zoh_model(f: Form, p, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """``(numd, dend)`` of the ZOH equivalent of ``P(s)`` (powers of ``z^-1``)."""
    num, den = f.tf(p)
    return L.c2d(num, den, Ts, "zoh")


def hac_covariance(X: np.ndarray, e: np.ndarray, H: np.ndarray | None = None) -> np.ndarray:
    """Covariance of least-squares estimates with coloured residuals ``e``: the sandwich
    ``H^-1 S H^-1``, ``H = X'X`` (or the given information matrix), ``S`` the
    Bartlett-weighted sum of the autocovariances of ``X_k e_k`` up to a lag chosen where
    the autocorrelation of ``e`` has decayed (Newey & West, 1987)."""
    from scipy.fft import irfft, next_fast_len, rfft

    N, p = X.shape
    g = X * e[:, None]
    L_ = _lag_window(e)
    nfft = next_fast_len(N + L_ + 1, real=True)
    Gf = rfft(g, n=nfft, axis=0)
    S = np.zeros((p, p))
    w = 1.0 - np.arange(L_ + 1) / (L_ + 1.0)
    for i in range(p):
        for j in range(i, p):
            cc = irfft(Gf[:, i] * np.conj(Gf[:, j]), n=nfft)
            # cc[l] = sum_k g_i[k+l] g_j[k];  cc[-l] = sum_k g_i[k] g_j[k+l]
            pos = cc[: L_ + 1]
            neg = cc[nfft - L_ :][::-1] if L_ > 0 else cc[:0]
            s_ = float(np.einsum("i,i", w, pos) + np.einsum("i,i", w[1:], neg))
            S[i, j] = S[j, i] = s_
    Hm = L.gram(X) if H is None else H
    Hi = L.pinv_sym(Hm)
    return L.mm(L.mm(Hi, S), Hi)


def _lag_window(e: np.ndarray) -> int:
    from scipy.fft import irfft, next_fast_len, rfft

    N = e.size
    x = e - e.mean()
    m = min(N, 20000)
    nfft = next_fast_len(N + m, real=True)
    Xf = rfft(x, n=nfft)
    acf = irfft(Xf * np.conj(Xf), n=nfft)[:m]
    if acf[0] <= 0:
        return 1
    acf = acf / acf[0]
    below = np.flatnonzero(np.abs(acf) < 0.05)
    l0 = int(below[0]) if below.size else acf.size
    return int(min(max(3 * l0, 10), max(N // 10, 1)))


def _cond(H: np.ndarray) -> float:
    d = np.sqrt(np.clip(np.abs(np.diag(H)), 1e-300, np.inf))
    w = np.linalg.eigvalsh(H / np.outer(d, d))
    return float(w[-1] / w[0]) if w[0] > 0 else math.inf


# --------------------------------------------------------------------------- FLS
def _svf_filtered(x: np.ndarray, powers: set[int], order: int, lam: float, Ts: float, hold: str):
    """``s^k F(s) x`` for each ``k`` in ``powers``, ``F = (lam/(s+lam))^order`` realised as
    a chain of first-order lags (well scaled), discretised by ``hold``."""
    from scipy.signal import lfilter

    if max(powers) >= order:
        raise ValueError(f"s^{max(powers)} F(s) is not strictly proper for order {order}")
    A = -lam * np.eye(order) + lam * np.eye(order, k=-1)
    B = np.zeros((order, 1))
    B[0, 0] = lam
    out = {}
    C = np.zeros((1, order))
    C[0, -1] = 1.0
    for k in range(max(powers) + 1):
        if k in powers:
            b, a = L.c2d_ss(A, B, C, 0.0, Ts, hold)
            out[k] = lfilter(b, a, x)
        C = L.mm(C, A)
    return out


def _combine(terms: list[Term], fy: dict, fw: dict) -> np.ndarray:
    acc = None
    for side, k, c in terms:
        col = c * (fy[k] if side == "y" else fw[k])
        acc = col if acc is None else acc + col
    assert acc is not None
    return acc


def fit_fls(ch: Channels, f: Form, lam: float, offset: bool = True, covariance: bool = True) -> Fit:
    """Filtered least squares (time-domain equation error) of form ``f``; ``lam`` the
    state-variable filter's bandwidth [rad/s] (``covariance=False``: estimates only)."""
    target, regs = f.equation()
    order = f.den_order + 1
    py = {k for side, k, _ in target + [t for r in regs for t in r] if side == "y"}
    pw = {k for side, k, _ in target + [t for r in regs for t in r] if side == "w"}
    fy = _svf_filtered(smooth_correction(ch.y), py, order, lam, ch.Ts, "foh")
    fw = _svf_filtered(ch.w, pw | {0}, order, lam, ch.Ts, "zoh")
    cols = [_combine(r, fy, fw) for r in regs]
    if offset:
        cols.append(_svf_filtered(np.ones_like(ch.w), {0}, order, lam, ch.Ts, "zoh")[0])
    X = np.column_stack(cols)
    Y = _combine(target, fy, fw)
    drop = int(math.ceil((order + 8.0) / (lam * ch.Ts)))
    if X.shape[0] - drop < 4 * X.shape[1]:
        raise ParameterError(
            "samples", len(ch), f"a record longer than the filter transient ({drop} samples)"
        )
    X, Y = X[drop:], Y[drop:]
    p, H = L.lstsq(X, Y)
    e = Y - np.einsum("ij,j->i", X, p)
    cov = hac_covariance(X, e, H) if covariance else np.full((p.size, p.size), np.nan)
    names = f.params + (("offset",) if offset else ())
    notes = (f"state-variable filter {lam / (2 * math.pi):.3g} Hz, order {order}",)
    rms = math.sqrt(float(np.einsum("i,i", e, e)) / e.size)
    return Fit("fls", names, p, cov, rms, int(e.size), _cond(H), notes)


# --------------------------------------------------------------------------- OE
def _basis(dend: np.ndarray, numd: np.ndarray, N: int, offset: bool) -> np.ndarray:
    """Orthonormal basis of the free responses (every initial condition) and, with
    ``offset``, of the response to a constant input."""
    from scipy.signal import lfilter

    n = len(dend) - 1
    imp = np.zeros(N)
    imp[0] = 1.0
    h = lfilter([1.0], dend, imp)
    cols = [np.r_[np.zeros(i), h[: N - i]] for i in range(n)]
    if offset:
        cols.append(lfilter(numd, dend, np.ones(N)))
    return L.orthonormal(np.column_stack(cols))


def _project_out(Q: np.ndarray, r: np.ndarray) -> np.ndarray:
    return r - np.einsum("ij,j->i", Q, np.einsum("ji,j->i", Q, r))


def simulate_output(
    f: Form, p, w: np.ndarray, y: np.ndarray, Ts: float, offset: bool = True
) -> np.ndarray:
    """The model's output for the held input ``w``, with the initial conditions (and an
    input offset) fitted to ``y`` by least squares."""
    from scipy.signal import lfilter

    numd, dend = zoh_model(f, p, Ts)
    yh = lfilter(numd, dend, w)
    Q = _basis(dend, numd, w.size, offset)
    return y - _project_out(Q, y - yh)


def is_stable_form(f: Form, p) -> bool:
    """No pole of ``P(s)`` in the open right half plane (integrators allowed)."""
    _, den = f.tf(p)
    r = np.roots(np.trim_zeros(np.asarray(den, float), "f"))
    if r.size == 0:
        return True
    return bool(np.all(r.real <= 1e-9 * max(1.0, float(np.max(np.abs(r))))))


def fit_oe(ch: Channels, f: Form, p0, offset: bool = True, max_iter: int = 30) -> Fit:
    """Output-error fit of a stable (or integrating) form from the start ``p0``."""
    p0 = np.asarray(p0, dtype=float)[: len(f.params)]
    if not is_stable_form(f, p0):
        raise ParameterError(
            "model",
            f.name,
            "a stable model for output error (an unstable plant cannot be simulated open "
            "loop: use the filtered least-squares or frequency-domain fit)",
        )
    y = ch.y
    scale = np.where(np.abs(p0) > 0, np.abs(p0), 1.0)

    def resid(x: np.ndarray) -> np.ndarray:
        try:
            return y - simulate_output(f, x * scale, ch.w, y, ch.Ts, offset)
        except (ValueError, np.linalg.LinAlgError):
            return np.full(y.size, 1e6)

    x, e, J, nfev = L.levmar(resid, p0 / scale, max_iter=max_iter)
    p = x * scale
    J = J / scale
    H = L.gram(J)
    cov = hac_covariance(J, e, H)
    notes = (f"output error, {nfev} evaluations",)
    rms = math.sqrt(float(np.einsum("i,i", e, e)) / e.size)
    return Fit("oe", f.params, p, cov, rms, int(e.size), _cond(H), notes)


# --------------------------------------------------------------------------- frequency
def _model_response(f: Form, p, omega: np.ndarray, Ts: float) -> np.ndarray:
    numd, dend = zoh_model(f, p, Ts)
    zi = np.exp(-1j * omega * Ts)  # z^-1
    return np.polyval(numd[::-1], zi) / np.polyval(dend[::-1], zi)


def fit_frequency(
    fr: FrequencyResponse, f: Form, p0, mask: np.ndarray | None = None, max_iter: int = 60
) -> Fit:
    """Weighted nonlinear least squares on the measured response ``fr`` (of the aligned
    channels) against the ZOH model, from the start ``p0``."""
    m = np.ones(fr.f.size, bool) if mask is None else np.asarray(mask, bool)
    if m.sum() < len(f.params) + 1:
        raise ParameterError(
            "frequency response", int(m.sum()), f"more than {len(f.params)} excited frequencies"
        )
    G = fr.G[m]
    om = fr.omega[m]
    sig = np.sqrt(variance_of_G(fr)[m]) + 1e-12 * np.abs(G)
    p0 = np.asarray(p0, dtype=float)[: len(f.params)]
    scale = np.where(np.abs(p0) > 0, np.abs(p0), 1.0)

    def resid(x: np.ndarray) -> np.ndarray:
        d = (G - _model_response(f, x * scale, om, fr.Ts)) / sig
        return np.r_[d.real, d.imag]

    x, e, J, _ = L.levmar(resid, p0 / scale, max_iter=max_iter)
    p = x * scale
    J = J / scale
    dof = max(e.size - p.size, 1)
    s2 = float(np.einsum("i,i", e, e)) / dof
    H = L.gram(J)
    cov = L.pinv_sym(H) * s2
    notes = (f"{int(m.sum())} frequencies, {fr.estimator} estimate, chi2/dof {s2:.3g}",)
    return Fit("frequency", f.params, p, cov, math.sqrt(s2), int(e.size), _cond(H), notes)


def fit_percent(y: np.ndarray, yhat: np.ndarray) -> float:
    """``100 (1 - |y - yhat| / |y - mean(y)|)`` (100 = perfect)."""
    den = float(np.linalg.norm(y - np.mean(y)))
    if den == 0.0:
        return math.nan
    return 100.0 * (1.0 - float(np.linalg.norm(y - yhat)) / den)
