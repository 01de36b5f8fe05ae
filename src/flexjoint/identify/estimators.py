"""Parametric fits of a model form: filtered least squares, output error, frequency domain.

All of them work on the *aligned* channels of :func:`flexjoint.identify.data.align`: the measurements shifted by
the sensor delay, and the input ``w`` a held (zero-order-hold) torque, so that the
discrete model is the exact ZOH equivalent of ``P(s)``:

- :func:`fit_fls` -- time-domain equation error with a state-variable filter
  ``F(s) = (lam / (s + lam))^(n+1)``: ``sum_j p_j F R_j = F T`` solved by least squares
  (``F s^k y`` discretised as first-order hold of the sampled output, ``F s^k w`` as
  zero-order hold of the held input, both exact for their signal class), plus a constant
  (torque offset);
- :func:`fit_iv_stretches` -- refined instrumental variables: the regressors of
  filtered least squares, instrumented by the same filters applied to the model's
  simulated output (from ``w`` only), iterated from the least-squares estimate;
  consistent when the measured output carries errors that feed back into the command
  (a quantised angle under a controller), where least squares is biased;
- :func:`fit_oe` -- output error: the ZOH model simulated from ``w``, its initial
  conditions and an input offset fitted linearly (variable projection), the parameters
  by Levenberg-Marquardt;
- :func:`fit_frequency` -- weighted nonlinear least squares between the measured
  response and the ZOH model on the unit circle, each point weighted by its variance
  from the coherence (:func:`~flexjoint.identify.frequency.variance_of_G`).

Confidence intervals come from the Jacobian (information matrix) of each fit, with the
coloured-residual covariance of :mod:`flexjoint.identify.stats`.  Each fit returns a
:class:`Fit`.

Examples
--------
>>> import numpy as np
>>> from flexjoint.identify.data import Channels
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

import functools
import math
from dataclasses import dataclass, field, replace

import numpy as np

from flexjoint.errors import ParameterError

from . import numerics as N
from .data import Channels, smooth_correction
from .forms import Form, Term, is_stable_form, model_response, simulate_output, zoh_model
from .frequency import FrequencyResponse, variance_of_G
from .stats import Z95, condition, hac_covariance

__all__ = [
    "Fit",
    "fit_fls",
    "fit_fls_stretches",
    "fit_iv_stretches",
    "fit_oe",
    "fit_frequency",
    "svf_filtered",
]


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


# --------------------------------------------------------------------------- FLS
def _ss_discrete(A: np.ndarray, B: np.ndarray, C: np.ndarray, Ts: float, hold: str):
    """``(b, a)`` of ``C (sI - A)^-1 B`` discretised by ``hold`` (the design layer's
    :func:`~flexjoint.identify.numerics.discrete_tf`)."""
    from scipy.signal import ss2tf

    num, den = ss2tf(A, B, C, np.zeros((1, 1)))
    return N.discrete_tf(np.ravel(num), den, Ts, hold)


def svf_filtered(x: np.ndarray, powers: set[int], order: int, lam: float, Ts: float, hold: str):
    """``s^k F(s) x`` for each ``k`` in ``powers``, ``F = (lam/(s+lam))^order`` realised as
    a chain of first-order lags (well scaled), discretised by ``hold``."""
    from scipy.signal import lfilter

    if max(powers) >= order:
        raise ValueError(f"s^{max(powers)} F(s) is not strictly proper for order {order}")
    out = {}
    for k in sorted(powers):
        b, a = _svf_coefficients(order, float(lam), float(Ts), hold, k)
        out[k] = lfilter(b, a, x)
    return out


@functools.lru_cache(maxsize=256)
def _svf_coefficients(order: int, lam: float, Ts: float, hold: str, k: int):
    """``(b, a)`` of ``s^k F(s)``, ``F = (lam/(s+lam))^order`` as a chain of first-order
    lags, discretised by ``hold`` (the fits filter with the same few filters many
    times: the delay, the torque sensor's timing and the timing bound)."""
    A = -lam * np.eye(order) + lam * np.eye(order, k=-1)
    B = np.zeros((order, 1))
    B[0, 0] = lam
    C = np.zeros((1, order))
    C[0, -1] = 1.0
    for _ in range(k):
        C = N.mm(C, A)
    b, a = _ss_discrete(A, B, C, Ts, hold)
    b.flags.writeable = False
    a.flags.writeable = False
    return b, a


def _shifted_zoh(A: np.ndarray, B: np.ndarray, C: np.ndarray, Ts: float, shift: float):
    """``(b_now, b_prev, a)``: the exact sampled response of ``C (sI - A)^-1 B`` to a
    held input that changes ``shift`` seconds after each sample (``0 <= shift < Ts``):
    ``x[k+1] = Phi x[k] + G_now u[k] + G_prev u[k-1]``, the previous command acting
    over the first ``shift`` seconds of each period; ``y = lfilter(b_now, a, u) +
    lfilter(b_prev, a, u[k-1])``."""
    from scipy.linalg import expm
    from scipy.signal import ss2tf

    n = A.shape[0]

    def gamma(tau: float) -> tuple[np.ndarray, np.ndarray]:
        M = np.zeros((n + 1, n + 1))
        M[:n, :n], M[:n, n:] = A * tau, B * tau
        E = expm(M)
        return E[:n, :n], E[:n, n:]  # e^{A tau}, int_0^tau e^{A s} ds B

    Phi, _ = gamma(Ts)
    E_late, G_now = gamma(Ts - shift)
    _, G_f = gamma(shift)
    G_prev = N.mm(E_late, G_f)
    D = np.zeros((1, 1))
    b_now, a = ss2tf(Phi, G_now, C, D)
    b_prev, _ = ss2tf(Phi, G_prev, C, D)
    return np.ravel(b_now), np.ravel(b_prev), np.asarray(a, float)


def svf_filtered_shifted(
    u: np.ndarray, powers: set[int], order: int, lam: float, Ts: float, shift: float
) -> dict[int, np.ndarray]:
    """``s^k F(s) u`` of a held command that changes ``shift`` seconds after each sample
    (a sub-tick measurement latency), exactly (:func:`_shifted_zoh`)."""
    from scipy.signal import lfilter

    if max(powers) >= order:
        raise ValueError(f"s^{max(powers)} F(s) is not strictly proper for order {order}")
    A = -lam * np.eye(order) + lam * np.eye(order, k=-1)
    B = np.zeros((order, 1))
    B[0, 0] = lam
    C = np.zeros((1, order))
    C[0, -1] = 1.0
    prev = np.concatenate([u[:1], u[:-1]])
    out = {}
    for k in range(max(powers) + 1):
        if k in powers:
            b_now, b_prev, a = _shifted_zoh(A, B, C, Ts, shift)
            out[k] = lfilter(b_now, a, u) + lfilter(b_prev, a, prev)
        C = N.mm(C, A)
    return out


def _combine(terms: list[Term], fy: dict, fw: dict) -> np.ndarray:
    acc = None
    for side, k, c in terms:
        col = c * (fy[k] if side == "y" else fw[k])
        acc = col if acc is None else acc + col
    assert acc is not None
    return acc


def fls_transient(f: Form, lam: float, Ts: float) -> int:
    """Samples of the state-variable filter's start-up transient (dropped)."""
    return int(math.ceil((f.den_order + 1 + 8.0) / (lam * Ts)))


def _fls_rows(ch: Channels, f: Form, lam: float, offset: bool) -> tuple[np.ndarray, np.ndarray]:
    """The regressors and target of filtered least squares on one stretch of a log,
    the filter's start-up transient dropped (the filters start from rest)."""
    target, regs = f.equation()
    order = f.den_order + 1
    py = {k for side, k, _ in target + [t for r in regs for t in r] if side == "y"}
    pw = {k for side, k, _ in target + [t for r in regs for t in r] if side == "w"}
    fy = svf_filtered(smooth_correction(ch.y), py, order, lam, ch.Ts, "foh")
    if ch.shift > 0.0 and ch.u is not None:  # the command acts shift after each sample
        fw = svf_filtered(ch.w - ch.command_mean(), pw | {0}, order, lam, ch.Ts, "zoh")
        fu = svf_filtered_shifted(ch.u, pw | {0}, order, lam, ch.Ts, ch.shift)
        fw = {k: fw[k] + fu[k] for k in fw}
    else:
        fw = svf_filtered(ch.w, pw | {0}, order, lam, ch.Ts, "zoh")
    cols = [_combine(r, fy, fw) for r in regs]
    if offset:
        cols.append(svf_filtered(np.ones_like(ch.w), {0}, order, lam, ch.Ts, "zoh")[0])
    X = np.column_stack(cols)
    Y = _combine(target, fy, fw)
    drop = fls_transient(f, lam, ch.Ts)
    if X.shape[0] - drop < 4 * X.shape[1]:
        raise ParameterError(
            "samples", len(ch), f"a record longer than the filter transient ({drop} samples)"
        )
    return X[drop:], Y[drop:]


def fit_fls(ch: Channels, f: Form, lam: float, offset: bool = True, covariance: bool = True) -> Fit:
    """Filtered least squares (time-domain equation error) of form ``f``; ``lam`` the
    state-variable filter's bandwidth [rad/s] (``covariance=False``: estimates only)."""
    return fit_fls_stretches([ch], f, lam, offset, covariance)


def fit_fls_stretches(
    chs: list[Channels], f: Form, lam: float, offset: bool = True, covariance: bool = True
) -> Fit:
    """Filtered least squares over several stretches of a log (the parts between its
    gaps): each stretch filtered from rest by itself (its own initial conditions), its
    filter transient dropped, the rows of all stretches in one fit (a common offset)."""
    if len(chs) > 1:  # stretches shorter than the filter transient hold no rows
        need = fls_transient(f, lam, chs[0].Ts) + 4 * (len(f.params) + 1)
        chs = [ch for ch in chs if len(ch) > need] or chs[:1]
    rows = [_fls_rows(ch, f, lam, offset) for ch in chs]
    X = np.vstack([r[0] for r in rows])
    Y = np.concatenate([r[1] for r in rows])
    p, H = N.lstsq(X, Y)
    e = Y - np.einsum("ij,j->i", X, p)
    cov = hac_covariance(X, e, H) if covariance else np.full((p.size, p.size), np.nan)
    names = f.params + (("offset",) if offset else ())
    order = f.den_order + 1
    notes: tuple[str, ...] = (f"state-variable filter {lam / (2 * math.pi):.3g} Hz, order {order}",)
    if len(chs) > 1:
        notes += (f"{len(chs)} stretches between gaps, each filtered from rest",)
    rms = math.sqrt(float(np.einsum("i,i", e, e)) / e.size)
    return Fit("fls", names, p, cov, rms, int(e.size), condition(H), notes)


# --------------------------------------------------------------------------- IV
#: refinements of the instrumental-variable estimate (each simulates the model anew)
IV_ITERATIONS = 3


def fit_iv_stretches(
    chs: list[Channels],
    f: Form,
    lam: float,
    p0,
    noise: tuple[Channels, float] | None = None,
    covariance: bool = True,
    iterations: int = IV_ITERATIONS,
) -> Fit:
    """Refined instrumental variables over the stretches ``chs`` of a log (Young's SRIV,
    with the state-variable filter of :func:`fit_fls`): the target and regressors of
    filtered least squares from the measured output, the instruments the same regressor
    columns built from the model's output simulated from the input ``w`` alone (initial
    conditions and an input offset fitted), ``p = (Z'X)^-1 Z'Y``, the model re-simulated
    ``iterations`` times from ``p0``.

    The instruments hold no error of the measured output, so errors in it that also
    enter the command through a feedback controller (a quantised angle: a sawtooth in
    the band of the motion) bias no estimate, where least squares takes them into its
    regressors.  Noise in a measured part of ``w`` (the torque sensor's) enters the
    instruments instead: ``noise = (impulse, sigma)`` -- the aligned channels of a unit
    impulse in that sensor (:func:`~flexjoint.identify.data.align` of zeros with the
    impulse after the filter transient) and its white-noise level -- removes the
    resulting bias, its expectation ``(Z'X)^-1 M sigma^2 sum_j h_Z[j] h_Y[j]`` from the
    impulse responses of the instruments and of the target (``M`` rows).  The interval
    is the sandwich ``(Z'X)^-1 S (X'Z)^-1`` with the Newey-West ``S`` of ``Z e``.
    Raises ``ParameterError`` if the model is not stable (no simulation)."""
    from scipy.signal import lfilter

    npar = len(f.params)
    p = np.asarray(p0, dtype=float).copy()
    rows = [_fls_rows(ch, f, lam, True) for ch in chs]
    X = np.vstack([r[0] for r in rows])
    Y = np.concatenate([r[1] for r in rows])
    ZX = np.eye(X.shape[1])
    Z = X
    for _ in range(max(int(iterations), 1)):
        ps = _instrument_model(f, p[:npar])
        zs = []
        for ch in chs:
            try:
                xh = simulate_output(f, ps, ch.w, ch.y, ch.Ts)
            except (ValueError, np.linalg.LinAlgError) as exc:
                raise ParameterError("model", f.name, f"a model that simulates ({exc})") from exc
            zs.append(_fls_rows(replace(ch, y=xh), f, lam, True)[0])
        Z = np.vstack(zs)
        ZX = np.einsum("ki,kj->ij", Z, X)
        if not np.all(np.isfinite(ZX)) or abs(np.linalg.det(_unit(ZX))) < 1e-12:
            raise ParameterError("instruments", "singular", "instruments correlated with the data")
        p = np.linalg.solve(ZX, N.xty(Z, Y))
    notes: tuple[str, ...] = (
        f"refined instrumental variables, {int(iterations)} simulations, state-variable "
        f"filter {lam / (2 * math.pi):.3g} Hz",
    )
    if noise is not None and noise[1] > 0.0:
        imp, sigma = noise
        numd, dend = zoh_model(f, _instrument_model(f, p[:npar]), imp.Ts)
        Zi, _ = _fls_rows(replace(imp, y=lfilter(numd, dend, imp.w)), f, lam, True)
        _, Yi = _fls_rows(replace(imp, y=np.zeros_like(imp.w)), f, lam, True)
        c = N.xty(Zi, Yi)
        c[npar:] = 0.0  # the offset's instrument is no simulation
        bias = np.linalg.solve(ZX, Y.size * sigma**2 * c)
        p = p - bias
        notes += (
            "input-noise bias removed: "
            + ", ".join(f"{k} {-bias[i]:+.3g}" for i, k in enumerate(f.params)),
        )
    e = Y - np.einsum("ij,j->i", X, p)
    if covariance:
        Hi = np.linalg.inv(ZX)
        S = hac_covariance(Z, e, np.eye(Z.shape[1]))  # H = I: the middle S itself
        cov = N.mm(N.mm(Hi, S), Hi.T)
    else:
        cov = np.full((p.size, p.size), np.nan)
    rms = math.sqrt(float(np.einsum("i,i", e, e)) / e.size)
    names = f.params + ("offset",)
    return Fit("iv", names, p, cov, rms, int(e.size), condition(N.gram(X)), notes)


def _instrument_model(f: Form, p: np.ndarray) -> np.ndarray:
    """The model the instruments are simulated with: ``p``, the motor's ``Bn`` and
    ``Dn`` taken by magnitude (an estimate with ``Dn`` a little below zero, as a timing
    refit of a lightly damped motor gives, cannot be simulated for long; the instruments
    need only be correlated with the regressors, not exact)."""
    q = np.asarray(p, dtype=float).copy()
    if f.name == "motor":
        q = np.abs(q)
    if not is_stable_form(f, q):
        raise ParameterError(
            "model", f.name, "a stable model for the instrumental variables (simulated)"
        )
    return q


def _unit(A: np.ndarray) -> np.ndarray:
    """``A`` scaled to a unit diagonal magnitude (for a singularity test)."""
    d = np.sqrt(np.clip(np.abs(np.diag(A)), 1e-300, np.inf))
    return A / np.outer(d, d)


# --------------------------------------------------------------------------- OE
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

    x, e, J, nfev = N.levmar(resid, p0 / scale, max_iter=max_iter)
    p = x * scale
    J = J / scale
    H = N.gram(J)
    cov = hac_covariance(J, e, H)
    notes = (f"output error, {nfev} evaluations",)
    rms = math.sqrt(float(np.einsum("i,i", e, e)) / e.size)
    return Fit("oe", f.params, p, cov, rms, int(e.size), condition(H), notes)


# --------------------------------------------------------------------------- frequency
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
        d = (G - model_response(f, x * scale, om, fr.Ts)) / sig
        return np.r_[d.real, d.imag]

    x, e, J, _ = N.levmar(resid, p0 / scale, max_iter=max_iter)
    p = x * scale
    J = J / scale
    dof = max(e.size - p.size, 1)
    s2 = float(np.einsum("i,i", e, e)) / dof
    H = N.gram(J)
    cov = N.pinv_sym(H) * s2
    notes = (f"{int(m.sum())} frequencies, {fr.estimator} estimate, chi2/dof {s2:.3g}",)
    return Fit("frequency", f.params, p, cov, math.sqrt(s2), int(e.size), condition(H), notes)
