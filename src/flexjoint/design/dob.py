"""DOB filters ``Q`` and ``P_n^{-1} Q``, their discretisation and hand-off format.

The classic DOB (Lee & Jung Fig. 7) estimates the disturbance as::

    d_hat = Q P_n^{-1} y - Q u

so the controller runs two filters, ``Q`` (on the applied torque ``u``) and
``P_n^{-1} Q`` (on the measured position ``y``).  Both must be proper and
stable, which needs ``rel.deg(Q) >= rel.deg(P_n)`` and a minimum-phase
``P_n``.  The C++ core runs any discrete filter as the state-space recursion
``x[k+1] = A x[k] + B u[k]``, ``y[k] = C x[k] + D u[k]``; :func:`to_discrete_ss`
produces that hand-off.

Kim & Chung's equivalent form runs an inner controller ``C(s)`` instead;
:func:`discretize_motor_dob` gives the ``(c_1, C_0(z))`` pair their motor-DOB block
runs.  The block specs of :mod:`flexjoint.sim.controllers.dob` and the
``flexjoint design`` command call these same functions.
"""

from __future__ import annotations

import html
import math
import warnings
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
import scipy.signal as ss

from flexjoint.errors import ParameterError, check_choice, check_positive

from . import _poly as P
from . import _smallmat as M
from ._common import DesignWarning, check_ts
from .qfilter import check_q
from .specs import C_METHODS, DOB_METHODS, METHODS

__all__ = [
    "DOBFilters",
    "DiscreteDOB",
    "dob_filters",
    "discretize",
    "discretize_dob",
    "discretize_inner_controller",
    "split_derivative",
    "discretize_motor_dob",
    "to_discrete_ss",
    "to_sos",
    "coeffs_dict",
    "METHODS",
    "C_METHODS",
    "DOB_METHODS",
]


@dataclass(frozen=True)
class DOBFilters:
    """Continuous DOB filters built by :func:`dob_filters`.

    Attributes
    ----------
    pn : control.TransferFunction
        Nominal plant ``P_n(s)``.
    q : control.TransferFunction
        Q-filter ``Q(s)`` (``Q(0) = 1``).
    pn_inv_q : control.TransferFunction
        ``P_n(s)^{-1} Q(s)``, proper, common factors cancelled.
    rel_degree_pn, rel_degree_q : int
        Relative degrees of ``P_n`` and ``Q``.
    """

    pn: control.TransferFunction
    q: control.TransferFunction
    pn_inv_q: control.TransferFunction
    rel_degree_pn: int
    rel_degree_q: int

    @property
    def sensitivity(self) -> control.TransferFunction:
        """``S = 1 - Q``, disturbance to output ratio of the ideal DOB loop."""
        num, den = P.tf_coeffs(self.q)
        return P.make_tf(P.polysub_clean(den, num), den)

    def _repr_html_(self) -> str:
        """Notebook summary: the filters, relative degrees, the rejection bandwidth."""
        from .responses import rejection_bandwidth

        wb = rejection_bandwidth(self.q)
        return _html_table(
            "DOBFilters (continuous)",
            [
                ("P<sub>n</sub>(s)", _tf_text(self.pn, "s")),
                ("Q(s)", _tf_text(self.q, "s")),
                ("1 - Q(s)", _tf_text(self.sensitivity, "s")),
                ("P<sub>n</sub><sup>-1</sup>Q(s)", _tf_text(self.pn_inv_q, "s")),
                ("relative degree", f"Pn {self.rel_degree_pn}, Q {self.rel_degree_q}"),
                ("poles of Q", _roots_text(self.q)),
                ("rejection bandwidth", f"{wb / (2 * math.pi):.4g} Hz (|1 - Q| = -3 dB)"),
            ],
        ) + _svg({"Q": self.q, "1 - Q": self.sensitivity}, "|Q| and |1 - Q|")


@dataclass(frozen=True)
class DiscreteDOB:
    """Discrete DOB filters built by :func:`discretize_dob`.

    Attributes
    ----------
    q : control.TransferFunction
        ``Q(z)`` (sampling period ``Ts``).
    pn_inv_q : control.TransferFunction
        ``P_n^{-1} Q (z)``.
    Ts : float
        Sampling period [s].
    method : str
        Discretisation method used.
    pn : control.TransferFunction or None
        ZOH-exact ``P_n(z)`` when ``method == "exact"``, else None.
    """

    q: control.TransferFunction
    pn_inv_q: control.TransferFunction
    Ts: float
    method: str
    pn: control.TransferFunction | None = None

    def _repr_html_(self) -> str:
        """Notebook summary: period, method, the filters and their largest pole radius."""
        rows = [
            ("Ts", f"{self.Ts:g} s ({1.0 / self.Ts:g} Hz), method {html.escape(self.method)}"),
            ("Q(z)", _tf_text(self.q, "z")),
            ("P<sub>n</sub><sup>-1</sup>Q(z)", _tf_text(self.pn_inv_q, "z")),
        ]
        if self.pn is not None:
            rows.append(("P<sub>n</sub>(z)", _tf_text(self.pn, "z")))
        for label, sys in (("Q(z)", self.q), ("Pn^-1 Q(z)", self.pn_inv_q)):
            den = P.tf_coeffs(sys)[1]
            r = float(np.max(np.abs(np.roots(den)))) if len(den) > 1 else 0.0
            rows.append((f"largest |pole| of {html.escape(label)}", f"{r:.6g}"))
        qz = {f"Q(z) {self.method}": self.q, "1 - Q(z)": P.make_tf(*_one_minus(self.q), self.Ts)}
        return _html_table("DiscreteDOB", rows) + _svg(
            qz, f"|Q(z)|, |1 - Q(z)| up to {0.5 / self.Ts:g} Hz"
        )


def _one_minus(sys: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(num, den)`` of ``1 - sys``."""
    num, den = P.tf_coeffs(sys)
    return P.polysub_clean(den, num), den


def _svg(systems: dict, title: str) -> str:
    """The small magnitude figure of a summary (inline SVG; "" when it cannot be drawn)."""
    from .plots import magnitude_svg

    try:
        return f"<div>{magnitude_svg(systems, title)}</div>"
    except (ValueError, ArithmeticError, np.linalg.LinAlgError):  # a summary never fails
        return ""


def _tf_text(sys: Any, var: str) -> str:
    num, den = P.tf_coeffs(sys)
    num, den = num / den[0], den / den[0]
    return html.escape(f"({P.fmt_poly(num, var)}) / ({P.fmt_poly(den, var)})")


def _roots_text(sys: Any) -> str:
    den = P.tf_coeffs(sys)[1]
    out = []
    for r in np.roots(den) if len(den) > 1 else []:
        r = complex(r)
        small = abs(r.imag) <= 1e-6 * max(abs(r), 1e-300)
        out.append(
            f"{r.real:.4g}" if small else f"{r.real:.4g} {'+-'[r.imag < 0]} {abs(r.imag):.4g}j"
        )
    return ", ".join(out) or "none"


def _html_table(title: str, rows: list[tuple[str, str]]) -> str:
    """A two-column HTML table (cells already escaped) for ``_repr_html_``."""
    body = "".join(
        f'<tr><th style="text-align:left;padding-right:1em">{k}</th>'
        f'<td style="text-align:left;font-family:monospace">{v}</td></tr>'
        for k, v in rows
    )
    return f"<table><caption><b>{html.escape(title)}</b></caption>{body}</table>"


def _zlist(z: np.ndarray) -> list:
    return [
        complex(round(x.real, 6), round(x.imag, 6))
        if abs(x.imag) > 1e-12
        else round(float(x.real), 6)
        for x in np.atleast_1d(z)
    ]


def dob_filters(Pn: Any, Q: Any, allow_improper: bool = False) -> DOBFilters:
    r"""Build and check the continuous DOB filters ``Q`` and ``P_n^{-1} Q``.

    .. math::

        \hat d = Q(s)\,P_n(s)^{-1}\,y - Q(s)\,u

    Checks: ``Q(0) = 1``, ``Q`` stable and proper; ``P_n^{-1} Q`` proper
    (``rel.deg(Q) >= rel.deg(P_n)``); ``P_n`` minimum phase (its zeros become
    poles of ``P_n^{-1} Q``).  An unstable ``P_n`` is allowed (its poles become
    zeros of ``P_n^{-1} Q``), as for Lee & Jung's inverted stick.

    Parameters
    ----------
    Pn : control.TransferFunction
        Nominal plant, e.g. ``0.095/(s^2 - 5.57)`` [rad/(N m)].
    Q : control.TransferFunction
        Q-filter.
    allow_improper : bool
        Accept an improper ``P_n^{-1} Q`` (e.g. Kim & Chung's 1st and 3-2
        order filters on ``1/(B_n s^2 + D_n s)``, which realise a velocity
        feedback); it can then only be discretised by backward Euler.

    Returns
    -------
    DOBFilters

    Raises
    ------
    ParameterError
        If ``P_n^{-1} Q`` is improper, ``Q(0) != 1``, ``Q`` is unstable or
        ``P_n`` is non-minimum-phase or strictly zero.

    References
    ----------
    Lee & Jung, Fig. 7 and eq. (12)-(16); Kim & Chung, Fig. 2a.

    Examples
    --------
    >>> import control
    >>> from flexjoint.design.qfilter import binomial_q
    >>> f = dob_filters(control.tf([0.095], [1, 0, -5.57]), binomial_q(2, 0, 0.2))
    >>> [round(float(c), 3) for c in f.pn_inv_q.num[0][0]]
    [263.158, 0.0, -1465.789]
    """
    npn, dpn = P.tf_coeffs(Pn, "Pn")
    nq, dq = P.tf_coeffs(Q, "Q")
    if P.timebase(Pn):
        raise ParameterError("Pn", Pn, "a continuous-time nominal plant P_n(s)")
    if not np.any(npn):
        raise ParameterError("Pn", Pn, "a non-zero nominal plant")
    check_q(Q)
    r_pn = P.rel_degree(npn, dpn)
    r_q = P.rel_degree(nq, dq)
    if r_pn < 0:
        raise ParameterError("Pn", Pn, "a proper nominal plant")
    if r_q < r_pn and not allow_improper:
        raise ParameterError(
            "Q",
            f"relative degree {r_q}",
            f"relative degree >= {r_pn} (that of Pn), else Pn^-1 Q is improper",
        )
    zeros = np.roots(npn) if len(npn) > 1 else np.array([])
    if zeros.size and np.max(zeros.real) >= -1e-12 * max(1.0, np.max(np.abs(zeros))):
        bad = zeros[zeros.real >= -1e-12 * max(1.0, np.max(np.abs(zeros)))]
        raise ParameterError(
            "Pn zeros",
            _zlist(bad),
            "a minimum-phase nominal plant (zeros of Pn are poles of Pn^-1 Q)",
        )
    num, den = P.cancel(P.polymul(dpn, nq), P.polymul(npn, dq))
    return DOBFilters(P.make_tf(npn, dpn), P.make_tf(nq, dq), P.make_tf(num, den), r_pn, r_q)


# --------------------------------------------------------------------------- #
# discretisation
# --------------------------------------------------------------------------- #
def _substitute(num: np.ndarray, den: np.ndarray, a: np.ndarray, b: np.ndarray) -> P.Coeffs:
    """Replace s by a(z)/b(z) (both degree 1) in num(s)/den(s)."""
    M = max(len(num), len(den)) - 1

    def sub(p: np.ndarray) -> np.ndarray:
        out = np.zeros(M + 1)
        deg = len(p) - 1
        for i, c in enumerate(p):
            k = deg - i
            term = np.array([1.0])
            for _ in range(k):
                term = P.conv(term, a)
            for _ in range(M - k):
                term = P.conv(term, b)
            out = np.polyadd(out, c * term)
        return out

    return sub(num), sub(den)


def _matched(num: np.ndarray, den: np.ndarray, Ts: float) -> P.Coeffs:
    zeros = np.roots(num) if len(num) > 1 else np.array([])
    poles = np.roots(den) if len(den) > 1 else np.array([])
    r = len(poles) - len(zeros)
    zd = np.exp(zeros * Ts)
    pd = np.exp(poles * Ts)
    if r > 1:  # keep one sample of delay
        zd = np.concatenate([zd, -np.ones(r - 1)])
    nd = np.real(np.poly(zd)) if zd.size else np.array([1.0])
    dd = np.real(np.poly(pd)) if pd.size else np.array([1.0])
    # gain: match the lowest-order behaviour at s = 0 / z = 1, counting
    # integrators/differentiators l = (#zeros at 0) - (#poles at 0).
    tol = 1e-9
    nz0 = int(np.sum(np.abs(zeros) < tol))
    np0 = int(np.sum(np.abs(poles) < tol))
    num_c = (
        P.trim(np.real(np.poly(zeros[np.abs(zeros) >= tol]))) * num[0] if zeros.size else num.copy()
    )
    den_c = (
        P.trim(np.real(np.poly(poles[np.abs(poles) >= tol]))) * den[0] if poles.size else den.copy()
    )
    zd_r = zd[np.abs(zd - 1.0) >= 1e-12]
    pd_r = pd[np.abs(pd - 1.0) >= 1e-12]
    nd_r = np.real(np.poly(zd_r)) if zd_r.size else np.array([1.0])
    dd_r = np.real(np.poly(pd_r)) if pd_r.size else np.array([1.0])
    kc = np.polyval(num_c, 0.0) / np.polyval(den_c, 0.0)
    # near s = 0: G(s) ~ kc s^(nz0-np0); near z = 1: (z - 1) ~ s Ts
    kd = np.polyval(nd_r, 1.0) / np.polyval(dd_r, 1.0) * Ts ** (nz0 - np0)
    if kd == 0 or not np.isfinite(kd):
        raise ParameterError(
            "sys", "zero gain at DC", "a system with a finite, non-zero matched gain"
        )
    return nd * (kc / kd), dd


def discretize(
    sys: Any, Ts: float, method: str = "zoh", prewarp_hz: float | None = None
) -> control.TransferFunction:
    r"""Discretise a SISO continuous system.

    Methods (``s`` replaced or the system sampled):

    * ``"zoh"`` -- exact for piecewise-constant inputs,
      ``G(z) = (1 - z^{-1}) \mathcal{Z}\{G(s)/s\}``.  Applied to
      ``P_n^{-1} Q`` with Lee & Jung's rounded ``P_n = 0.095/(s^2 - 5.57)`` it
      reproduces their eq. (22)-(23) to the printed digits.
    * ``"foh"`` -- triangle hold.
    * ``"tustin"`` -- ``s = c (z - 1)/(z + 1)``, ``c = 2/T_s`` or, with
      ``prewarp_hz = f``, ``c = ω/\tan(ω T_s/2)``, ``ω = 2π f`` (exact response
      at ``f``).
    * ``"matched"`` -- poles and zeros mapped by ``z = e^{s T_s}``, all but one
      zero at infinity mapped to ``z = -1``, gain matched at DC (or of the
      lowest non-vanishing term when there are poles/zeros at ``s = 0``).
    * ``"backward_euler"`` -- ``s = (z - 1)/(T_s z)``; also accepts improper
      systems (a PD becomes a causal difference).
    * ``"forward_euler"`` -- ``s = (z - 1)/T_s`` (may turn stable poles unstable).

    Parameters
    ----------
    sys : control.TransferFunction or control.StateSpace
        Continuous SISO system (proper, except for ``backward_euler``).
    Ts : float
        Sampling period [s], > 0.
    method : str
        One of :data:`METHODS`.
    prewarp_hz : float, optional
        Tustin prewarping frequency [Hz], ``0 < f < 1/(2 T_s)``.

    Returns
    -------
    control.TransferFunction
        Discrete TF with ``dt = Ts``, ``den[0] = 1``.

    Raises
    ------
    ParameterError
        ``Ts <= 0``, unknown method, improper ``sys`` (except backward
        Euler), prewarp frequency outside ``(0, Nyquist)`` or given for a
        method other than tustin.

    References
    ----------
    G. F. Franklin, J. D. Powell, M. Workman, *Digital Control of Dynamic
    Systems*, ch. 6; Lee & Jung eq. (22)-(23).

    Examples
    --------
    >>> import control
    >>> Gd = discretize(control.tf([1], [0.2, 1]), 0.01, "zoh")
    >>> [round(float(c), 6) for c in Gd.num[0][0]], [round(float(c), 6) for c in Gd.den[0][0]]
    ([0.048771], [1.0, -0.951229])
    """
    Ts = check_ts(Ts)
    method = check_choice("method", method, METHODS)
    num, den = P.tf_coeffs(sys, "sys")
    if P.timebase(sys):
        raise ParameterError("sys", sys, "a continuous-time system")
    if prewarp_hz is not None and method != "tustin":
        raise ParameterError("prewarp_hz", prewarp_hz, "None unless method='tustin'")
    improper = len(num) > len(den)
    if improper and method != "backward_euler":
        raise ParameterError(
            "sys",
            f"improper system (relative degree {len(den) - len(num)})",
            f"a proper system for method {method!r} (use 'backward_euler' for a PD)",
        )
    if method in ("zoh", "foh"):
        nd, dd, _ = ss.cont2discrete((num, den), Ts, method=method)
        nd = np.atleast_1d(np.squeeze(nd))
    elif method == "tustin":
        if prewarp_hz is None:
            c = 2.0 / Ts
        else:
            f = check_positive("prewarp_hz", prewarp_hz, "Hz")
            if not f < 0.5 / Ts:
                raise ParameterError(
                    "prewarp_hz", f, f"a frequency below Nyquist {0.5 / Ts:.6g} Hz"
                )
            w = 2.0 * math.pi * f
            c = w / math.tan(w * Ts / 2.0)
        nd, dd = _substitute(num, den, np.array([c, -c]), np.array([1.0, 1.0]))
    elif method == "backward_euler":
        nd, dd = _substitute(num, den, np.array([1.0, -1.0]), np.array([Ts, 0.0]))
    elif method == "forward_euler":
        nd, dd = _substitute(num, den, np.array([1.0, -1.0]), np.array([0.0, Ts]))
    else:
        nd, dd = _matched(num, den, Ts)
    nd, dd = P.trim(nd), P.trim(dd)
    return P.make_tf(nd, dd, Ts)


def discretize_dob(
    Pn: Any,
    Q: Any,
    Ts: float,
    method: str = "zoh",
    prewarp_hz: float | None = None,
    tau: float | None = None,
    allow_improper: bool = False,
) -> DiscreteDOB:
    r"""Discrete DOB filters ``Q(z)`` and ``P_n^{-1}Q(z)`` for the controller.

    For the methods of :func:`discretize` both filters are discretised
    separately from their continuous forms (:func:`dob_filters`).  With
    ``method="exact"`` the nominal model itself is discretised exactly
    (ZOH equivalent ``P_n(z)``, exact at the sampling instants for the
    held torque) and the position filter is ``Q(z)/P_n(z)`` with ``Q(z)`` the
    ZOH equivalent of ``Q``:

    .. math::

        P_n(z) = (1 - z^{-1})\,\mathcal{Z}\{P_n(s)/s\},\qquad
        (P_n^{-1}Q)(z) = Q_{zoh}(z) / P_n(z)

    ``P_n(z)`` has sampling zeros (at ``z = -1`` for a symmetric double
    integrator such as ``1/(s^2 - a^2)``); they become poles of the filter, so
    "exact" raises if one lies outside the unit circle and warns if one lies
    on it (an undamped Nyquist-frequency mode).

    Parameters
    ----------
    Pn, Q : control.TransferFunction
        Continuous nominal plant and Q-filter.
    Ts : float
        Sampling period [s].
    method : str
        One of :data:`DOB_METHODS` (:data:`METHODS` and ``"exact"``).
    prewarp_hz : float, optional
        Tustin prewarping frequency [Hz].
    tau : float, optional
        Q time constant [s]; if given, a :class:`DesignWarning` is issued when
        ``tau < Ts`` (Lee & Jung's sampling bound, eq. 19).
    allow_improper : bool
        Accept an improper ``P_n^{-1} Q`` (see :func:`dob_filters`); it is
        then discretised by backward Euler whatever ``method`` is (the
        attribute ``method`` records ``"<method>+backward_euler"``).

    Returns
    -------
    DiscreteDOB

    Raises
    ------
    ParameterError
        From :func:`dob_filters` or :func:`discretize`, or a sampling zero
        of ``P_n(z)`` outside the unit circle for ``method="exact"``.

    References
    ----------
    Lee & Jung eq. (19), (22)-(23).

    Examples
    --------
    >>> import control
    >>> from flexjoint.design.qfilter import binomial_q
    >>> d = discretize_dob(control.tf([0.095], [1, 0, -5.57]), binomial_q(2, 0, 0.2), 0.01)
    >>> c = coeffs_dict(d.pn_inv_q)
    >>> [float(f"{x:.4g}") for x in c["num"]], [float(f"{x:.4g}") for x in c["den"]]
    ([263.2, -526.1, 262.8], [1.0, -1.902, 0.9048])
    """
    Ts = check_ts(Ts)
    filters = dob_filters(Pn, Q, allow_improper=allow_improper)
    improper = filters.rel_degree_q < filters.rel_degree_pn
    if tau is not None and float(tau) < Ts:
        warnings.warn(
            f"tau = {float(tau):.6g} s is below the sampling bound Ts = {Ts:.6g} s "
            "(Lee & Jung eq. 19)",
            DesignWarning,
            stacklevel=2,
        )
    if method == "exact" and not improper:
        pnd = discretize(filters.pn, Ts, "zoh")
        qd = discretize(filters.q, Ts, "zoh")
        npd, dpd = P.tf_coeffs(pnd)
        nqd, dqd = P.tf_coeffs(qd)
        zeros = np.roots(npd) if len(npd) > 1 else np.array([])
        if zeros.size:
            rmax = float(np.max(np.abs(zeros)))
            if rmax > 1.0 + 1e-9:
                raise ParameterError(
                    "Pn(z) zeros",
                    _zlist(zeros),
                    "sampling zeros inside the unit circle for method='exact' (its inverse is "
                    "unstable); use zoh/tustin/matched on Pn^-1 Q instead",
                )
            if rmax > 1.0 - 1e-3:
                warnings.warn(
                    f"method='exact': Pn(z) has a sampling zero on the unit circle "
                    f"(|z| = {rmax:.9f}); Pn^-1 Q(z) then has an undamped pole there",
                    DesignWarning,
                    stacklevel=2,
                )
        num, den = P.cancel(P.polymul(nqd, dpd), P.polymul(dqd, npd))
        if len(num) > len(den):
            raise ParameterError("Q", "relative degree", "rel.deg(Q(z)) >= rel.deg(Pn(z))")
        return DiscreteDOB(qd, P.make_tf(num, den, Ts), Ts, "exact", pnd)
    check_choice("method", method, DOB_METHODS)
    if improper:
        qm = "zoh" if method == "exact" else method
        qd = discretize(filters.q, Ts, qm, prewarp_hz)
        pd = discretize(filters.pn_inv_q, Ts, "backward_euler")
        return DiscreteDOB(qd, pd, Ts, f"{qm}+backward_euler", None)
    qd = discretize(filters.q, Ts, method, prewarp_hz)
    pd = discretize(filters.pn_inv_q, Ts, method, prewarp_hz)
    return DiscreteDOB(qd, pd, Ts, method, None)


def discretize_inner_controller(
    C: Any,
    Ts: float,
    method: str = "backward_euler",
    derivative_tau: float | None = None,
    prewarp_hz: float | None = None,
) -> control.TransferFunction:
    r"""Discretise Kim & Chung's inner controller ``C(s)`` for the inner loop.

    ``C`` acts on ``e = θ_n - θ`` and gives ``τ_a``.  The PD forms
    ``k (s + K_P)`` are improper: by default they are discretised by backward
    Euler, ``s -> (z - 1)/(T_s z)``, i.e. ``τ_a[k] = k((e[k] - e[k-1])/T_s + K_P
    e[k])``.  With ``derivative_tau = τ_f`` an improper ``C`` is first made
    proper by ``1/(τ_f s + 1)^{r}`` (``r`` = excess of numerator degree), which
    allows any other method.

    Parameters
    ----------
    C : control.TransferFunction
        Continuous controller.
    Ts : float
        Sampling period [s] (Kim & Chung: 0.002 s, 500 Hz).
    method : str
        One of :data:`METHODS`.
    derivative_tau : float, optional
        Derivative filter time constant [s].
    prewarp_hz : float, optional
        Tustin prewarping frequency [Hz].

    Returns
    -------
    control.TransferFunction
        ``C(z)`` [N m/rad].

    References
    ----------
    Kim & Chung, IROS 2014, eq. (11), (14) and sec. IV (500 Hz).

    Examples
    --------
    >>> import control
    >>> Cz = discretize_inner_controller(control.tf([23.0, 0.1], [1]), 0.002)
    >>> [round(float(c), 4) for c in Cz.num[0][0]], [float(c) for c in Cz.den[0][0]]
    ([11500.1, -11500.0], [1.0, 0.0])
    """
    num, den = P.tf_coeffs(C, "C")
    excess = len(num) - len(den)
    if excess > 0 and derivative_tau is not None:
        tf_ = check_positive("derivative_tau", derivative_tau, "s")
        filt = np.array([1.0])
        for _ in range(excess):
            filt = P.conv(filt, [tf_, 1.0])
        den = P.conv(den, filt)
        C = P.make_tf(num, den)
    return discretize(C, Ts, method, prewarp_hz)


def split_derivative(C: Any, name: str = "C") -> tuple[float, control.TransferFunction]:
    r"""Split a controller with at most one excess zero into ``C(s) = c_1 s + C_0(s)``.

    ``C_0`` is proper; ``c_1 = 0`` when ``C`` is proper.  Kim & Chung's PD and PID
    inner controllers (Remarks 2-3) have ``c_1 = k``: the motor-DOB block applies
    ``c_1`` to the velocity error ``dθ_n - dθ`` (both known exactly at the tick) and
    discretises only ``C_0`` (:func:`discretize_motor_dob`).

    Parameters
    ----------
    C : control.TransferFunction
        Continuous controller, numerator degree at most denominator degree + 1.
    name : str
        Name used in the error messages.

    Returns
    -------
    c1 : float
        Derivative gain [N m s/rad].
    C0 : control.TransferFunction
        Proper remainder, continuous.

    Raises
    ------
    ParameterError
        A discrete ``C``, or more than one excess zero.

    References
    ----------
    Kim & Chung, IROS 2014, eq. (11), (14) (``a = k(ė + K_P e [+ K_I ∫e])``).

    Examples
    --------
    >>> import control
    >>> c1, C0 = split_derivative(control.tf([23.0, 0.1], [1.0]))
    >>> c1, [float(x) for x in C0.num[0][0]]
    (23.0, [0.1])
    """
    num, den, dt = P.tf_parts(C, name)
    if dt:
        raise ParameterError(name, P.tf_repr(C), "a continuous-time C(s)")
    excess = len(num) - len(den)
    if excess > 1:
        raise ParameterError(
            name,
            f"improper C(s) (numerator degree exceeds the denominator's by {excess})",
            "a proper C(s) or one with a single derivative (PD/PID)",
        )
    if excess == 1:
        c1 = num[0] / den[0]
        rem = num - c1 * np.concatenate([den, [0.0]])
        num0 = P.trim(rem[1:])
        return float(c1), control.tf(num0, den)
    return 0.0, control.tf(num, den)


def discretize_motor_dob(
    C: Any, Ts: float, method: str = "tustin", prewarp_hz: float | None = None, name: str = "C"
) -> tuple[float, control.TransferFunction]:
    r"""Kim & Chung's inner controller as the motor-DOB block runs it: ``(c_1, C_0(z))``.

    ``C(s) = c_1 s + C_0(s)`` (:func:`split_derivative`); the block computes

    .. math::

        \tau_a[k] = c_1\,(\dot\theta_n[k] - \dot\theta[k]) + C_0(z)\,(\theta_n - \theta)[k]

    with ``C_0(z)`` the discretisation of ``C_0(s)`` by ``method``.  A static
    ``C_0`` (the PD orders ``"1"``, ``"2-1"``) stays the same gain for every method.
    :class:`flexjoint.sim.controllers.MotorDOB` and ``flexjoint design dob|qfilter``
    both call this function, so the coefficients printed are the ones simulated.

    Parameters
    ----------
    C : control.TransferFunction
        Continuous inner controller (at most one excess zero), e.g. from
        :func:`flexjoint.design.qfilter.kim_inner_controller`.
    Ts : float
        Sampling period [s].
    method : str
        One of :data:`C_METHODS`.
    prewarp_hz : float, optional
        Tustin prewarping frequency [Hz].
    name : str
        Name of ``C`` in the error messages (errors of the discretisation are
        reported as ``<name>.<parameter>``).

    Returns
    -------
    c1 : float
        Gain on the velocity error [N m s/rad].
    C0z : control.TransferFunction
        ``C_0(z)`` [N m/rad], ``dt = Ts``.

    Raises
    ------
    ParameterError
        From :func:`split_derivative` or :func:`discretize`.

    References
    ----------
    Kim & Chung, IROS 2014, Fig. 3, eq. (11), (14), sec. IV (500 Hz).

    Examples
    --------
    >>> from flexjoint.design.qfilter import kim_inner_controller
    >>> c1, C0z = discretize_motor_dob(kim_inner_controller("3-2", 0.01, 2.3, 0.01), 0.002)
    >>> round(c1, 6), coeffs_dict(C0z)["den"]
    (689.99, [1.0, -1.0])
    """
    Ts = check_ts(Ts)
    method = check_choice("method", method, C_METHODS)
    c1, C0 = split_derivative(C, name)
    num, den, _ = P.tf_parts(C0, name)
    if len(den) == 1 and len(num) == 1:  # a static gain
        return c1, control.tf([num[0] / den[0]], [1.0], Ts)
    try:
        return c1, discretize(C0, Ts, method, prewarp_hz)
    except ParameterError as e:
        raise ParameterError(f"{name}.{e.name}", P.tf_repr(e.value), e.expected) from None


# --------------------------------------------------------------------------- #
# hand-off formats
# --------------------------------------------------------------------------- #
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
    if not P.timebase(sysd):
        raise ParameterError("sysd", sysd, "a discrete-time system (dt > 0)")
    num, den = P.tf_coeffs(sysd, "sysd")
    if len(num) > len(den):
        raise ParameterError("sysd", sysd, "a proper (causal) discrete filter")
    num, den = P.cancel(num, den)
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
    if not P.timebase(sysd):
        raise ParameterError("sysd", sysd, "a discrete-time system (dt > 0)")
    num, den = P.tf_coeffs(sysd, "sysd")
    if len(num) > len(den):
        raise ParameterError("sysd", sysd, "a proper (causal) discrete filter")
    num, den = P.cancel(num, den)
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
