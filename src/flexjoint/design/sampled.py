"""The sampled loop the simulation runs: a continuous plant held by a zero-order hold and
the discrete controller (PD, Kim & Chung's motor DOB, Lee & Jung's classic DOB) at the
block rate, as one discrete state-space model.

At each tick ``k`` the controller reads the plant's output ``y`` (and its velocity:
exact, or the backward difference ``(y[k] - y[k-1])/Ts`` of the sensors), computes the
command with the very equations of the native blocks (``cpp/src/dob.cpp``,
``motor_controllers.cpp``) and holds it over the tick.  The loop is kept broken at the
plant input, ``X[k+1] = F X[k] + G u_in[k]``, ``u[k] = H X[k]``:

* the closed-loop poles are the eigenvalues of ``F + G H`` (stable: all inside the unit
  circle);
* the open loop ``L(z) = -H (zI - F)^{-1} G`` (negative feedback) is the loop the Bode
  margins and the Nyquist plot (:func:`flexjoint.design.nyquist.nyquist_data`) are of.

The controller's filters are passed in as the blocks run them (``c_1, C_0(z)`` of
:func:`flexjoint.design.dob.discretize_motor_dob`, ``P_n^{-1}Q(z), Q(z)`` of
:func:`flexjoint.design.dob.discretize_dob`), so the analysis and the simulation use the
same numbers.  :func:`interval_vertices` gives the plants at the corners of an uncertainty
box on the denominator's coefficients.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexjoint.errors import ParameterError, check_choice, check_positive

from . import _poly as P
from .responses import phase_deg

__all__ = [
    "SampledLoop",
    "pd_loop",
    "motor_dob_loop",
    "classic_dob_loop",
    "interval_vertices",
    "margins",
]

#: how the controller gets the velocity: the plant's own (``exact``) or the sensors'
#: backward difference at the block rate (``difference``)
VELOCITY = ("exact", "difference")
#: where a loop is broken: the plant input, or the outer PD's output
BREAKS = ("plant", "outer")
#: a closed loop is stable when every pole has ``|z| < 1 - STABLE_TOL``
STABLE_TOL = 1e-9


@dataclass(frozen=True)
class SampledLoop:
    """A sampled loop broken at the plant input (module doc).

    Attributes
    ----------
    F, G, H : numpy.ndarray
        ``X[k+1] = F X[k] + G u_in[k]``, ``u[k] = H X[k]``.
    Ts : float
        Sampling period [s].
    """

    F: np.ndarray
    G: np.ndarray
    H: np.ndarray
    Ts: float

    @functools.cached_property
    def poles(self) -> np.ndarray:
        """Closed-loop poles in the ``z`` plane (largest modulus first)."""
        p = np.linalg.eigvals(self.F + np.outer(self.G, self.H))
        return p[np.argsort(-np.abs(p), kind="stable")]

    @property
    def radius(self) -> float:
        """The largest ``|z|`` of the closed-loop poles."""
        p = self.poles
        return float(np.max(np.abs(p))) if p.size else 0.0

    @property
    def stable(self) -> bool:
        """Every closed-loop pole strictly inside the unit circle."""
        return self.radius < 1.0 - STABLE_TOL

    def response(self, omega: Any) -> np.ndarray:
        """``L(e^{jωTs})`` at the frequencies ``omega`` [rad/s], from the state-space
        form (accurate next to the poles at ``z = 1``, where the polynomial form is not)."""
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        z = np.exp(1j * w * self.Ts)
        n = self.F.shape[0]
        M = z[:, None, None] * np.eye(n)[None, :, :] - self.F[None, :, :]
        x = np.linalg.solve(M, np.broadcast_to(self.G.astype(complex), (len(w), n))[..., None])
        return -(x[..., 0] @ self.H)

    @property
    def open_loop(self) -> Any:
        """``L(z) = -H (zI - F)^{-1} G`` as a discrete ``control.StateSpace``."""
        import control

        n = self.F.shape[0]
        return control.ss(self.F, self.G.reshape(n, 1), -self.H.reshape(1, n), [[0.0]], self.Ts)


class _Net:
    """Signals as rows over ``[X, u_in]`` while the loop is built."""

    def __init__(self, sizes: dict[str, int]):
        self.at: dict[str, slice] = {}
        n = 0
        for k, m in sizes.items():
            self.at[k] = slice(n, n + m)
            n += m
        self.N = n
        self.next = np.zeros((n, n + 1))

    def row(self) -> np.ndarray:
        return np.zeros(self.N + 1)

    def state(self, name: str, i: int = 0) -> np.ndarray:
        r = self.row()
        r[self.at[name].start + i] = 1.0
        return r

    def rows(self, name: str, C: np.ndarray) -> np.ndarray:
        """``C x`` of the state block ``name``."""
        r = self.row()
        r[self.at[name]] = np.asarray(C, float).reshape(-1)
        return r

    def update(self, name: str, A: Any, inputs: list[tuple[np.ndarray, np.ndarray]]) -> None:
        """``x_name[k+1] = A x_name + sum(b * signal)``."""
        sl = self.at[name]
        m = sl.stop - sl.start
        self.next[sl, sl] += np.asarray(A, float).reshape(m, m)
        for b, sig in inputs:
            self.next[sl, :] += np.outer(np.asarray(b, float).reshape(m), sig)

    def loop(self, u: np.ndarray, Ts: float) -> SampledLoop:
        if abs(u[-1]) > 0.0:  # pragma: no cover - measurements never see the new command
            raise ParameterError("loop", "a command fed through", "a causal sampled loop")
        return SampledLoop(self.next[:, : self.N].copy(), self.next[:, self.N].copy(), u[:-1], Ts)


def _expm(M: np.ndarray) -> np.ndarray:
    """``e^M`` of a small matrix: scaling and squaring of the Taylor series (scipy's
    ``expm`` costs ~10 ms for a 3x3 matrix; the loops here need a dozen)."""
    norm = float(np.max(np.sum(np.abs(M), axis=1))) if M.size else 0.0
    k = max(0, math.ceil(math.log2(norm)) + 2) if norm > 0 else 0
    X = M / (2.0**k)
    E = np.eye(M.shape[0])
    term = np.eye(M.shape[0])
    for i in range(1, 20):
        term = term @ X / i
        E = E + term
    for _ in range(k):
        E = E @ E
    return E


def _zoh(A: np.ndarray, B: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A * Ts
    M[:n, n:] = B.reshape(n, 1) * Ts
    E = _expm(M)
    return E[:n, :n], E[:n, n:]


def _plant(plant: Any, name: str = "plant"):
    """``(A, B, C)`` of a strictly proper continuous plant."""
    import control

    num, den, dt = P.tf_parts(plant, name)
    if dt:
        raise ParameterError(name, P.tf_repr(plant), "a continuous-time plant")
    if len(num) >= len(den):
        raise ParameterError(
            name,
            P.tf_repr(plant),
            "a strictly proper plant (the loop samples its output before the new command)",
        )
    A, B, C, _ = control.ssdata(control.tf2ss(num, den))
    return np.asarray(A, float), np.asarray(B, float), np.asarray(C, float)


def _discrete(sysd: Any, name: str):
    from .realization import to_discrete_ss

    A, B, C, D = to_discrete_ss(sysd)
    A = np.atleast_2d(np.asarray(A, float))
    m = 0 if A.size == 0 else A.shape[0]
    return (
        A.reshape(m, m),
        np.asarray(B, float).reshape(m),
        np.asarray(C, float).reshape(m),
        float(np.asarray(D, float).reshape(-1)[0]),
    )


def _measured(net: _Net, A, B, C, Ts: float, velocity: str):
    """Rows of the sampled ``y`` and velocity (and the updates of the sensor memory)."""
    y = net.rows("plant", C)
    if velocity == "exact":
        dy = net.rows("plant", C @ A)
        cb = float((C @ B).reshape(-1)[0])
        if cb:
            dy = dy + cb * net.state("u_prev")
    else:
        dy = (y - net.state("y_prev")) / Ts
        net.update("y_prev", [[0.0]], [(np.ones(1), y)])
    return y, dy


def _sizes(A, B, C, velocity: str, extra: dict[str, int]) -> dict[str, int]:
    sizes = {"plant": A.shape[0]}
    if velocity == "exact" and float((C @ B).reshape(-1)[0]):
        sizes["u_prev"] = 1
    if velocity == "difference":
        sizes["y_prev"] = 1
    sizes.update(extra)
    return sizes


def _cut(net: _Net) -> np.ndarray:
    """The row of the signal injected where the loop is broken."""
    r = net.row()
    r[-1] = 1.0
    return r


def _close(net: _Net, A, B, u: np.ndarray, out: np.ndarray, Ts: float) -> SampledLoop:
    """The plant driven by ``u``; ``out`` is the signal the cut loop returns."""
    Ad, Bd = _zoh(A, B, Ts)
    net.update("plant", Ad, [(Bd.reshape(-1), u)])
    if "u_prev" in net.at:
        net.update("u_prev", [[0.0]], [(np.ones(1), u)])
    return net.loop(out, Ts)


def _common(plant, Ts, velocity, Kc, Kd):
    Ts = check_positive("Ts", Ts, "s")
    velocity = check_choice("velocity", velocity, VELOCITY)
    for nm, g in (("Kc", Kc), ("Kd", Kd)):
        if isinstance(g, bool) or not isinstance(g, (int, float)) or not math.isfinite(g):
            raise ParameterError(nm, g, "a finite gain")
    A, B, C = _plant(plant)
    return Ts, velocity, float(Kc), float(Kd), A, B, C


def pd_loop(plant: Any, Kc: float, Kd: float, Ts: float, velocity: str = "exact") -> SampledLoop:
    r"""The sampled loop of a PD on the plant, ``u[k] = -K_c y[k] - K_d \dot y[k]``
    (the ``motor_pd`` block at a zero set-point).

    Examples
    --------
    >>> import control
    >>> loop = pd_loop(control.tf([1.0], [2.3, 0.01, 0.0]), 50.0, 5.0, 0.002)
    >>> loop.stable, round(loop.radius, 3)
    (True, 0.998)
    """
    Ts, velocity, Kc, Kd, A, B, C = _common(plant, Ts, velocity, Kc, Kd)
    net = _Net(_sizes(A, B, C, velocity, {}))
    y, dy = _measured(net, A, B, C, Ts, velocity)
    return _close(net, A, B, _cut(net), -Kc * y - Kd * dy, Ts)


def motor_dob_loop(
    plant: Any,
    Bn: float,
    Dn: float,
    c1: float,
    C0z: Any,
    Kc: float,
    Kd: float,
    Ts: float,
    *,
    feedback: str = "estimated",
    velocity: str = "exact",
    at: str = "plant",
) -> SampledLoop:
    r"""Kim & Chung's motor DOB around a PD, sampled (``MotorDOB::step``).

    With ``e_n = θ_n - θ``: ``τ_c = -K_c θ_f - K_d \dot θ_f`` (``θ_f = θ_n`` for
    ``feedback="estimated"``, else the measured ``θ``), ``τ_a = C_0(z) e_n + c_1 \dot
    e_n``, ``u = τ_c + τ_a``; the nominal motor ``B_n \ddot θ_n + D_n \dot θ_n = τ_c``
    advances by its exact ZOH step.  The joint torque, fed to both the motor and its
    nominal model, is an outside input here.

    ``at``: where the loop is broken, at the plant input (``"plant"``: ``L = C P``
    with the whole controller) or at the PD's output ``τ_c`` (``"outer"``: the outer
    loop, the DOB's own loop closed); the closed loop is the same.

    Examples
    --------
    >>> import control
    >>> from flexjoint.design.dob import discretize_motor_dob
    >>> from flexjoint.design.qfilter import kim_inner_controller
    >>> Pm = control.tf([1.0], [2.3, 0.01, 0.0])
    >>> def loop(tau):
    ...     c1, C0z = discretize_motor_dob(kim_inner_controller("3-2", tau, 2.3, 0.01), 0.002)
    ...     return motor_dob_loop(Pm, 2.3, 0.01, c1, C0z, 50.0, 5.0, 0.002)
    >>> loop(0.01).stable, loop(0.0025).stable
    (True, False)
    """
    Ts, velocity, Kc, Kd, A, B, C = _common(plant, Ts, velocity, Kc, Kd)
    Bn = check_positive("Bn", Bn, "kg m^2")
    Dn = float(Dn)
    if not (math.isfinite(Dn) and Dn >= 0):
        raise ParameterError("Dn", Dn, "a non-negative damping [Nm s/rad]")
    feedback = check_choice("feedback", feedback, ("estimated", "measured"))
    at = check_choice("at", at, BREAKS)
    Ac, Bc, Cc, Dc = _discrete(C0z, "C0(z)")
    net = _Net(_sizes(A, B, C, velocity, {"nominal": 2, "C0": Ac.shape[0]}))
    th, dth = _measured(net, A, B, C, Ts, velocity)
    thn, dthn = net.state("nominal", 0), net.state("nominal", 1)
    fb, dfb = (thn, dthn) if feedback == "estimated" else (th, dth)
    pd = -Kc * fb - Kd * dfb
    tau_c = _cut(net) if at == "outer" else pd
    e, de = thn - th, dthn - dth
    tau_a = net.rows("C0", Cc) + Dc * e + float(c1) * de
    net.update("C0", Ac, [(Bc, e)])
    An = np.array([[0.0, 1.0], [0.0, -Dn / Bn]])
    Adn, Bdn = _zoh(An, np.array([0.0, 1.0 / Bn]), Ts)
    net.update("nominal", Adn, [(Bdn.reshape(-1), tau_c)])
    if at == "outer":
        return _close(net, A, B, tau_c + tau_a, pd, Ts)
    return _close(net, A, B, _cut(net), tau_c + tau_a, Ts)


def classic_dob_loop(
    plant: Any,
    pn_inv_q_z: Any,
    q_z: Any,
    Kc: float,
    Kd: float,
    Ts: float,
    *,
    velocity: str = "exact",
    at: str = "plant",
) -> SampledLoop:
    r"""Lee & Jung's classic DOB around a PD, sampled (``ClassicDOB::step``):
    ``v = -K_c y - K_d \dot y``, ``u = (v - (P_n^{-1}Q)(z) y + C_q x_q)/(1 - D_q)``,
    ``x_q`` driven by ``u``.  ``at``: broken at the plant input (``"plant"``) or at
    the PD's output ``v`` (``"outer"``, the DOB's loop closed).

    Examples
    --------
    >>> import control
    >>> from flexjoint.design.dob import discretize_dob
    >>> from flexjoint.design.qfilter import binomial_q
    >>> stick = control.tf([0.095], [1.0, 0.0, -5.57])
    >>> d = discretize_dob(stick, binomial_q(2, 0, 0.2), 0.01)
    >>> classic_dob_loop(stick, d.pn_inv_q, d.q, 70.0, 10.0, 0.01).stable
    True
    """
    Ts, velocity, Kc, Kd, A, B, C = _common(plant, Ts, velocity, Kc, Kd)
    at = check_choice("at", at, BREAKS)
    Ap, Bp, Cp, Dp = _discrete(pn_inv_q_z, "Pn^-1 Q(z)")
    Aq, Bq, Cq, Dq = _discrete(q_z, "Q(z)")
    if abs(1.0 - Dq) < 1e-9:
        raise ParameterError("Q(z)", P.tf_repr(q_z), "a Q(z) with direct feedthrough D != 1")
    net = _Net(_sizes(A, B, C, velocity, {"pnq": Ap.shape[0], "q": Aq.shape[0]}))
    y, dy = _measured(net, A, B, C, Ts, velocity)
    pd = -Kc * y - Kd * dy
    v = _cut(net) if at == "outer" else pd
    py = net.rows("pnq", Cp) + Dp * y
    net.update("pnq", Ap, [(Bp, y)])
    u = (v - py + net.rows("q", Cq)) / (1.0 - Dq)
    net.update("q", Aq, [(Bq, u)])
    if at == "outer":
        return _close(net, A, B, u, pd, Ts)
    return _close(net, A, B, _cut(net), u, Ts)


def margins(omega: Any, response: Any) -> dict[str, float]:
    """Gain and phase margins of a loop from its response ``L(jω)`` on a frequency grid
    (increasing ``ω`` [rad/s]), as python-control's ``stability_margins`` defines them:
    the smallest of each over every crossover, interpolated on the grid.

    Returns ``gm`` (a factor; ``inf`` without a phase crossover), ``pm`` [deg] (``inf``
    without a gain crossover), ``w_pc``, ``w_gc`` [rad/s] (NaN: none) and ``sm`` (the
    smallest ``|1 + L|`` on the grid).

    >>> import control
    >>> w = np.logspace(-2, 2, 4000)
    >>> m = margins(w, control.tf([4.0], [1.0, 2.0, 1.0, 0.0])(1j * w))
    >>> round(m["gm"], 2), round(m["pm"], 1)
    (0.5, -18.1)
    """
    w = np.asarray(omega, float)
    g = np.asarray(response, complex)
    mag = np.abs(g)
    ph = phase_deg(g)
    out = {"gm": math.inf, "pm": math.inf, "w_pc": math.nan, "w_gc": math.nan}
    lm = np.log(np.maximum(mag, 1e-300))
    for i in np.nonzero(np.sign(lm[:-1]) * np.sign(lm[1:]) < 0)[0]:
        t = lm[i] / (lm[i] - lm[i + 1])
        p = ph[i] + t * (ph[i + 1] - ph[i])
        pm = (p + 180.0) % 360.0
        pm = pm - 360.0 if pm > 180.0 else pm
        if abs(pm) < abs(out["pm"]):
            out["pm"], out["w_gc"] = float(pm), float(w[i] + t * (w[i + 1] - w[i]))
    k = np.floor((ph + 180.0) / 360.0)  # phase = -180 + 360 k at a crossing
    for i in np.nonzero(k[:-1] != k[1:])[0]:
        target = -180.0 + 360.0 * max(k[i], k[i + 1])
        t = (target - ph[i]) / (ph[i + 1] - ph[i])
        m = math.exp(lm[i] + t * (lm[i + 1] - lm[i]))
        gm = 1.0 / m
        if not math.isfinite(out["gm"]) or abs(math.log(gm)) < abs(math.log(out["gm"])):
            out["gm"], out["w_pc"] = float(gm), float(w[i] + t * (w[i + 1] - w[i]))
    out["sm"] = float(np.min(np.abs(1.0 + g))) if g.size else math.nan
    return out


#: at most this many vertices (2^6: six uncertain coefficients)
MAX_VERTICES = 64


def interval_vertices(num: Any, den: Any, interval: Any) -> list[tuple[str, Any]]:
    """The plants ``num / den_v`` at the corners of the box where each non-zero
    coefficient of ``den`` lies in ``(lo, hi)`` times its nominal value, each with a
    label (``"den × (0.8, 1.2)"``: the factor of each non-zero coefficient).

    >>> [k for k, _ in interval_vertices([1.0], [2.3, 0.01, 0.0], (0.8, 1.2))]
    ['den × (0.8, 0.8)', 'den × (0.8, 1.2)', 'den × (1.2, 0.8)', 'den × (1.2, 1.2)']
    """
    import control

    lo, hi = (float(x) for x in interval)
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo <= hi):
        raise ParameterError("interval", interval, "factors 0 < lo <= hi")
    num = [float(x) for x in num]
    den = [float(x) for x in den]
    idx = [i for i, d in enumerate(den) if d != 0.0]
    if lo == hi or not idx:
        return []
    if 2 ** len(idx) > MAX_VERTICES:
        raise ParameterError(
            "Pn denominator", den, f"at most {int(math.log2(MAX_VERTICES))} non-zero coefficients"
        )
    out = []
    for combo in itertools.product((lo, hi), repeat=len(idx)):
        d = list(den)
        for i, k in zip(idx, combo):
            d[i] = den[i] * k
        label = "den × (" + ", ".join(f"{k:g}" for k in combo) + ")"
        out.append((label, control.tf(num, d)))
    return out
