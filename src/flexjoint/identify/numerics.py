"""Numerical kernels of the estimators: products, least squares, Levenberg-Marquardt,
and the discretisation of a model as ``(b, a)`` arrays.

The fits handle long vectors (one value a sample) against a handful of parameters.
Multi-threaded BLAS is slow on such shapes on a loaded machine (a dot product of 60 000
values or a 5x5 product can take milliseconds while threads wait for cores), so these
kernels use :func:`numpy.einsum` (no BLAS threads) for products, normal equations with
scaled columns for least squares, and a small Levenberg-Marquardt loop.

The discretisation is not done here: :func:`discrete_tf` hands the continuous model to
the design layer's :func:`flexjoint.design.dob.discretize` (the one owner of ``c2d``) and
returns its result as arrays in powers of ``z^-1`` for :func:`scipy.signal.lfilter`.

Examples
--------
>>> import numpy as np
>>> b, a = discrete_tf([1.0], [1.0, 1.0], 0.1, "zoh")
>>> [round(float(x), 6) for x in b], [round(float(x), 6) for x in a]
([0.0, 0.095163], [1.0, -0.904837])
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

__all__ = [
    "gram",
    "xty",
    "mm",
    "discrete_tf",
    "lstsq",
    "orthonormal",
    "levmar",
    "pinv_sym",
]


def gram(X: np.ndarray) -> np.ndarray:
    """``X' X``."""
    return np.einsum("ki,kj->ij", X, X)


def xty(X: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``X' y``."""
    return np.einsum("ki,k->i", X, y)


def mm(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Product of small matrices."""
    return np.einsum("ij,jk->ik", A, B)


def discrete_tf(num, den, Ts: float, method: str = "zoh") -> tuple[np.ndarray, np.ndarray]:
    """``(b, a)`` in powers of ``z^-1`` (``b`` padded to the length of ``a``) of
    ``num/den`` (highest power of ``s`` first) discretised by
    :func:`flexjoint.design.dob.discretize` with ``method`` (``"zoh"``: input held,
    ``"foh"``: input linear between samples)."""
    import warnings

    import control
    from scipy.signal import BadCoefficients

    from flexjoint.design.discretization import discretize

    num = np.atleast_1d(np.asarray(num, float))
    # leading coefficients that are round-off of a cancellation (ss2tf of a strictly
    # proper filter gives ~1e-17 there) are zeros, not a badly conditioned numerator
    lead = np.flatnonzero(np.abs(num) > 1e-13 * float(np.max(np.abs(num), initial=0.0)))
    num = num[lead[0] :] if lead.size else num[-1:]
    with warnings.catch_warnings():
        # a trial model of a search (Levenberg-Marquardt) may be extreme: scipy's
        # "badly conditioned" note is about that trial, judged by the fit's cost anyway
        warnings.simplefilter("ignore", BadCoefficients)
        sysd = discretize(control.tf(num, np.asarray(den, float)), Ts, method)
    b = np.asarray(sysd.num[0][0], dtype=float)
    a = np.asarray(sysd.den[0][0], dtype=float)
    return np.r_[np.zeros(a.size - b.size), b], a


def lstsq(X: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least squares by normal equations with unit-scaled columns; returns
    ``(p, H)`` with ``H = X' X``."""
    H = gram(X)
    d = np.sqrt(np.clip(np.diag(H), 1e-300, np.inf))
    Hs = H / np.outer(d, d)
    g = xty(X, y) / d
    w, V = np.linalg.eigh(Hs)
    keep = w > 1e-14 * w.max()
    Vk = V[:, keep]
    ps = np.einsum("ij,j->i", Vk, np.einsum("ji,j->i", Vk, g) / w[keep])
    return ps / d, H


def orthonormal(B: np.ndarray) -> np.ndarray:
    """An orthonormal basis of the columns of ``B`` (modified Gram-Schmidt, twice;
    columns that vanish are dropped)."""
    cols: list[np.ndarray] = []
    for j in range(B.shape[1]):
        v = B[:, j].astype(float).copy()
        nv0 = math.sqrt(float(np.einsum("i,i", v, v)))
        if nv0 == 0.0:
            continue
        for _ in range(2):
            for q in cols:
                v -= float(np.einsum("i,i", q, v)) * q
        nv = math.sqrt(float(np.einsum("i,i", v, v)))
        if nv > 1e-10 * nv0:
            cols.append(v / nv)
    return np.column_stack(cols) if cols else np.zeros((B.shape[0], 0))


def levmar(
    fun: Callable[[np.ndarray], np.ndarray],
    x0: np.ndarray,
    max_iter: int = 40,
    rel_step: float = 1e-6,
    tol: float = 1e-10,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Levenberg-Marquardt with a forward-difference Jacobian.

    Returns ``(x, residual, jacobian, evaluations)``.
    """
    x = np.asarray(x0, dtype=float).copy()
    r = fun(x)
    cost = float(np.einsum("i,i", r, r))
    mu = 1e-3
    nfev = 1
    J = np.zeros((r.size, x.size))
    for _ in range(max_iter):
        for i in range(x.size):
            hstep = rel_step * max(abs(x[i]), 1e-8)
            xp = x.copy()
            xp[i] += hstep
            J[:, i] = (fun(xp) - r) / hstep
        nfev += x.size
        H = gram(J)
        g = xty(J, r)
        improved = False
        for _ in range(12):
            A = H + mu * np.diag(np.diag(H) + 1e-300)
            try:
                dx = -np.linalg.solve(A, g)
            except np.linalg.LinAlgError:
                mu *= 10
                continue
            xn = x + dx
            rn = fun(xn)
            nfev += 1
            cn = float(np.einsum("i,i", rn, rn))
            if np.isfinite(cn) and cn < cost:
                small = (
                    cost - cn <= tol * cost
                    and float(np.max(np.abs(dx) / (np.abs(x) + 1e-12))) < 1e-8
                )
                x, r, cost = xn, rn, cn
                mu = max(mu / 3.0, 1e-12)
                improved = True
                if small:
                    return x, r, _jac(fun, x, r, rel_step), nfev + x.size
                break
            mu *= 8.0
        if not improved:
            break
    return x, r, _jac(fun, x, r, rel_step), nfev + x.size


def _jac(fun, x, r, rel_step):
    J = np.zeros((r.size, x.size))
    for i in range(x.size):
        hstep = rel_step * max(abs(x[i]), 1e-8)
        xp = x.copy()
        xp[i] += hstep
        J[:, i] = (fun(xp) - r) / hstep
    return J


def pinv_sym(H: np.ndarray) -> np.ndarray:
    """Pseudo-inverse of a symmetric positive semi-definite matrix (scaled to a unit
    diagonal first)."""
    d = np.sqrt(np.clip(np.abs(np.diag(H)), 1e-300, np.inf))
    Hs = H / np.outer(d, d)
    w, V = np.linalg.eigh(Hs)
    keep = w > 1e-13 * max(float(w.max()), 1e-300)
    Vk = V[:, keep]
    inv = np.einsum("ik,k,jk->ij", Vk, 1.0 / w[keep], Vk)
    return inv / np.outer(d, d)
