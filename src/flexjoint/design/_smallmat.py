"""Small dense matrices in plain Python floats: the same result on every machine (private).

The realisation of a discrete filter (:func:`flexjoint.design.realization.to_discrete_ss`) is a
handful of operations on matrices of the filter's order (at most about ten).  Done with
numpy's ``@`` and LAPACK, the result depends on the BLAS kernels OpenBLAS picks for the
CPU at run time (another summation order, fused multiply-adds), so the matrices a design
prints, and everything simulated with them, differ in the last digits from one machine
to another.  Here every operation is Python float arithmetic (IEEE double, each
operation rounded once) in a fixed order, and the only function of the C library is the
correctly rounded ``math.sqrt``: the same input gives the same bits on any machine.

Matrices are lists of rows (lists of floats).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__: list[str] = []

Mat = list[list[float]]


def matrix(a: Sequence[Sequence[float]]) -> Mat:
    return [[float(x) for x in row] for row in a]


def transpose(a: Mat) -> Mat:
    return [list(col) for col in zip(*a)] if a else []


def matmul(a: Mat, b: Mat) -> Mat:
    """``a b``, each entry summed over k = 0, 1, ... in that order."""
    bt = transpose(b)
    out = []
    for row in a:
        out_row = []
        for col in bt:
            s = 0.0
            for x, y in zip(row, col):
                s += x * y
            out_row.append(s)
        out.append(out_row)
    return out


def solve(m: Mat, rhs: list[float]) -> list[float]:
    """``m x = rhs`` by Gaussian elimination with partial pivoting (the first largest
    pivot); raises :class:`ZeroDivisionError` for a singular ``m``."""
    n = len(m)
    a = [list(row) + [rhs[i]] for i, row in enumerate(m)]
    for k in range(n):
        p = max(range(k, n), key=lambda i: abs(a[i][k]))
        if a[p][k] == 0.0:
            raise ZeroDivisionError("singular matrix")
        a[k], a[p] = a[p], a[k]
        piv = a[k]
        for i in range(k + 1, n):
            f = a[i][k] / piv[k]
            if f != 0.0:
                row = a[i]
                for j in range(k, n + 1):
                    row[j] -= f * piv[j]
    x = [0.0] * n
    for i in range(n - 1, -1, -1):
        s = a[i][n]
        for j in range(i + 1, n):
            s -= a[i][j] * x[j]
        x[i] = s / a[i][i]
    return x


def dlyap(a: Mat, q: Mat) -> Mat:
    """``X`` with ``X = a X a^T + q`` (the discrete Lyapunov equation), solved as the
    linear system ``(I - a (x) a) vec(X) = vec(q)`` of its n^2 unknowns."""
    n = len(a)
    big = []
    for i in range(n):
        for j in range(n):
            row = []
            for k in range(n):
                for l in range(n):
                    row.append((1.0 if (i == k and j == l) else 0.0) - a[i][k] * a[j][l])
            big.append(row)
    x = solve(big, [q[i][j] for i in range(n) for j in range(n)])
    return [x[i * n : (i + 1) * n] for i in range(n)]


def cholesky(s: Mat) -> Mat:
    """Lower-triangular ``L`` with ``L L^T = s`` for a symmetric positive definite ``s``
    (of which the lower triangle is read); raises :class:`ValueError` otherwise."""
    n = len(s)
    low = [[0.0] * n for _ in range(n)]
    for j in range(n):
        d = s[j][j]
        for k in range(j):
            d -= low[j][k] * low[j][k]
        if not d > 0.0:
            raise ValueError("not positive definite")
        low[j][j] = math.sqrt(d)
        for i in range(j + 1, n):
            v = s[i][j]
            for k in range(j):
                v -= low[i][k] * low[j][k]
            low[i][j] = v / low[j][j]
    return low


def svd(m: Mat, sweeps: int = 80) -> tuple[Mat, list[float], Mat]:
    """``(U, s, V)`` with ``m = U diag(s) V^T`` for a square ``m``, ``s`` descending:
    one-sided Jacobi (Hestenes), the columns rotated in the cyclic order until they are
    orthogonal to working precision.  Each pair of columns of ``U`` and ``V`` is fixed up
    to a common sign; the caller chooses it."""
    n = len(m)
    w = transpose(m)  # w[j] = column j of m
    v = [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]  # v[j]: column j
    eps = 2.220446049250313e-16
    for _ in range(sweeps):
        rotated = False
        for p in range(n - 1):
            for q in range(p + 1, n):
                wp, wq = w[p], w[q]
                alpha = beta = gamma = 0.0
                for x, y in zip(wp, wq):
                    alpha += x * x
                    beta += y * y
                    gamma += x * y
                if gamma == 0.0 or abs(gamma) <= eps * math.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                sn = c * t
                w[p] = [c * x - sn * y for x, y in zip(wp, wq)]
                w[q] = [sn * x + c * y for x, y in zip(wp, wq)]
                vp, vq = v[p], v[q]
                v[p] = [c * x - sn * y for x, y in zip(vp, vq)]
                v[q] = [sn * x + c * y for x, y in zip(vp, vq)]
        if not rotated:
            break
    else:
        raise ValueError("Jacobi SVD did not converge")
    norms = [math.sqrt(sum_sq(col)) for col in w]
    order = sorted(range(n), key=lambda j: -norms[j])
    s = [norms[j] for j in order]
    if s and not s[-1] > 0.0:
        raise ValueError("singular matrix")
    u_cols = [[x / norms[j] for x in w[j]] for j in order]
    v_cols = [v[j] for j in order]
    return transpose(u_cols), s, transpose(v_cols)


def sum_sq(x: Sequence[float]) -> float:
    s = 0.0
    for e in x:
        s += e * e
    return s


def schur_stable(den: Sequence[float], radius: float) -> bool:
    """Whether every root of ``den`` (highest power first) lies inside the circle
    ``|z| < radius``: the Schur-Cohn test (the reflection coefficients of the
    step-down recursion all below 1 in magnitude) on ``den(radius w)``."""
    n = len(den) - 1
    a = [float(den[i]) * radius ** (n - i) for i in range(n + 1)]
    while len(a) > 1:
        if a[0] == 0.0:
            return False
        k = a[-1] / a[0]
        if not abs(k) < 1.0:
            return False
        m = len(a) - 1
        a = [(a[i] - k * a[m - i]) / (1.0 - k * k) for i in range(m)]
    return True


def balance_diag(a: Mat) -> list[float]:
    """The diagonal scaling ``d`` (powers of 2) that makes the 2-norms of the rows and
    columns of ``diag(d)^-1 a diag(d)`` nearly equal: LAPACK ``dgebal``'s iteration
    (job 'S', no permutation), in Python floats.  Powers of 2 scale exactly."""
    n = len(a)
    a = [list(r) for r in a]
    d = [1.0] * n
    radix, factor = 2.0, 0.95
    sfmin1 = 2.2250738585072014e-308 / 2.220446049250313e-16  # dlamch('S') / dlamch('P')
    sfmax1 = 1.0 / sfmin1
    sfmin2 = sfmin1 * radix
    sfmax2 = 1.0 / sfmin2
    for _ in range(1000):
        noconv = False
        for i in range(n):
            c = math.sqrt(sum_sq([a[k][i] for k in range(n)]))
            r = math.sqrt(sum_sq(a[i]))
            ca = max(abs(a[k][i]) for k in range(n))
            ra = max(abs(x) for x in a[i])
            if c == 0.0 or r == 0.0:
                continue
            g = r / radix
            f = 1.0
            s = c + r
            while c < g and max(f, c, ca) < sfmax2 and min(r, g, ra) > sfmin2:
                f *= radix
                c *= radix
                ca *= radix
                r /= radix
                g /= radix
                ra /= radix
            g = c / radix
            while g >= r and max(r, ra) < sfmax2 and min(f, c, g, ca) > sfmin2:
                f /= radix
                c /= radix
                g /= radix
                ca /= radix
                r *= radix
                ra *= radix
            if c + r >= factor * s:
                continue
            if f < 1.0 and d[i] < 1.0 and f * d[i] <= sfmin1:
                continue
            if f > 1.0 and d[i] > 1.0 and d[i] >= sfmax1 / f:
                continue
            d[i] *= f
            noconv = True
            a[i] = [x / f for x in a[i]]
            for k in range(n):
                a[k][i] *= f
        if not noconv:
            break
    return d
