"""Hand-off formats of a discrete filter: its state-space realisation
(:func:`to_discrete_ss`, balanced, the same matrices on every machine), second-order
sections (:func:`to_sos`) and its coefficients (:func:`coeffs_dict`).

The C++ core runs any discrete filter as the state-space recursion
``x[k+1] = A x[k] + B u[k]``, ``y[k] = C x[k] + D u[k]``; :func:`to_discrete_ss` is the one
realisation of the project: the block specs hand it to the core, the design document
(:mod:`flexjoint.design.document`) carries it to every reader, the C exporter generates
code from it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import scipy.signal as ss

from flexjoint.errors import ParameterError

from . import _poly as P
from . import _smallmat as M

__all__ = ["to_discrete_ss", "to_sos", "coeffs_dict"]


def _proper_discrete(sysd: Any) -> tuple[np.ndarray, np.ndarray]:
    """The coefficients (highest power first, common roots cancelled) of a discrete,
    proper SISO filter ``sysd``; a :class:`ParameterError` naming ``sysd`` otherwise."""
    if not P.timebase(sysd):
        raise ParameterError("sysd", sysd, "a discrete-time system (dt > 0)")
    num, den = P.tf_coeffs(sysd, "sysd")
    if len(num) > len(den):
        raise ParameterError("sysd", sysd, "a proper (causal) discrete filter")
    return P.cancel(num, den)


def coeffs_dict(sys: Any) -> dict[str, list]:
    """Coefficients of a SISO system as ``{"num": [...], "den": [...]}``, ``den[0] = 1``.

    Parameters
    ----------
    sys : control.TransferFunction or control.StateSpace

    Returns
    -------
    dict
        Highest power first (powers of ``s`` or ``z``), plain floats.

    References
    ----------
    The ``{"num", "den"}`` layout of ``flexjoint design dob --json``;
    Lee & Jung eq. (22)-(23) print their filters in this normalisation.

    Examples
    --------
    >>> import control
    >>> coeffs_dict(control.tf([2.0], [2.0, 4.0]))
    {'num': [1.0], 'den': [1.0, 2.0]}
    """
    num, den = P.tf_coeffs(sys, "sys")
    return {"num": [float(x) for x in num / den[0]], "den": [float(x) for x in den / den[0]]}


def to_discrete_ss(sysd: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    r"""Minimal, well-conditioned state-space realisation of a discrete SISO filter.

    .. math::

        x[k+1] = A x[k] + B u[k],\qquad y[k] = C x[k] + D u[k]

    Common pole/zero factors are cancelled first, so the **state dimension
    equals the order of the (reduced) denominator**.  The controllable
    canonical form is then transformed: for a stable filter (all poles with
    ``|z| < 1``) into a balanced realisation (equal, diagonal controllability
    and observability Gramians), otherwise by a diagonal similarity that
    balances the norms of the rows and columns of ``A`` (powers of 2, exact).
    A static gain gives 0-by-0 ``A``.  This is the format the C++ core runs.

    The transformation is computed in Python floats in a fixed order
    (:mod:`flexjoint.design._smallmat`: Gaussian elimination for the Gramians,
    Cholesky, a one-sided Jacobi SVD, the Schur-Cohn test for ``|z| < 1``), not
    with numpy's BLAS or LAPACK, whose kernels OpenBLAS chooses by CPU: the same
    coefficients give the same matrices, bit for bit, on every machine.  Each
    balanced state's sign makes its ``B`` entry non-negative.

    Parameters
    ----------
    sysd : control.TransferFunction or control.StateSpace
        Discrete-time SISO filter (``dt > 0``), proper.

    Returns
    -------
    A, B, C, D : numpy.ndarray
        Shapes ``(n, n)``, ``(n, 1)``, ``(1, n)``, ``(1, 1)``.

    Raises
    ------
    ParameterError
        Continuous-time or improper input.

    References
    ----------
    B. C. Moore, "Principal component analysis in linear systems", IEEE TAC
    26(1), 1981 (balanced realisation); E. E. Osborne / LAPACK ``gebal``
    (diagonal balancing of ``A``); M. R. Hestenes, J. SIAM 6, 1958 (one-sided
    Jacobi SVD); E. I. Jury, *Theory and Application of the z-Transform
    Method*, 1964 (Schur-Cohn stability test).

    Examples
    --------
    >>> import control, numpy as np
    >>> A, B, C, D = to_discrete_ss(control.tf([0.5, 0.1], [1.0, -1.2, 0.36], 0.01))
    >>> A.shape, B.shape, C.shape, D.shape
    ((2, 2), (2, 1), (1, 2), (1, 1))
    >>> bool(np.allclose(np.sort(np.linalg.eigvals(A).real), [0.6, 0.6], atol=1e-6))
    True
    """
    num, den = _proper_discrete(sysd)
    num = num / den[0]
    den = den / den[0]
    n = len(den) - 1
    if n == 0:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[float(num[0])]])
    b = np.concatenate([np.zeros(n + 1 - len(num)), num])
    d0 = b[0]
    c = b[1:] - d0 * den[1:]
    A = np.zeros((n, n))
    A[0, :] = -den[1:]
    A[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    C = c.reshape(1, n)
    D = np.array([[d0]])
    if M.schur_stable([float(x) for x in den], 1.0 - 1e-9):
        try:
            return _balanced(A, B, C, D)
        except (ValueError, ZeroDivisionError):
            pass
    sc = M.balance_diag(M.matrix(A.tolist()))
    Ab = [[float(A[i, j]) * sc[j] / sc[i] for j in range(n)] for i in range(n)]
    return (
        np.array(Ab),
        np.array([[float(B[i, 0]) / sc[i]] for i in range(n)]),
        np.array([[float(C[0, j]) * sc[j] for j in range(n)]]),
        D,
    )


def _balanced(A, B, C, D):
    """Moore's balanced realisation of the stable (A, B, C), computed in Python floats
    (:mod:`flexjoint.design._smallmat`: no BLAS or LAPACK, the same bits on every
    machine); the sign of each state is chosen so that its B entry is >= 0."""
    a, b, c = M.matrix(A), M.matrix(B), M.matrix(C)
    Wc = M.dlyap(a, M.matmul(b, M.transpose(b)))
    Wo = M.dlyap(M.transpose(a), M.matmul(M.transpose(c), c))
    n = len(a)
    Lc = M.cholesky([[0.5 * (Wc[i][j] + Wc[j][i]) for j in range(n)] for i in range(n)])
    Lo = M.cholesky([[0.5 * (Wo[i][j] + Wo[j][i]) for j in range(n)] for i in range(n)])
    U, sv, V = M.svd(M.matmul(M.transpose(Lo), Lc))
    if sv[-1] <= 1e-14 * sv[0]:
        raise ValueError("near non-minimal")
    h = [1.0 / math.sqrt(x) for x in sv]
    T = M.matmul(Lc, [[V[i][j] * h[j] for j in range(n)] for i in range(n)])
    Ti = M.matmul([[U[j][i] * h[i] for j in range(n)] for i in range(n)], M.transpose(Lo))
    Bb = M.matmul(Ti, b)
    for i in range(n):  # a deterministic sign of each state: B_i >= 0
        if Bb[i][0] < 0.0:
            Ti[i] = [-x for x in Ti[i]]
            for row in T:
                row[i] = -row[i]
    Ab = M.matmul(M.matmul(Ti, a), T)
    return np.array(Ab), np.array(M.matmul(Ti, b)), np.array(M.matmul(c, T)), D


def to_sos(sysd: Any) -> np.ndarray:
    """Second-order sections of a discrete SISO filter (scipy ``sos`` layout).

    Each row is ``[b0, b1, b2, 1, a1, a2]`` in powers of ``z^{-1}``; the
    cascade of the rows equals the filter.  Pairing and ordering follow
    :func:`scipy.signal.zpk2sos` (poles closest to the unit circle last).

    Parameters
    ----------
    sysd : control.TransferFunction
        Discrete-time, proper filter.

    Returns
    -------
    numpy.ndarray
        Shape ``(n_sections, 6)``.

    References
    ----------
    SciPy :func:`scipy.signal.zpk2sos`; L. B. Jackson, *Digital Filters and
    Signal Processing*, ch. 11 (cascade form and pairing).

    Examples
    --------
    >>> import control
    >>> sos = to_sos(control.tf([1.0, 0.5], [1.0, -1.5, 0.56], 0.01))
    >>> sos.shape
    (1, 6)
    """
    num, den = _proper_discrete(sysd)
    z = np.roots(num) if len(num) > 1 else np.array([])
    p = np.roots(den) if len(den) > 1 else np.array([])
    sos = ss.zpk2sos(z, p, float(num[0] / den[0]))
    # zpk2sos evens out the zero and pole counts with zeros at z = 0, which would drop the
    # delay of a strictly proper filter (0.1/(z - 0.9) would become 0.1 z/(z - 0.9)): put
    # the relative degree back as z^-1 factors, into sections with room, else new ones.
    delay = len(den) - len(num)
    for row in sos:
        while delay > 0 and row[2] == 0.0:
            row[:3] = (0.0, row[0], row[1])
            delay -= 1
    while delay > 0:
        step = min(delay, 2)
        sos = np.vstack(
            [sos, [0.0, 1.0, 0.0, 1.0, 0.0, 0.0] if step == 1 else [0.0, 0.0, 1.0, 1.0, 0.0, 0.0]]
        )
        delay -= step
    return sos
