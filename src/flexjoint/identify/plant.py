"""Identify a nominal plant (``motor``, ``stick`` or a general ``tf``) from a log.

:func:`identify_plant` runs, on the same aligned data:

1. the measurement delay: the integer delay (0..``max_delay`` samples) whose filtered
   least-squares residual is smallest (or the given ``delay``);
2. the frequency response with coherence (H1, or the closed-loop estimator
   ``S_ry / S_rw`` when the log has the excitation ``r``);
3. filtered least squares (the reported estimate: its equation error carries the JTS
   noise of ``w = u - tau_s`` as a white error, and it needs no stable simulation); for
   the motor model also refined instrumental variables (the same regressors instrumented
   by the model simulated from ``w``), reported instead when least squares differs from
   them by more than :data:`IV_SWITCH` of its interval: a coarsely quantised angle under
   a feedback controller biases least squares (the error is in its regressors and, via
   the controller, in ``u``), not the instruments;
4. output error (stable and integrating plants) and the frequency-domain fit, as
   cross-checks, with their own intervals;
5. a validation: the model fitted on the first 70 % of the record, simulated on the
   held-out 30 % (initial conditions fitted), as a fit %.  An unstable plant cannot be
   simulated open loop for long: it is compared over windows of two of its time
   constants instead.

A parameter the data cannot determine (a relative 95 % half-width above 50 %, or a
singular information matrix) is reported as ``nan`` with a warning.

**Data for an unstable plant** (Lee & Jung's stick): a real rig cannot run it open
loop; it runs a stabilising controller and adds the excitation ``r`` to the command.
Log ``u`` (the whole command), the measured angle and ``r``: the fits use ``u`` as the
input (the direct method) and the frequency response uses ``r`` as the instrument.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from flexjoint.errors import ParameterError

from .data import Channels, MeasuredData, align, check_latency, latency_rows, split_latency
from .estimators import (
    Fit,
    fit_fls,
    fit_fls_stretches,
    fit_frequency,
    fit_iv_stretches,
    fit_oe,
    fls_transient,
)
from .forms import Form, form, is_stable_form, simulate_output
from .frequency import FrequencyResponse, find_period, frequency_response, periodic_response
from .result import Identification
from .stats import Z95, determinedness, fit_percent, resolution

__all__ = ["identify_plant", "channels_for", "COHERENCE_MIN"]

#: coherence below which a frequency counts as not excited
COHERENCE_MIN = 0.6


def channels_for(
    data: MeasuredData,
    f: Form,
    delay: int,
    output: str | None = None,
    shift: float = 0.0,
    tau_lag: float = 0.0,
) -> tuple[Channels, str]:
    """Aligned channels of ``data`` for form ``f`` (output ``theta`` for ``motor``, ``q``
    if logged else ``theta`` for ``stick``): the measurements taken ``delay`` samples
    late (negative: early, the bound's refits), the command acting ``shift`` seconds
    after each sample, the joint torque ``tau_lag`` samples later than the angle
    (:func:`~flexjoint.identify.data.align`)."""
    out = output or ("q" if f.name == "stick" and data.q is not None else "theta")
    if out not in ("theta", "q"):
        raise ParameterError("output", out, "'theta' or 'q'")
    y = getattr(data, out)
    if y is None:
        raise ParameterError("output", out, f"a column the data has (no {out!r} column)")
    tau = data.tau_s if f.name == "motor" else None
    u, r, d = data.u, data.r, int(delay)
    if d < 0:  # the measurement of row k was taken after the command of row k - d
        u, r, d = u[-d:], (None if r is None else r[-d:]), 0
    ch = align(u, y, data.Ts, d, tau_s=tau, r=r, shift=shift, tau_lag=tau_lag)
    return ch, out


def timing_uncertainty(data: MeasuredData) -> float:
    """How far the measurements may sit in time from where the fit puts them [s] when
    no latency is stated: half a sample (the delay is a whole number of samples; a
    sensor's latency within the tick is not known) plus the RMS jitter of the stamps
    before any resampling (a stamp is when a sample was written, not when the encoder
    latched it; not counted for a log resampled across gaps, whose steps include the
    gaps)."""
    st = data.meta.get("resampled") or data.stamp_stats()
    jitter = float(st["jitter_rms_s"]) if not st["gaps"] else 0.0
    return 0.5 * data.Ts + jitter


#: the JTS's timing against the encoder searched over this many samples either way, in
#: half samples (then refined to 0.05 samples by a parabola through the smallest three)
TAU_LAG_RANGE = 3.0


def _choose_tau_lag(data, f, d, output, lam, shift) -> float:
    """The joint torque sensor's timing against the angle [samples]: the lag of
    ``tau_s`` (0 = logged with the angle's delay) whose filtered least-squares
    equation error is smallest.  A torque sensor is read on its own path (an ADC, a
    filter, another bus): on the independent generator ``tests/identify/fj_motor_rig.py``
    it is 1.5 samples ahead of the angle (not delayed, and the load held over each
    tick), which biased Dn by -11 % and Bn by +0.1 % when taken as 0."""
    lags = np.arange(-TAU_LAG_RANGE, TAU_LAG_RANGE + 0.25, 0.5)
    cost = []
    for lag in lags:
        ch, _ = channels_for(data, f, d, output, shift, float(lag))
        cost.append(fit_fls(ch, f, lam, covariance=False).rms ** 2)
    i = int(np.argmin(cost))
    lag = float(lags[i])
    if 0 < i < lags.size - 1:
        c0, c1, c2 = cost[i - 1], cost[i], cost[i + 1]
        curv = c0 - 2.0 * c1 + c2
        if curv > 0:
            lag += float(np.clip(0.25 * (c0 - c2) / curv, -0.25, 0.25))
    return round(round(lag / 0.05) * 0.05, 2) + 0.0


def _timing_bound(
    data, stretches, f, output, lam, latency, tau_lag, delta, p0, iv: bool = False
) -> np.ndarray:
    """The change of each parameter when the whole fit (filtered least squares, or with
    ``iv`` the instrumental variables) is repeated with the command moved by ``delta``
    seconds against the measurements, either way (the larger change): the timing bound
    of the intervals."""
    out = np.zeros(len(p0))
    for sgn in (1.0, -1.0):
        d, shift = split_latency(latency + sgn * delta, data.Ts)
        chs = [channels_for(x, f, d, output, shift, tau_lag)[0] for x in (data, *stretches)]
        try:
            if iv:
                fit = _fit_iv(data, chs, f, d, shift, tau_lag, lam, p0, covariance=False)
            else:
                fit = fit_fls_stretches(chs, f, lam, covariance=False)
        except ParameterError:
            return np.full(len(p0), math.inf)
        out = np.maximum(out, np.abs(fit.p - p0))
    return out


def _noise_impulse(data, f: Form, d: int, shift: float, tau_lag: float, lam: float) -> Channels:
    """The aligned channels of a unit impulse in ``tau_s`` (all else zero), placed after
    the state-variable filter's transient, with room for its response to decay: what
    the torque sensor's white noise does to the input ``w`` of the fits."""
    drop = fls_transient(f, lam, data.Ts)
    m = drop + 16
    n = m + max(2000, int(60.0 / (lam * data.Ts)))
    imp = np.zeros(n)
    imp[m] = 1.0
    z = np.zeros(n)
    return align(z, z, data.Ts, d, tau_s=imp, shift=shift, tau_lag=tau_lag)


#: the motor model reports the instrumental variables when filtered least squares
#: differs from them by more than this fraction of its statistical 95 % half-width in
#: Bn or Dn (its bias then shifts its interval by that much; below, least squares,
#: the more efficient fit, is reported unchanged)
IV_SWITCH = 0.25


def _fit_iv(data, chs, f, d, shift, tau_lag, lam, p0, covariance: bool = True) -> Fit:
    """The motor model's refined instrumental variables over the aligned stretches
    ``chs``, the torque sensor's white noise (:func:`input_noise`) accounted for."""
    noise = None
    if data.tau_s is not None:
        sigma = input_noise(data.tau_s)
        if sigma > 0.0:
            noise = (_noise_impulse(data, f, d, shift, tau_lag, lam), sigma)
    return fit_iv_stretches(chs, f, lam, p0, noise=noise, covariance=covariance)


def _coef_scales(f: Form, p) -> dict[str, float]:
    """For a general tf: the size of each coefficient in a polynomial whose roots have
    the magnitude of the identified ones (``rho^(n-k)`` for ``a_k``)."""
    if f.name != "tf":
        return {}
    n, m = f.den_order, f.num_order
    a = np.abs(np.asarray(p[:n], float))
    b = np.abs(np.asarray(p[n : n + m + 1], float))
    rho = max(float(a[-1]) ** (1.0 / n), 1e-12) if a.size else 1.0
    out = {f.params[i]: rho ** (i + 1) for i in range(n)}
    bmax = [float(np.max(b * rho ** (np.arange(m, -1, -1) - k))) for k in range(m, -1, -1)]
    out.update({f.params[n + i]: v for i, v in enumerate(bmax)})
    return out


def _svf_bandwidth(fr: FrequencyResponse, Ts: float, lam_hz: float | None) -> tuple[float, str]:
    if lam_hz is not None:
        return 2 * math.pi * float(lam_hz), "given"
    ok = fr.coherence >= 0.8
    f_hi = float(fr.f[ok].max()) if ok.any() else 0.01 / Ts
    f_lo = float(fr.f[ok].min()) if ok.any() else fr.f[0]
    f = float(np.clip(min(f_hi, 0.01 / Ts), 5.0 * f_lo, 0.05 / Ts))
    return 2 * math.pi * f, "from the coherent band"


def _response(ch: Channels, Ts: float) -> FrequencyResponse:
    """The periodic (leakage-free) response when the excitation ``r`` is periodic, else
    Welch's (closed-loop estimator with ``r``, else H1)."""
    if ch.r is not None:
        P = find_period(ch.r)
        if P is not None:
            fr = periodic_response(ch.w, ch.y, ch.r, Ts, P)
            if fr is not None:
                return fr
    return frequency_response(ch.w, ch.y, Ts, r=ch.r)


#: the output-error cross-check blames a noisy input when the input noise's open-loop
#: response reaches this fraction of the output's variation
NOISY_INPUT = 0.05


def input_noise(x: np.ndarray) -> float:
    """The white-noise level of a measured signal [its unit, RMS] from its third
    differences (robust: the median absolute deviation; a smooth signal's third
    difference is ``(omega Ts)^3`` of it, white noise's ``sqrt(20)`` of it)."""
    d3 = np.diff(np.asarray(x, float), 3)
    if d3.size < 16:
        return 0.0
    return float(1.4826 * np.median(np.abs(d3 - np.median(d3))) / math.sqrt(20.0))


def _noisy_input(data, f: Form, ch: Channels, p) -> tuple[float, float] | None:
    """``(noise, share)`` when the motor model's input ``u - tau_s`` carries the joint
    torque sensor's noise at a level whose open-loop response through the identified
    model (initial conditions and offset projected out, as output error does) is at
    least :data:`NOISY_INPUT` of the output's variation; else None."""
    if f.name != "motor" or data.tau_s is None:
        return None
    sigma = input_noise(data.tau_s)
    if sigma <= 0.0:
        return None
    rng = np.random.default_rng(0)
    noise = sigma * rng.standard_normal(len(ch))
    try:
        yn = simulate_output(f, p, noise, np.zeros(len(ch)), ch.Ts)
    except (ValueError, np.linalg.LinAlgError):
        return None
    spread = float(np.std(ch.y))
    share = float(np.sqrt(np.mean(yn * yn))) / spread if spread > 0 else 0.0
    return (sigma, share) if share >= NOISY_INPUT else None


#: below this RMS step of the angle a tick, in quanta, the motor model warns that a
#: feedback controller on the quantised angle biases Bn and Dn beyond their intervals
COARSE_STEP = 0.6


def coarse_angle_warning(theta: np.ndarray, name: str = "theta", params: str = "Bn and Dn") -> str:
    """The warning of the motor model when the angle moves by less than
    :data:`COARSE_STEP` of its quantum in a typical tick (RMS), else ``""``.

    Under a feedback controller on that angle the quantisation error lies in the band
    of the excitation (a slow sawtooth, correlated with the motion, not white noise),
    and it enters the command ``u`` too: an error in the regressors that no filter
    separates from the motion, which least squares' intervals count as noise.  Measured
    on the independent generator ``tests/identify/fj_motor_rig.py`` (a PD on the angle,
    Bn = 0.8): 0.34 quanta a tick (2^12 counts) biased least squares' Bn by -1.0 %
    against an interval of +-0.4 %, 0.17 (2^10) by -31 %.  The instrumental variables
    remove this bias (``tests/identify/test_plant_quantisation.py``); the warning is
    given only when they cannot be computed."""
    q = resolution(theta)
    if not q > 0 or theta.size < 3:
        return ""
    step = float(np.sqrt(np.mean(np.diff(theta) ** 2)))
    if step >= COARSE_STEP * q:
        return ""
    return (
        f"{name} moves by {step / q:.2f} of its quantum ({q:.3g} rad) a tick (RMS): if a "
        "feedback controller acts on this angle, its quantisation enters u as well and "
        f"biases {params} beyond their intervals, which count it as noise only (on the "
        "independent test generator, a PD at 0.34 quanta a tick: Bn -1 % against "
        "+-0.4 %; at 0.17: -31 %); log the angle with a finer encoder or excite faster"
    )


def _choose_delay(data, f, output, lam, max_delay):
    best = None
    for d in range(max_delay + 1):
        ch, _ = channels_for(data, f, d, output)
        fit = fit_fls(ch, f, lam)
        if best is None or fit.rms < best[1].rms:
            best = (d, fit, ch)
    assert best is not None
    return best


def identify_plant(
    data: MeasuredData,
    model: str = "motor",
    num_order: int | None = None,
    den_order: int | None = None,
    output: str | None = None,
    delay: int | None = None,
    max_delay: int = 3,
    lam_hz: float | None = None,
    validate: float = 0.3,
    oe: bool = True,
    stretches: Sequence[MeasuredData] = (),
    latency_s: float | None = None,
    latency_tol_s: float | None = None,
) -> Identification:
    """Identify ``P(s)`` of ``model`` (see :mod:`flexjoint.identify.forms`) from ``data``.

    Parameters
    ----------
    data : a validated log
    model : ``"motor"`` (Kim & Chung ``1/(Bn s^2 + Dn s)``, input ``u - tau_s``),
        ``"stick"`` (Lee & Jung ``b/(s^2 - a)``), ``"tf"`` (orders ``num_order``,
        ``den_order``)
    output : ``"theta"`` or ``"q"`` (default: see :func:`channels_for`)
    delay : measurement delay [samples] (default: estimated, 0..``max_delay``)
    lam_hz : state-variable filter bandwidth [Hz] (default: from the coherent band)
    validate : fraction of the record held out for the validation (0: none)
    oe : also run the output-error fit (stable and integrating plants)
    stretches : other stretches of the same log (between its gaps, evenly sampled at
        ``data.Ts``): the reported filtered least squares uses them with ``data``, each
        filtered from rest (its own initial conditions); the delay, the filter, the
        frequency response, the cross-checks and the validation come from ``data``
    latency_s : the known latency from the measurements to the command [s] (sub-tick
        allowed; replaces the delay search): the fits shift by it exactly
    latency_tol_s : how well ``latency_s`` is known [s] (default a tenth of a sample):
        the timing bound of the intervals; without ``latency_s`` the bound is half a
        sample plus the stamps' RMS jitter

    Returns
    -------
    Identification with the estimates of the filtered least-squares fit (of the
    instrumental variables for a motor whose angle's quantisation biases least squares:
    ``info["estimator"]``, ``info["quantisation"]``), ``objects["tf"]`` the nominal
    ``control.TransferFunction``, ``fits`` (``fls``, ``iv``, ``oe``, ``frequency``); the
    intervals carry the timing bound (``info["systematic"]``).
    """
    import control

    f = form(model, num_order, den_order)
    latency_s, latency_tol_s = check_latency(latency_s, latency_tol_s, data)
    warnings: list[str] = []
    if f.name == "motor" and data.tau_s is None:
        warnings.append(
            "no tau_s column: the motor model sees u alone, so the link's reaction is "
            "part of the plant (Bn includes the link inertia at low frequency)"
        )
    # 1. frequency response on the undelayed alignment, for the filter bandwidth
    ch0, out = channels_for(data, f, 0, output)
    fr0 = _response(ch0, data.Ts)
    lam, lam_src = _svf_bandwidth(fr0, data.Ts, lam_hz)
    shift = 0.0
    if latency_s is not None:
        d, shift = latency_rows(latency_s, data.Ts, delay)
        delay_note = f"latency {latency_s:g} s (given: {d} samples + {shift:.6g} s)"
    elif delay is None:
        d, fls, ch = _choose_delay(data, f, output, lam, max_delay)
        delay_note = f"delay {d} samples (estimated: smallest equation error in 0..{max_delay})"
    else:
        d = int(delay)
        delay_note = f"delay {d} samples (given)"
    tau_lag = 0.0
    if f.name == "motor" and data.tau_s is not None:
        tau_lag = _choose_tau_lag(data, f, d, output, lam, shift)
    ch, _ = channels_for(data, f, d, output, shift, tau_lag)
    fls = fit_fls(ch, f, lam)
    others = [channels_for(s, f, d, output, shift, tau_lag)[0] for s in stretches]
    if stretches:
        fls = fit_fls_stretches([ch, *others], f, lam)
    fr = _response(ch, data.Ts)
    fits: dict[str, Fit] = {"fls": fls}
    # the motor model: refined instrumental variables, reported when filtered least
    # squares differs from them by more than IV_SWITCH of its interval (a quantised angle
    # under feedback biases least squares; the instruments, the model simulated from the
    # input, carry none of the angle's errors)
    reported = fls
    iv_failed = ""
    if f.name == "motor":
        try:
            iv = _fit_iv(data, [ch, *others], f, d, shift, tau_lag, lam, fls.p)
            fits["iv"] = iv
            npar = len(f.params)
            gap = np.abs(iv.p[:npar] - fls.p[:npar])
            if np.any(gap > IV_SWITCH * Z95 * fls.std[:npar]):
                reported = iv
        except ParameterError as e:
            iv_failed = str(e)
    band = fr.excited(COHERENCE_MIN) & (fr.f < 0.4 / data.Ts)
    med = float(np.median(fr.coherence[fr.f < 0.4 / data.Ts]))
    if band.sum() < max(8, 2 * len(f.params)):
        warnings.append(
            f"low coherence: {int(band.sum())} frequencies reach gamma^2 >= {COHERENCE_MIN} "
            f"(median {med:.2f}); the data do not excite the plant, no frequency-domain fit"
        )
    else:
        try:
            fits["frequency"] = fit_frequency(fr, f, fls.p, band)
        except (ValueError, np.linalg.LinAlgError) as e:
            warnings.append(f"frequency-domain fit failed: {e}")
        f_lo, f_hi = float(fr.f[band].min()), float(fr.f[band].max())
        if f_hi < 3.0 * f_lo:
            warnings.append(
                f"narrow excitation: coherence >= {COHERENCE_MIN} only in {f_lo:.3g}-{f_hi:.3g} Hz"
            )
    p = reported.p[: len(f.params)]
    stable = is_stable_form(f, p)
    if oe and stable:
        try:
            fits["oe"] = fit_oe(ch, f, p)
        except (ValueError, np.linalg.LinAlgError) as e:
            warnings.append(f"output-error fit failed: {e}")
    elif oe:
        fits_note = "output error skipped: the identified plant is unstable (closed-loop data)"
        fls = Fit(
            fls.method,
            fls.names,
            fls.p,
            fls.cov,
            fls.rms,
            fls.n,
            fls.cond,
            fls.notes + (fits_note,),
        )
        fits["fls"] = fls
        if reported.method == "fls":
            reported = fls
    if f.name == "motor" and iv_failed and (coarse := coarse_angle_warning(data.theta)):
        warnings.append(f"{coarse} (the instrumental variables failed: {iv_failed})")
    elif f.name != "motor" and (
        coarse := coarse_angle_warning(getattr(data, out), out, "the estimates")
    ):
        warnings.append(f"{coarse} (the {f.name} model has no instrumental-variables fit)")
    bad = determinedness(reported, f.params, _coef_scales(f, reported.p))
    for k, why in bad.items():
        warnings.append(f"{k}: not determined by the data ({why})")
    # the timing bound: the fit repeated with the command moved by the timing
    # uncertainty against the measurements (half a sample plus the stamps' jitter, or
    # the stated latency's tolerance), the larger change of each parameter
    latency = d * data.Ts + shift
    delta = timing_uncertainty(data) if latency_tol_s is None else float(latency_tol_s)
    npar = len(f.params)
    sysb = np.zeros(npar)
    if delta > 0:
        sysb = _timing_bound(
            data,
            stretches,
            f,
            output,
            lam,
            latency,
            tau_lag,
            delta,
            reported.p,
            reported.method == "iv",
        )
        sysb = sysb[:npar]
        if not np.all(np.isfinite(sysb)):  # the moved alignment leaves too few rows
            warnings.append(
                "timing bound not computed (too few samples): the intervals are statistical"
            )
            sysb = np.zeros(npar)
    rp = reported.p
    half = Z95 * reported.std[:npar] + sysb
    estimates = {k: (math.nan if k in bad else float(rp[i])) for i, k in enumerate(f.params)}
    cis = {k: (float(rp[i] - half[i]), float(rp[i] + half[i])) for i, k in enumerate(f.params)}
    big = [
        f"{k} +-{sysb[i]:.3g}"
        for i, k in enumerate(f.params)
        if k not in bad and sysb[i] > Z95 * float(reported.std[i])
    ]
    if big:
        how = (
            f"the stated latency's tolerance +-{1e3 * delta:.3g} ms"
            if latency_s is not None
            else f"a sensor latency unknown within +-{1e3 * delta:.3g} ms (half a sample "
            "plus the stamps' jitter; state it with --latency / latency_s= to narrow it)"
        )
        warnings.append(f"the intervals of {', '.join(big)} are mostly the timing bound: {how}")
    noisy = _noisy_input(data, f, ch, p) if "oe" in fits else None
    rname = "instrumental variables" if reported.method == "iv" else "filtered least squares"
    for name, other in fits.items():
        if name in ("fls", "iv"):
            continue
        for i, k in enumerate(f.params):
            if k in bad:
                continue
            diff = abs(float(other.p[i] - rp[i]))
            sd = math.hypot(float(other.std[i]), float(reported.std[i]))
            if diff > 3.0 * sd and diff > 0.02 * abs(float(rp[i])):
                why = "(model structure, or leakage in the frequency response?)"
                if name == "oe" and noisy is not None:
                    why = (
                        f"because the torque input u - tau_s is noisy (tau_s noise about "
                        f"{noisy[0]:.2g} Nm RMS; its open-loop response is {noisy[1]:.0%} of "
                        "the output's variation): output error takes the noise for a true "
                        f"input, the reported {rname} accounts for it"
                    )
                warnings.append(
                    f"{k}: the {name} fit ({other.p[i]:.5g}) disagrees with the reported "
                    f"{rname} ({rp[i]:.5g}) by more than 3 standard deviations {why}"
                )
    info: dict[str, Any] = {
        "Ts": data.Ts,
        "samples": len(data),
        **({"stretches": 1 + len(stretches), "samples_fls": fls.n} if stretches else {}),
        "delay_samples": d,
        "delay": delay_note,
        "latency_s": latency,
        **({"tau_s_lag_samples": tau_lag} if f.name == "motor" and data.tau_s is not None else {}),
        "systematic": {"timing_s": delta, **{k: float(sysb[i]) for i, k in enumerate(f.params)}},
        "input": f.input_name,
        "output": out,
        "svf_hz": lam / (2 * math.pi),
        "svf_source": lam_src,
        "frequency_estimator": fr.estimator,
        "stable": stable,
        "estimator": rname,
    }
    if "iv" in fits:
        q = resolution(data.theta)
        step = float(np.sqrt(np.mean(np.diff(data.theta) ** 2))) if data.theta.size > 1 else 0.0
        info["quantisation"] = {
            "quantum_rad": q,
            "step_quanta": step / q if q > 0 else math.inf,
            "fls_bias": {k: float(fls.p[i] - fits["iv"].p[i]) for i, k in enumerate(f.params)},
            "reported": rname,
        }
        if reported.method == "iv":
            gap = info["quantisation"]["fls_bias"]["Bn"]
            info["quantisation"]["note"] = (
                f"estimates from instrumental variables: theta moves by {step / q:.2f} of its "
                f"quantum a tick, and filtered least squares differs from them by Bn "
                f"{gap:+.3g} ({gap / rp[0]:+.2%}), more than {IV_SWITCH:g} of its interval "
                "(the angle's quantisation, fed back by a controller, biases least squares)"
            )
    if f.name == "tf":
        num, den = f.tf(fls.p)
        info["num"], info["den"] = num, den
    plots: dict[str, Any] = {"frequency_response": fr, "form": f, "p": p, "band": band}
    if validate > 0:
        v = _validate(data, f, (d, output, shift, tau_lag), lam, validate, stable)
        if v is not None:
            info["validation_fit_percent"] = v["fit_percent"]
            info["validation"] = v["how"]
            plots["validation"] = v
            if v["fit_percent"] < 50.0:
                warnings.append(
                    f"held-out validation fit {v['fit_percent']:.1f} % (below 50 %): the "
                    "model does not explain the data well"
                )
    num, den = f.tf([0.0 if math.isnan(x) else x for x in p])
    objects: dict[str, Any] = {"tf": control.tf(num, den)}
    if f.name == "stick":
        extra = {"Pn": {"num": num, "den": den}}
    else:
        extra = {}
    info["toml_extra"] = extra
    return Identification(
        f.name,
        estimates,
        cis,
        warnings,
        objects,
        fits,
        info,
        plots,
        toml_table="",
    )


def _validate(data, f, how, lam, fraction, stable) -> dict | None:
    est, held = data.split(1.0 - fraction)
    if len(held) < 256 or len(est) < 512:
        return None
    che, _ = channels_for(est, f, *how)
    chv, _ = channels_for(held, f, *how)
    try:
        fit = fit_fls(che, f, lam)
    except ParameterError:
        return None
    p = fit.p[: len(f.params)]
    t = held.t[: len(chv)]
    if stable:
        yh = simulate_output(f, p, chv.w, chv.y, data.Ts)
        how = "simulation on the held-out 30 % (initial conditions fitted)"
    else:
        _, den = f.tf(p)
        r = np.roots(den)
        tc = 1.0 / float(np.max(r.real))
        n_w = max(int(round(2 * tc / data.Ts)), 32)
        yh = np.empty_like(chv.y)
        for k0 in range(0, len(chv), n_w):
            k1 = min(k0 + n_w, len(chv))
            if k1 - k0 < 8:
                yh[k0:k1] = chv.y[k0:k1]
                continue
            yh[k0:k1] = simulate_output(f, p, chv.w[k0:k1], chv.y[k0:k1], data.Ts)
        how = f"windows of {n_w * data.Ts:.3g} s (two time constants of the unstable pole)"
    return {
        "t": t,
        "y": chv.y,
        "yhat": yh,
        "fit_percent": fit_percent(chv.y, yh),
        "how": how,
    }
