"""Polynomial and transfer-function helpers shared by the design modules (private).

Everything here works on plain coefficient arrays, highest power first, so the
public modules can do the algebra quickly and wrap the result in a
:class:`control.TransferFunction` only at the end.  The block specs of
:mod:`flexjoint.sim.controllers.dob` use the same helpers (``tf_parts``,
``tf_repr``) rather than their own copies.
"""

from __future__ import annotations

import math
from typing import Any

import control
import numpy as np

from flexjoint.errors import ParameterError

__all__: list[str] = []

Coeffs = tuple[np.ndarray, np.ndarray]


def trim(p: Any) -> np.ndarray:
    """Drop leading (numerically) zero coefficients; keep at least one entry."""
    a = np.atleast_1d(np.asarray(p, dtype=float)).ravel()
    if a.size == 0:
        return np.zeros(1)
    scale = np.max(np.abs(a)) if a.size else 0.0
    if scale == 0.0:
        return np.zeros(1)
    nz = np.nonzero(np.abs(a) > 1e-14 * scale)[0]
    if nz.size == 0:  # a non-finite scale (nan/inf): left to the caller
        return a.copy()
    return a[nz[0] :].copy()


def tf_repr(sys: Any) -> Any:
    """A one-line description of a python-control system for error messages.

    ``tf(num=[...], den=[...])`` (``, dt=...`` for a discrete system), or ``sys``
    itself when it is not a SISO transfer function.
    """
    try:
        num = np.round(np.asarray(sys.num[0][0], float), 9).tolist()
        den = np.round(np.asarray(sys.den[0][0], float), 9).tolist()
    except Exception:  # not a SISO TF: leave it to ParameterError's repr
        return sys
    dt = getattr(sys, "dt", 0)
    return f"tf(num={num}, den={den}" + (f", dt={dt})" if dt else ")")


def tf_parts(sys: Any, name: str = "sys") -> tuple[np.ndarray, np.ndarray, Any]:
    """Return ``(num, den, dt)`` of a SISO python-control system (TF or SS).

    ``num`` and ``den`` are trimmed (:func:`trim`), finite, ``den`` not zero.
    ``dt`` is 0.0 for a continuous system, the sampling period, or ``True`` for
    a discrete system whose period is unspecified (python-control's ``dt=True``).
    """
    if isinstance(sys, control.StateSpace):
        sys = control.ss2tf(sys)
    if not isinstance(sys, control.TransferFunction):
        raise ParameterError(name, sys, "a control.TransferFunction or control.StateSpace")
    if sys.ninputs != 1 or sys.noutputs != 1:
        raise ParameterError(name, f"{sys.noutputs}x{sys.ninputs} system", "a SISO system")
    num = trim(sys.num[0][0])
    den = trim(sys.den[0][0])
    if not np.all(np.isfinite(num)) or not np.all(np.isfinite(den)) or not np.any(den):
        raise ParameterError(name, tf_repr(sys), "finite coefficients and a non-zero denominator")
    dt = sys.dt
    if dt is True:
        return num, den, True
    return num, den, 0.0 if dt in (None, 0, False) else float(dt)


def tf_coeffs(sys: Any, name: str = "sys") -> Coeffs:
    """Return ``(num, den)`` of a SISO python-control system (TF or SS); see :func:`tf_parts`."""
    num, den, _ = tf_parts(sys, name)
    return num, den


def timebase(sys: Any) -> float:
    """Sampling period of ``sys`` (0.0 for continuous time)."""
    dt = getattr(sys, "dt", 0)
    if dt is None or dt is True:
        return 0.0
    return float(dt)


def make_tf(num: Any, den: Any, dt: float = 0.0) -> control.TransferFunction:
    """Build a normalised TF (den[0] = 1, leading zeros removed)."""
    num = trim(num)
    den = trim(den)
    lead = den[0]
    num = num / lead
    den = den / lead
    if dt:
        return control.TransferFunction(num, den, dt)
    return control.TransferFunction(num, den)


def rel_degree(num: np.ndarray, den: np.ndarray) -> int:
    """Relative degree deg(den) - deg(num) (negative when improper)."""
    return (len(trim(den)) - 1) - (len(trim(num)) - 1) if np.any(num) else 10**6


def evaluate(num: np.ndarray, den: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Evaluate num(x)/den(x) at complex points ``x``."""
    return np.polyval(num, x) / np.polyval(den, x)


def freq_points(omega: np.ndarray, dt: float) -> np.ndarray:
    """Map angular frequencies [rad/s] to s = jω (dt = 0) or z = e^{jωdt}."""
    jw = 1j * np.asarray(omega, dtype=float)
    return np.exp(jw * dt) if dt else jw


def dc_value(num: np.ndarray, den: np.ndarray, dt: float = 0.0) -> float:
    """Value at s = 0 (or z = 1); ``inf`` if there is a pole there."""
    x = 1.0 if dt else 0.0
    d = np.polyval(den, x)
    n = np.polyval(num, x)
    scale = max(np.max(np.abs(den)), 1e-300)
    if abs(d) <= 1e-12 * scale:
        return math.inf if abs(n) > 0 else math.nan
    return float(n / d)


def cancel(num: np.ndarray, den: np.ndarray, rtol: float = 1e-6) -> Coeffs:
    """Cancel common roots of ``num`` and ``den`` (pole-zero cancellation).

    Common roots at 0 (trailing zero coefficients of both) are removed exactly;
    the others are found with :func:`numpy.roots` (LAPACK) and the reduced
    polynomials rebuilt from the roots left, so a cancellation other than at 0
    is exact only to rounding (and its last digits depend on the machine).

    Two roots are considered equal when ``|z - p| <= rtol * max(1, |p|)``.  The
    gain is preserved through the leading coefficients, and the result is
    checked against the input at a few complex points: if the two disagree
    (a false cancellation), the input is returned unchanged.
    """
    num = trim(num)
    den = trim(den)
    while len(num) > 1 and len(den) > 1 and num[-1] == 0.0 and den[-1] == 0.0:
        num, den = num[:-1], den[:-1]  # a common factor z (or s): exact
    if len(num) == 1 or len(den) == 1 or not np.any(num):
        return num, den
    zeros = list(np.roots(num))
    poles = list(np.roots(den))
    keep_z = []
    for z in zeros:
        best = None
        for i, p in enumerate(poles):
            if abs(z - p) <= rtol * max(1.0, abs(p)):
                if best is None or abs(z - p) < abs(z - poles[best]):
                    best = i
        if best is None:
            keep_z.append(z)
        else:
            poles.pop(best)
    if len(keep_z) == len(zeros):
        return num, den
    new_num = num[0] * poly_of_roots(keep_z) if keep_z else np.array([num[0]])
    new_den = den[0] * poly_of_roots(poles) if poles else np.array([den[0]])
    new_num, new_den = trim(new_num), trim(new_den)
    scale = max([1.0] + [abs(r) for r in zeros + list(np.roots(den))])
    pts = scale * np.array([0.37 + 1.3j, -0.71 + 2.9j, 1.9 - 0.45j])
    a = evaluate(num, den, pts)
    b = evaluate(new_num, new_den, pts)
    if not np.allclose(a, b, rtol=1e-6, atol=1e-12 * np.max(np.abs(a))):
        return num, den
    return new_num, new_den


def polyadd(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return trim(np.polyadd(a, b))


def polysub_clean(a: np.ndarray, b: np.ndarray, rtol: float = 1e-9) -> np.ndarray:
    """``a - b`` with coefficients lost in cancellation set to exactly 0.

    A coefficient is zeroed when ``|a_i - b_i| <= rtol * max(|a_i|, |b_i|)``:
    e.g. ``den - num`` of a Q-filter whose low-order coefficients agree up to
    round-off (``Q(0) = 1``), so that ``1 - Q`` keeps its exact zeros at 0.
    """
    n = max(len(a), len(b))
    aa = np.concatenate([np.zeros(n - len(a)), a])
    bb = np.concatenate([np.zeros(n - len(b)), b])
    d = aa - bb
    d[np.abs(d) <= rtol * np.maximum(np.abs(aa), np.abs(bb))] = 0.0
    return trim(d)


def conv(a: Any, b: Any) -> np.ndarray:
    """The product of two polynomials (highest power first), as :func:`numpy.polymul`
    (exact leading zeros dropped) but summed in Python floats, term by term in a fixed
    order: numpy's convolution goes through the BLAS dot product, whose kernel (and its
    fused multiply-adds) OpenBLAS picks by CPU, so its last digits vary between machines.
    Complex coefficients are kept complex."""
    x = _strip(list(np.atleast_1d(np.asarray(a)).ravel()))
    y = _strip(list(np.atleast_1d(np.asarray(b)).ravel()))
    kind = complex if any(isinstance(v, complex) for v in x + y) else float
    x, y = [kind(v) for v in x], [kind(v) for v in y]
    out = []
    for k in range(len(x) + len(y) - 1):
        s = kind(0.0)
        for i in range(max(0, k - len(y) + 1), min(k, len(x) - 1) + 1):
            s += x[i] * y[k - i]
        out.append(s)
    return np.array(out)


def _strip(v: list) -> list:
    for i, c in enumerate(v):
        if c != 0:
            return [complex(x) if isinstance(x, complex) else float(x) for x in v[i:]]
    return [0.0]


def poly_of_roots(roots: Any) -> np.ndarray:
    """``prod (x - r)`` for the given roots (:func:`numpy.poly`, by :func:`conv`); real
    coefficients when the roots come in conjugate pairs (the imaginary parts dropped)."""
    p = np.array([1.0])
    for r in np.atleast_1d(np.asarray(roots)):
        p = conv(p, [1.0, -complex(r) if np.iscomplexobj(r) else -float(r)])
    return np.real(p) if np.iscomplexobj(p) else p


def polymul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return trim(conv(a, b))


def peak_gain(
    num: np.ndarray,
    den: np.ndarray,
    dt: float = 0.0,
    wmin: float | None = None,
    wmax: float | None = None,
    weight: Any = None,
) -> tuple[float, float]:
    """Peak of ``|G(jω) W(jω)|`` over ω (a numerical H∞ norm) and its frequency.

    A log grid of 2000 points is refined around the best point with a bounded
    scalar search.  ``weight`` is ``None``, a number, or ``(num, den)`` of a
    continuous weighting filter.  For discrete systems the search runs up to
    the Nyquist frequency.
    """
    from scipy.optimize import minimize_scalar

    roots = np.concatenate([np.roots(den), np.roots(num) if len(num) > 1 else []])
    mags = np.abs(roots[np.abs(roots) > 0]) if roots.size else np.array([])
    if dt:
        hi = math.pi / dt
        lo = wmin or hi * 1e-6
    else:
        if mags.size:
            lo = wmin or float(np.min(mags)) * 1e-3
            hi = wmax or float(np.max(mags)) * 1e3
        else:
            lo, hi = wmin or 1e-3, wmax or 1e3
    if wmax is not None:
        hi = wmax

    def mag(w: np.ndarray) -> np.ndarray:
        x = freq_points(w, dt)
        g = np.abs(evaluate(num, den, x))
        if weight is not None:
            if isinstance(weight, tuple):
                g = g * np.abs(evaluate(weight[0], weight[1], 1j * np.asarray(w)))
            else:
                g = g * abs(float(weight))
        return g

    grid = np.concatenate([[0.0], np.logspace(math.log10(lo), math.log10(hi), 2000)])
    vals = mag(grid)
    vals = np.where(np.isfinite(vals), vals, np.inf)
    k = int(np.argmax(vals))
    if not np.isfinite(vals[k]):
        return math.inf, float(grid[k])
    a = grid[max(k - 1, 0)]
    b = grid[min(k + 1, len(grid) - 1)]
    if b > a:
        res = minimize_scalar(
            lambda w: -float(mag(np.array([w]))[0]),
            bounds=(a, b),
            method="bounded",
            options={"xatol": 1e-10 * max(b, 1.0)},
        )
        if -res.fun > vals[k]:
            return float(-res.fun), float(res.x)
    return float(vals[k]), float(grid[k])


def fmt_poly(p: np.ndarray, var: str = "s") -> str:
    """Human-readable polynomial, e.g. ``0.04 s^2 + 0.4 s + 1``."""
    p = trim(p)
    n = len(p) - 1
    parts = []
    for i, c in enumerate(p):
        k = n - i
        if c == 0 and len(p) > 1:
            continue
        mag = f"{abs(c):.6g}"
        term = mag if k == 0 else (f"{mag} {var}" if k == 1 else f"{mag} {var}^{k}")
        parts.append(("-" if c < 0 else "+", term))
    if not parts:
        return "0"
    text = ("-" if parts[0][0] == "-" else "") + parts[0][1]
    for sign, term in parts[1:]:
        text += f" {sign} {term}"
    return text
