"""Statistics of the fits: interval half-widths, the coloured-residual covariance, the
condition of the information matrix, whether a parameter is determined, fit %.

Confidence intervals come from the Jacobian (information matrix) of each fit.  The time
domain residuals are coloured, so their covariance is the sandwich
``(J'J)^-1 (sum_l w_l Gamma_l) (J'J)^-1`` with Bartlett weights (Newey & West), the lag
window chosen from the residual's autocorrelation (:func:`hac_covariance`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .numerics import gram, mm, pinv_sym

if TYPE_CHECKING:
    from .estimators import Fit

__all__ = [
    "Z95",
    "REL_CI_LIMIT",
    "hac_covariance",
    "lag_window",
    "condition",
    "determinedness",
    "fit_percent",
    "resolution",
    "quantisation_bias",
    "QUANT_SEED",
]

#: the seed of the quantisation-noise realisation of the bias bounds (fixed: a bound is
#: the same on every run)
QUANT_SEED = 20260

#: two-sided 95 % normal quantile
Z95 = 1.959963984540054
#: a parameter whose relative 95 % half-width exceeds this is "not determined"
REL_CI_LIMIT = 0.5


def hac_covariance(X: np.ndarray, e: np.ndarray, H: np.ndarray | None = None) -> np.ndarray:
    """Covariance of least-squares estimates with coloured residuals ``e``: the sandwich
    ``H^-1 S H^-1``, ``H = X'X`` (or the given information matrix), ``S`` the
    Bartlett-weighted sum of the autocovariances of ``X_k e_k`` up to a lag chosen where
    the autocorrelation of ``e`` has decayed (Newey & West, 1987)."""
    from scipy.fft import irfft, next_fast_len, rfft

    N, p = X.shape
    g = X * e[:, None]
    L_ = lag_window(e)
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
    Hm = gram(X) if H is None else H
    Hi = pinv_sym(Hm)
    return mm(mm(Hi, S), Hi)


def lag_window(e: np.ndarray) -> int:
    """The Newey-West lag window of residuals ``e``: three times the lag where their
    autocorrelation first falls below 0.05, in [10, N/10]."""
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


def condition(H: np.ndarray) -> float:
    """Condition number of the information matrix ``H`` scaled to a unit diagonal."""
    d = np.sqrt(np.clip(np.abs(np.diag(H)), 1e-300, np.inf))
    w = np.linalg.eigvalsh(H / np.outer(d, d))
    return float(w[-1] / w[0]) if w[0] > 0 else math.inf


def determinedness(
    fit: Fit, names: tuple[str, ...], scales: dict[str, float] | None = None
) -> dict[str, str]:
    """name -> reason, for each parameter the fit does not determine: a 95 % half-width
    above :data:`REL_CI_LIMIT` of the estimate (or of ``scales[name]`` when larger: a
    coefficient that is truly near zero is still determined), or a singular information
    matrix."""
    bad = {}
    std = fit.std
    scales = scales or {}
    for i, k in enumerate(names):
        p, s = float(fit.p[i]), float(std[i])
        ref = max(abs(p), scales.get(k, 0.0))
        if not (math.isfinite(p) and math.isfinite(s)):
            bad[k] = "no finite estimate"
        elif fit.cond > 1e12:
            bad[k] = f"singular information matrix (condition {fit.cond:.2g})"
        elif 1.96 * s > REL_CI_LIMIT * ref:
            rel = 1.96 * s / ref if ref != 0 else math.inf
            bad[k] = f"95 % interval +-{rel:.0%} of the estimate {p:.4g}"
    return bad


def fit_percent(y: np.ndarray, yhat: np.ndarray) -> float:
    """``100 (1 - |y - yhat| / |y - mean(y)|)`` (100 = perfect)."""
    den = float(np.linalg.norm(y - np.mean(y)))
    if den == 0.0:
        return math.nan
    return 100.0 * (1.0 - float(np.linalg.norm(y - yhat)) / den)


def resolution(x: np.ndarray) -> float:
    """An encoder's resolution: the smallest non-zero step of its angle (0 for a signal
    that never moves)."""
    d = np.abs(np.diff(np.asarray(x, float)))
    d = d[d > 0]
    return float(np.min(d)) if d.size else 0.0


def quantisation_bias(H: np.ndarray, p: np.ndarray, N: np.ndarray, n_y: np.ndarray) -> np.ndarray:
    """The errors-in-variables bias of least squares ``p`` (information matrix ``H``)
    when the regressors carry the errors ``N`` and the target ``n_y``:
    ``b = H^-1 (N' n_y - N' N p)`` (the expectation of the estimate's error to first
    order; ``N``, ``n_y`` built from a realisation of the errors through the same
    filters as the data)."""
    return pinv_sym(H) @ (N.T @ n_y - (N.T @ N) @ p)
