"""Small linear-algebra kernels of the estimators (internal).

The fits handle long vectors (one value a sample) against a handful of parameters.
Multi-threaded BLAS is slow on such shapes on a loaded machine (a dot product of 60 000
values or a 5x5 product can take milliseconds while threads wait for cores), so these
kernels use :func:`numpy.einsum` (no BLAS threads) for products, normal equations with
scaled columns for least squares, a Taylor scaling-and-squaring matrix exponential for
the few-state discretisations, and a small Levenberg-Marquardt loop.

Examples
--------
>>> import numpy as np
>>> b, a = c2d([1.0], [1.0, 1.0], 0.1, "zoh")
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
    "expm",
    "c2d",
    "c2d_ss",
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


def expm(M: np.ndarray) -> np.ndarray:
    """Matrix exponential of a small matrix (Taylor series after scaling to a norm below
    1/2, then squaring)."""
    norm = float(np.max(np.sum(np.abs(M), axis=0))) if M.size else 0.0
    s = max(0, int(math.ceil(math.log2(norm / 0.5)))) if norm > 0.5 else 0
    A = M / (2.0**s)
    n = M.shape[0]
    E = np.eye(n)
    term = np.eye(n)
    for k in range(1, 20):
        term = mm(term, A) / k
        E = E + term
        if float(np.max(np.abs(term))) < 1e-18 * float(np.max(np.abs(E))):
            break
    for _ in range(s):
        E = mm(E, E)
    return E


def _companion(num, den) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    den = np.trim_zeros(np.asarray(den, dtype=float), "f")
    num = np.asarray(num, dtype=float)
    n = den.size - 1
    if num.size > den.size:
        raise ValueError("improper transfer function")
    num = np.r_[np.zeros(den.size - num.size), num] / den[0]
    den = den / den[0]
    D = float(num[0])
    c = num[1:] - D * den[1:]
    A = np.zeros((n, n))
    if n:
        A[0, :] = -den[1:]
        A[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    if n:
        B[0, 0] = 1.0
    return A, B, c.reshape(1, n), D


def c2d_ss(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, D: float, Ts: float, method: str
) -> tuple[np.ndarray, np.ndarray]:
    """``(b, a)`` in powers of ``z^-1`` of a SISO state-space model discretised with
    ``"zoh"`` (input held) or ``"foh"`` (input linear between samples)."""
    n = A.shape[0]
    if n == 0:
        return np.array([D]), np.array([1.0])
    if method == "zoh":
        M = np.zeros((n + 1, n + 1))
        M[:n, :n] = A * Ts
        M[:n, n:] = B * Ts
        E = expm(M)
        Phi, G = E[:n, :n], E[:n, n:]
        D0 = D
    elif method == "foh":
        M = np.zeros((n + 2, n + 2))
        M[:n, :n] = A * Ts
        M[:n, n : n + 1] = B * Ts
        M[n, n + 1] = 1.0
        E = expm(M)
        Phi, Ga, Gb = E[:n, :n], E[:n, n : n + 1], E[:n, n + 1 :]
        D0 = D + float(mm(C, Gb)[0, 0])
        G = mm(Phi, Gb) + Ga - Gb
    else:
        raise ValueError(f"method {method!r}")
    a = np.real(np.poly(Phi))
    # Markov parameters h[0] = D0, h[k] = C Phi^(k-1) G; b = (a * h) truncated
    h = np.empty(n + 1)
    h[0] = D0
    v = G
    for k in range(1, n + 1):
        h[k] = float(mm(C, v)[0, 0])
        v = mm(Phi, v)
    b = np.array([sum(a[i] * h[k - i] for i in range(k + 1)) for k in range(n + 1)])
    return b, a


def c2d(num, den, Ts: float, method: str = "zoh") -> tuple[np.ndarray, np.ndarray]:
    """``(b, a)`` of ``num/den`` (highest power of ``s`` first) discretised by ``method``."""
    A, B, C, D = _companion(num, den)
    return c2d_ss(A, B, C, D, Ts, method)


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
