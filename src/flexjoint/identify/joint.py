"""Joint stiffness ``K`` and damping ``D`` (Spong's ``tau_s = K (theta - q) + D (dtheta -
dq)``) from motor angle, link angle and joint torque.

With ``tau_s`` logged, filtered least squares on the joint-torque equation itself:
``F tau_s = K F (theta - q) + D s F (theta - q) + c`` (``c`` a JTS offset).  The
stiffness is determined by any deflection; the damping only where the deflection
*rate* is large, i.e. at the joint resonance: excite around it (a chirp or a multisine
through the resonance), or ``D`` is reported as not determined.

Without ``tau_s`` the joint torque is read from the link's acceleration,
``J s^2 q = K (theta - q) + D s (theta - q)``, with the link inertia ``J`` given (a free
link: no gravity, no link friction).

The joint resonance (the peak of the link/motor response ``q/theta``, at
``sqrt(K/J)``) is reported when ``q`` is logged.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from flexjoint.errors import ParameterError

from .data import MeasuredData, smooth_correction
from .estimators import Fit, svf_filtered
from .frequency import frequency_response
from .numerics import lstsq
from .result import Identification
from .stats import (
    QUANT_SEED,
    Z95,
    condition,
    determinedness,
    hac_covariance,
    quantisation_bias,
    resolution,
)

__all__ = ["identify_joint"]


def _fls(
    parts: list[tuple[np.ndarray, list[np.ndarray]]], names: tuple, drop: int, notes
) -> tuple[Fit, np.ndarray]:
    """The fit over the ``(target, regressors)`` of each stretch of the log (each
    filtered from rest, its first ``drop`` rows left out) and its information matrix
    ``X'X``."""
    X = np.vstack([np.column_stack(regs)[drop:] for _t, regs in parts])
    Y = np.concatenate([target[drop:] for target, _r in parts])
    p, H = lstsq(X, Y)
    e = Y - np.einsum("ij,j->i", X, p)
    cov = hac_covariance(X, e, H)
    rms = math.sqrt(float(np.einsum("i,i", e, e)) / e.size)
    return Fit("fls", names, p, cov, rms, int(e.size), condition(H), tuple(notes)), H


def _quantisation_bias(
    fit: Fit, H: np.ndarray, n: int, quanta, J: float | None, svf
) -> tuple[float, float]:
    """``(|bias K|, |bias D|)``: the errors-in-variables bias of the filtered least
    squares from the encoders' quantisation, ``b = H^-1 (N' n_y - N' N p)``, with ``N``
    the regressor columns and ``n_y`` the target built from uniform quantisation errors
    (+-q/2, white) of ``theta`` and ``q`` through the same filters, ``H`` the fit's
    information matrix.  Measured on the independent joint generator it predicts the
    bias within 10 % (2^12..2^14 counts)."""
    order, lam, Ts, drop = svf
    q_th, q_q = quanta
    if q_th <= 0.0 and q_q <= 0.0:
        return (0.0, 0.0)
    rng = np.random.default_rng(QUANT_SEED)
    e_th = rng.uniform(-0.5, 0.5, n) * q_th
    e_q = rng.uniform(-0.5, 0.5, n) * q_q
    nd = svf_filtered(smooth_correction(e_th - e_q), {0, 1}, order, lam, Ts, "foh")
    N = np.column_stack([nd[0], nd[1], np.zeros(n)])[drop:]
    if J is None:
        ny = np.zeros(N.shape[0])
    else:  # the target J q'' carries the link encoder's error too
        ny = J * svf_filtered(smooth_correction(e_q), {2}, order, lam, Ts, "foh")[2][drop:]
    b = quantisation_bias(H, fit.p, N, ny)
    return (abs(float(b[0])), abs(float(b[1])))


def identify_joint(
    data: MeasuredData,
    lam_hz: float | None = None,
    link_inertia: float | None = None,
    B: float | None = None,
    stretches: Sequence[MeasuredData] = (),
) -> Identification:
    """Estimate ``K`` [Nm/rad] and ``D`` [Nm s/rad] (see the module docstring).

    Parameters
    ----------
    data : a log with ``theta`` and ``q``, and preferably ``tau_s``
    lam_hz : state-variable filter bandwidth [Hz] (default: 1.5 x the joint resonance,
        at most a fifth of the sampling rate)
    link_inertia : the link inertia J [kg m^2], needed without ``tau_s``
    B : the motor inertia [kg m^2] (e.g. from the motor model), for the Drive object
    stretches : other stretches of the same log (between its gaps, evenly sampled at
        ``data.Ts``): the fit uses them with ``data``, each filtered from rest (its own
        initial conditions); the resonance and the filter come from ``data``
    """
    from flexjoint.models.drive import Drive

    if data.q is None:
        raise ParameterError(
            f"{data.source}: column 'q'",
            "no link angle",
            "a link encoder column q for the joint model (and tau_s if there is a JTS)",
        )
    Ts = data.Ts
    warnings: list[str] = []
    fr = frequency_response(data.theta, data.q, Ts)
    ok = fr.coherence > 0.5
    f_res = math.nan
    if ok.any():
        mag = np.where(ok, np.abs(fr.G), 0.0)
        i = int(np.argmax(mag))
        if mag[i] > 1.5 and 0 < i < mag.size - 1:
            f_res = float(fr.f[i])
    if lam_hz is None:
        base = f_res if math.isfinite(f_res) else 0.05 / Ts
        lam_hz = float(min(1.5 * base, 0.2 / Ts))
    lam = 2 * math.pi * lam_hz
    order = 3
    drop = int(math.ceil((order + 8.0) / (lam * Ts)))
    parts = [d for d in (data, *stretches) if len(d) > drop + 16]
    if stretches and data.tau_s is None and link_inertia is None:
        parts = [data]  # the error below names the missing column

    def regressors(d: MeasuredData) -> list[np.ndarray]:
        assert d.q is not None  # every stretch of a log with a q column has one
        dfl = svf_filtered(smooth_correction(d.theta - d.q), {0, 1}, order, lam, Ts, "foh")
        one = svf_filtered(np.ones_like(d.theta), {0}, order, lam, Ts, "zoh")[0]
        return [dfl[0], dfl[1], one]

    notes = [f"state-variable filter {lam_hz:.3g} Hz, order {order}"]
    if len(parts) > 1:
        notes.append(f"{len(parts)} stretches between gaps, each filtered from rest")
    info: dict[str, Any] = {"Ts": Ts, "samples": len(data), "svf_hz": lam_hz}
    if len(parts) > 1:
        info["stretches"] = len(parts)
        info["samples_fls"] = sum(len(d) - drop for d in parts)
    if math.isfinite(f_res):
        info["resonance_hz"] = f_res
    if data.tau_s is not None:

        def torque(d: MeasuredData) -> np.ndarray:
            assert d.tau_s is not None
            return svf_filtered(smooth_correction(d.tau_s), {0}, order, lam, Ts, "foh")[0]

        fit, H = _fls(
            [(torque(d), regressors(d)) for d in parts], ("K", "D", "offset"), drop, notes
        )
        info["method"] = "joint-torque equation (tau_s logged)"
        K, D = float(fit.p[0]), float(fit.p[1])
        cov = fit.cov[:2, :2]
    else:
        if link_inertia is None:
            raise ParameterError(
                f"{data.source}: column 'tau_s'",
                "no joint torque",
                "a tau_s column, or the link inertia (link_inertia=, --link-inertia) to "
                "read the joint torque from the link's acceleration",
            )
        J = float(link_inertia)
        warnings.append(
            f"no tau_s column: the joint torque is read as J q'' with J = {J:.4g} kg m^2 "
            "(a free link; gravity or link friction bias K and D)"
        )

        def link(d: MeasuredData) -> np.ndarray:
            assert d.q is not None
            return J * svf_filtered(smooth_correction(d.q), {2}, order, lam, Ts, "foh")[2]

        fit, H = _fls([(link(d), regressors(d)) for d in parts], ("K", "D", "offset"), drop, notes)
        info["method"] = "link equation J q'' = K (theta - q) + D (dtheta - dq) (no tau_s)"
        info["J"] = J
        K, D = float(fit.p[0]), float(fit.p[1])
        cov = fit.cov[:2, :2]
    std = np.sqrt(np.clip(np.diag(cov), 0, np.inf))
    # the encoders' quantisation biases K and D (errors in the deflection): bound it
    quanta = (resolution(data.theta), resolution(data.q))
    J_q = None if data.tau_s is not None else float(link_inertia)  # type: ignore[arg-type]
    # over the rows of all stretches: one noise record of their total length (the bias
    # is a sum over the rows; the extra transients of the stretches are negligible)
    n_all = sum(len(d) for d in parts) - drop * (len(parts) - 1)
    sysb = _quantisation_bias(fit, H, n_all, quanta, J_q, (order, lam, Ts, drop))
    info["quantum_rad"] = {"theta": quanta[0], "q": quanta[1]}
    info["systematic"] = {"K": sysb[0], "D": sysb[1]}
    notes.append(
        f"intervals include the encoders' quantisation bias bound (K +-{sysb[0]:.3g}, "
        f"D +-{sysb[1]:.3g})"
    )
    bad = determinedness(fit, ("K", "D"))
    if not math.isfinite(f_res) and "D" not in bad:
        warnings.append("no joint resonance in the data: D rests on off-resonance deflection rates")
    if "D" in bad and D < 0:
        bad["D"] = bad["D"] + "; negative"
    for k, why in bad.items():
        warnings.append(f"{k}: not determined by the data ({why})")
        if k == "D":
            warnings.append(
                "D needs the joint resonance excited (a chirp or multisine through "
                + (f"{f_res:.3g} Hz" if math.isfinite(f_res) else "the joint mode")
                + ")"
            )
    est = {"K": math.nan if "K" in bad else K, "D": math.nan if "D" in bad else D}
    half = (Z95 * std[0] + sysb[0], Z95 * std[1] + sysb[1])
    ci = {"K": (K - half[0], K + half[0]), "D": (D - half[1], D + half[1])}
    objects: dict[str, Any] = {}
    if "K" not in bad:
        if B is not None and B > 0:
            objects["drive"] = Drive(B=B, K=K, D=max(D, 0.0) if "D" not in bad else 0.0)
    plots = {"joint_response": fr}
    return Identification(
        "joint",
        est,
        ci,
        warnings,
        objects,
        {"fls": fit},
        info,
        plots,
        toml_table="drive",
    )
