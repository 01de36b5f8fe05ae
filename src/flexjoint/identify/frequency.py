"""Non-parametric frequency response with coherence (Welch averaging).

H1 estimator ``G = S_xy / S_xx`` (cross- and auto-spectra by :func:`scipy.signal.csd`
and :func:`scipy.signal.welch`, Hann windows, 50 % overlap) and the coherence
``gamma^2 = |S_xy|^2 / (S_xx S_yy)``.  In closed loop the input ``x`` is correlated
with the measurement noise and H1 is biased towards ``-1/C``; when the excitation
``r`` added to the command is known, the closed-loop estimator
``G = S_ry / S_rx`` is unbiased (noise uncorrelated with ``r``), and the coherence is
that of ``r`` with the output.

Examples
--------
>>> import numpy as np
>>> rng = np.random.default_rng(0)
>>> x = rng.standard_normal(20000)
>>> y = 2.0 * x + 0.01 * rng.standard_normal(20000)
>>> fr = frequency_response(x, y, Ts=1e-3, nperseg=1000)
>>> round(float(np.median(abs(fr.G))), 3), bool(np.median(fr.coherence) > 0.99)
(2.0, True)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexjoint.errors import ParameterError

__all__ = [
    "FrequencyResponse",
    "frequency_response",
    "periodic_response",
    "find_period",
    "variance_of_G",
]


@dataclass(frozen=True)
class FrequencyResponse:
    """A measured frequency response.

    Attributes
    ----------
    f : frequencies [Hz] (0 excluded)
    G : complex response at ``f`` (output unit per input unit)
    coherence : ``gamma^2`` in [0, 1]
    n_avg : number of averaged segments (periods for a periodic excitation)
    Ts : sample period [s]
    estimator : ``"H1"``, ``"closed-loop"`` or ``"periodic"``
    var : variance of each complex estimate (None: from the coherence,
        :func:`variance_of_G`)
    """

    f: np.ndarray
    G: np.ndarray
    coherence: np.ndarray
    n_avg: int
    Ts: float
    estimator: str
    var: np.ndarray | None = None

    @property
    def omega(self) -> np.ndarray:
        return 2.0 * np.pi * self.f

    def band(self, f_min: float, f_max: float) -> FrequencyResponse:
        k = (self.f >= f_min) & (self.f <= f_max)
        var = None if self.var is None else self.var[k]
        return FrequencyResponse(
            self.f[k], self.G[k], self.coherence[k], self.n_avg, self.Ts, self.estimator, var
        )

    def excited(self, threshold: float = 0.6) -> np.ndarray:
        """Mask of the frequencies whose coherence reaches ``threshold``."""
        return self.coherence >= threshold


def variance_of_G(fr: FrequencyResponse) -> np.ndarray:
    """Variance of each complex estimate, ``|G|^2 (1 - gamma^2) / (gamma^2 n_eff)``
    (Bendat & Piersol, random error of the H1 estimate; Welch with 50 % overlap
    counts as ``n_eff = n_avg / 1.9`` independent averages); the periodic estimate's
    own variance when it has one."""
    if fr.var is not None:
        return fr.var
    g2 = np.clip(fr.coherence, 1e-6, 1.0 - 1e-9)
    n_eff = max(fr.n_avg / 1.9, 1.0)
    return np.abs(fr.G) ** 2 * (1.0 - g2) / (g2 * n_eff)


def frequency_response(
    x: np.ndarray,
    y: np.ndarray,
    Ts: float,
    nperseg: int | None = None,
    r: np.ndarray | None = None,
) -> FrequencyResponse:
    """Estimate the response from ``x`` to ``y`` (sampled every ``Ts`` seconds).

    Parameters
    ----------
    x, y : input and output samples (same length)
    Ts : sample period [s]
    nperseg : Welch segment length (default: the record split into about 16 segments,
        a power of two between 256 and 2**16)
    r : the excitation, if the data are closed loop: then ``G = S_ry / S_rx``
    """
    from scipy.signal import csd, welch

    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.shape != y.shape or x.ndim != 1:
        raise ParameterError("y", y.shape, f"the shape of x {x.shape}")
    n = x.size
    if nperseg is None:
        nperseg = int(2 ** np.clip(np.floor(np.log2(max(n / 8.5, 2))), 8, 16))
    nperseg = int(min(nperseg, n))
    if nperseg < 16:
        raise ParameterError("samples", n, "at least 16 samples for a frequency response")
    fs = 1.0 / Ts
    kw = dict(fs=fs, nperseg=nperseg, noverlap=nperseg // 2, window="hann", detrend=_detrend)
    n_avg = max(1, (n - nperseg) // (nperseg - nperseg // 2) + 1)
    if r is None:
        f, sxx = welch(x, **kw)
        _, syy = welch(y, **kw)
        _, sxy = csd(x, y, **kw)
        G = sxy / np.where(sxx > 0, sxx, np.inf)
        coh = np.abs(sxy) ** 2 / np.where(sxx * syy > 0, sxx * syy, np.inf)
        est = "H1"
    else:
        r = np.asarray(r, dtype=float)
        f, srr = welch(r, **kw)
        _, syy = welch(y, **kw)
        _, sxx = welch(x, **kw)
        _, sry = csd(r, y, **kw)
        _, srx = csd(r, x, **kw)
        G = sry / np.where(np.abs(srx) > 0, srx, np.inf)
        coh_y = np.abs(sry) ** 2 / np.where(srr * syy > 0, srr * syy, np.inf)
        coh_x = np.abs(srx) ** 2 / np.where(srr * sxx > 0, srr * sxx, np.inf)
        coh = np.minimum(coh_y, coh_x)
        est = "closed-loop"
    k = f > 0
    return FrequencyResponse(f[k], G[k], np.clip(coh[k], 0.0, 1.0), int(n_avg), Ts, est)


def _detrend(x: np.ndarray) -> np.ndarray:
    """Remove the least-squares line along the last axis (closed form, vectorised)."""
    n = x.shape[-1]
    t = np.arange(n) - 0.5 * (n - 1)
    mean = x.mean(axis=-1, keepdims=True)
    slope = np.einsum("...i,i->...", x, t)[..., None] / float(np.einsum("i,i", t, t))
    return x - mean - slope * t


def find_period(r: np.ndarray, min_period: int = 256) -> int | None:
    """The period (in samples) of a periodic excitation ``r`` repeated at least twice,
    or None: the lag of the autocorrelation's largest peak past ``min_period`` at which
    ``r`` repeats to 1e-6 of its peak."""
    from scipy.fft import irfft, next_fast_len, rfft

    r = np.asarray(r, dtype=float)
    n = r.size
    if n < 2 * min_period or not np.any(r):
        return None
    x = r - r.mean()
    nfft = next_fast_len(2 * n, real=True)
    X = rfft(x, n=nfft)
    acf = irfft(X * np.conj(X), n=nfft)[: n // 2 + 1]
    acf /= np.arange(n, n - acf.size, -1)  # unbiased: overlap shrinks with the lag
    if acf.size <= min_period:
        return None
    P = int(np.argmax(acf[min_period:]) + min_period)
    tol = 1e-6 * float(np.max(np.abs(r)))
    if np.max(np.abs(r[P:] - r[:-P])) <= tol:
        return P
    return None


def periodic_response(
    x: np.ndarray, y: np.ndarray, r: np.ndarray, Ts: float, period: int, skip: int | None = None
) -> FrequencyResponse | None:
    """Frequency response at the lines of a periodic excitation ``r`` (period
    ``period`` samples): the DFT of each whole period (no window, hence no leakage),
    the first ``skip`` periods dropped (transient; default one if three or more periods
    remain, else none), ``G = Y / X`` averaged over the
    periods; its variance from the spread between periods (smoothed over neighbouring
    lines).  None with fewer than two periods left."""
    if skip is None:
        skip = 1 if x.size // period >= 3 else 0
    n_per = x.size // period - skip
    if n_per < 2:
        return None
    sl = slice(skip * period, (skip + n_per) * period)
    X = np.fft.rfft(np.asarray(x, float)[sl].reshape(n_per, period), axis=1)
    Y = np.fft.rfft(np.asarray(y, float)[sl].reshape(n_per, period), axis=1)
    R = np.fft.rfft(np.asarray(r, float)[sl].reshape(n_per, period), axis=1)
    f = np.fft.rfftfreq(period, Ts)
    pr = np.mean(np.abs(R) ** 2, axis=0)
    lines = np.flatnonzero((pr > 1e-8 * pr.max()) & (f > 0))
    if lines.size == 0:
        return None
    Xm, Ym = X[:, lines].mean(axis=0), Y[:, lines].mean(axis=0)
    G = Ym / Xm
    # per-period residuals of the linear relation Y = G X give the noise level
    E = Y[:, lines] - G * X[:, lines]
    var_e = np.sum(np.abs(E) ** 2, axis=0) / max(n_per - 1, 1)
    k = min(9, lines.size)
    var_e = np.convolve(var_e, np.ones(k) / k, mode="same")
    var = var_e / (n_per * np.abs(Xm) ** 2)
    sig = np.abs(Ym) ** 2
    coh = np.clip(sig / (sig + var_e / n_per + 1e-300), 0.0, 1.0)
    return FrequencyResponse(f[lines], G, coh, n_per, Ts, "periodic", var)
