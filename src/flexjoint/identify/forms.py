"""Model forms of the nominal plant, linear in their parameters in equation-error form.

Each form is a continuous transfer function ``P(s) = N(s) / D(s)`` from the input ``w``
to the output ``y`` whose equation ``D(s) y = N(s) w`` reads
``sum_j p_j R_j = T`` with regressors ``R_j`` and target ``T`` built from
derivatives ``s^k y`` and ``s^k w``:

================  =========================  ===========================================
form              P(s)                        equation error
================  =========================  ===========================================
``motor``         ``1 / (Bn s^2 + Dn s)``     ``Bn s^2 y + Dn s y = w`` (Kim & Chung)
``stick``         ``b / (s^2 - a)``           ``s^2 y = b w + a y`` (Lee & Jung)
``tf`` (m, n)     ``(b_m s^m + ... + b_0) /   ``s^n y = -sum a_k s^k y + sum b_k s^k w``
                  (s^n + ... + a_0)``
================  =========================  ===========================================

For ``motor`` the input is ``w = u - tau_s`` (the motor torque less the measured joint
torque: the motor side of Kim & Chung's nominal model), otherwise ``w = u``.

A form's model is evaluated here too: its exact ZOH equivalent (:func:`zoh_model`, the
design layer's discretisation), its frequency response, its output for a held input with
fitted initial conditions (:func:`simulate_output`) and its stability.

Examples
--------
>>> f = form("stick")
>>> f.params, f.tf([0.095, 5.57])
(('b', 'a'), ([0.095], [1.0, 0.0, -5.57]))
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexjoint.errors import ParameterError, check_choice

from .numerics import discrete_tf, orthonormal

__all__ = [
    "Form",
    "form",
    "FORMS",
    "zoh_model",
    "model_response",
    "simulate_output",
    "is_stable_form",
]

#: the model forms of the ``--model`` option that are transfer functions
FORMS = ("motor", "stick", "tf")

Term = tuple[str, int, float]  # (side "y" | "w", power of s, coefficient)


@dataclass(frozen=True)
class Form:
    """A transfer-function model form (see the module docstring).

    Attributes
    ----------
    name : ``"motor"``, ``"stick"`` or ``"tf"``
    params : parameter names, in the order of the parameter vector
    num_order, den_order : orders of N and D
    """

    name: str
    params: tuple[str, ...]
    num_order: int
    den_order: int

    def tf(self, p) -> tuple[list[float], list[float]]:
        """``(num, den)`` of ``P(s)``, highest power first."""
        p = [float(x) for x in p]
        if self.name == "motor":
            return [1.0], [p[0], p[1], 0.0]
        if self.name == "stick":
            return [p[0]], [1.0, 0.0, -p[1]]
        n, m = self.den_order, self.num_order
        den = [1.0] + p[:n]  # a_{n-1} .. a_0
        num = p[n : n + m + 1]  # b_m .. b_0
        return num, den

    def from_tf(self, num, den) -> list[float]:
        """The parameters of a ``(num, den)`` of this form (den normalised as the form
        needs)."""
        num = [float(x) for x in num]
        den = [float(x) for x in den]
        if self.name == "motor":
            s = num[-1]
            return [den[-3] / s, den[-2] / s]
        if self.name == "stick":
            return [num[-1] / den[0], -den[-1] / den[0]]
        lead = den[0]
        a = [x / lead for x in den[1:]]
        b = [x / lead for x in num]
        b = [0.0] * (self.num_order + 1 - len(b)) + b
        return a + b

    def equation(self) -> tuple[list[Term], list[list[Term]]]:
        """``(target, regressors)``: ``sum_j p_j R_j = T`` (see the module docstring)."""
        if self.name == "motor":
            return [("w", 0, 1.0)], [[("y", 2, 1.0)], [("y", 1, 1.0)]]
        if self.name == "stick":
            return [("y", 2, 1.0)], [[("w", 0, 1.0)], [("y", 0, 1.0)]]
        n, m = self.den_order, self.num_order
        regs = [[("y", k, -1.0)] for k in range(n - 1, -1, -1)]
        regs += [[("w", k, 1.0)] for k in range(m, -1, -1)]
        return [("y", n, 1.0)], regs

    @property
    def input_name(self) -> str:
        return "u - tau_s" if self.name == "motor" else "u"


def form(name: str, num_order: int | None = None, den_order: int | None = None) -> Form:
    """The form ``name`` (``"motor"``, ``"stick"``, or ``"tf"`` with the orders of the
    numerator and the (monic) denominator, ``0 <= num_order < den_order``)."""
    check_choice("model", name, FORMS)
    if name == "motor":
        return Form("motor", ("Bn", "Dn"), 0, 2)
    if name == "stick":
        return Form("stick", ("b", "a"), 0, 2)
    if not isinstance(den_order, int) or not 1 <= den_order <= 8:
        raise ParameterError("den_order", den_order, "an integer 1..8")
    if not isinstance(num_order, int) or not 0 <= num_order < den_order:
        raise ParameterError("num_order", num_order, f"an integer 0..{den_order - 1} (proper)")
    names = tuple(f"a{k}" for k in range(den_order - 1, -1, -1))
    names += tuple(f"b{k}" for k in range(num_order, -1, -1))
    return Form("tf", names, num_order, den_order)


# --------------------------------------------------------------------------- model evaluation
def zoh_model(f: Form, p, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """``(numd, dend)`` of the ZOH equivalent of ``P(s)`` (powers of ``z^-1``)."""
    num, den = f.tf(p)
    return discrete_tf(num, den, Ts, "zoh")


def model_response(f: Form, p, omega: np.ndarray, Ts: float) -> np.ndarray:
    """The ZOH model's frequency response at ``omega`` [rad/s]."""
    numd, dend = zoh_model(f, p, Ts)
    zi = np.exp(-1j * omega * Ts)  # z^-1
    return np.polyval(numd[::-1], zi) / np.polyval(dend[::-1], zi)


def free_response_basis(dend: np.ndarray, numd: np.ndarray, N: int, offset: bool) -> np.ndarray:
    """Orthonormal basis of the free responses (every initial condition) and, with
    ``offset``, of the response to a constant input."""
    from scipy.signal import lfilter

    n = len(dend) - 1
    imp = np.zeros(N)
    imp[0] = 1.0
    h = lfilter([1.0], dend, imp)
    cols = [np.r_[np.zeros(i), h[: N - i]] for i in range(n)]
    if offset:
        cols.append(lfilter(numd, dend, np.ones(N)))
    return orthonormal(np.column_stack(cols))


def project_out(Q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """``r`` less its projection on the orthonormal columns of ``Q``."""
    return r - np.einsum("ij,j->i", Q, np.einsum("ji,j->i", Q, r))


def simulate_output(
    f: Form, p, w: np.ndarray, y: np.ndarray, Ts: float, offset: bool = True
) -> np.ndarray:
    """The model's output for the held input ``w``, with the initial conditions (and an
    input offset) fitted to ``y`` by least squares."""
    from scipy.signal import lfilter

    numd, dend = zoh_model(f, p, Ts)
    yh = lfilter(numd, dend, w)
    Q = free_response_basis(dend, numd, w.size, offset)
    return y - project_out(Q, y - yh)


def is_stable_form(f: Form, p) -> bool:
    """No pole of ``P(s)`` in the open right half plane (integrators allowed)."""
    _, den = f.tf(p)
    r = np.roots(np.trim_zeros(np.asarray(den, float), "f"))
    if r.size == 0:
        return True
    return bool(np.all(r.real <= 1e-9 * max(1.0, float(np.max(np.abs(r))))))
