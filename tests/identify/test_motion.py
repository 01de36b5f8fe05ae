"""Friction from any motion (flexjoint.identify.motion) against an independent
generator (tests/identify/fj_motion_rig.py: plain numpy, LuGre truth, a torque offset,
jittered 4-6 ms stamps, no plateaus, encoder quantisation, a one-tick delay)."""

import math

import numpy as np
import pytest
from fj_motion_rig import Truth, generate

from flexjoint.errors import ParameterError
from flexjoint.identify.motion import (
    choose_model,
    fit_motion_friction,
    prepare_motion,
)
from flexjoint.models import Friction

TRUTH = Truth()


def _signals(log, **kw):
    return prepare_motion(log["t"], log["u"], log["theta"], delay=log["delay"], **kw)


def _floor(sig, truth=TRUTH):
    """RMS of the residual the true model leaves on a prepared log (the noise floor)."""
    pred = sig.smooth(truth.steady(sig.v_all)) + truth.B * sig.a + truth.bias
    return float(np.sqrt(np.mean((sig.y - pred) ** 2)))


@pytest.fixture(scope="module")
def logs():
    return generate(range(50), duration=20.0)


@pytest.fixture(scope="module")
def fits(logs):
    out = []
    for log in logs:
        sig = _signals(log)
        out.append((sig, choose_model(fit_motion_friction(None, None, None, signals=sig))[0]))
    return out


def test_stamps_are_uneven_and_reported(logs):
    sig = _signals(logs[0])
    st = sig.stamps
    assert st["uneven"] and st["min_step_s"] < 0.0042 and st["max_step_s"] > 0.0058


def test_accuracy_on_every_seed(fits):
    for _sig, f in fits:
        e = f.estimates
        assert e["f_c"] == pytest.approx(TRUTH.f_c, rel=0.05)
        assert e["f_v"] == pytest.approx(TRUTH.f_v, rel=0.05)
        assert abs(e["bias"] - TRUTH.bias) < 0.01
        assert e["B"] == pytest.approx(TRUTH.B, rel=0.05)


def test_intervals_cover_the_truth(fits):
    for name in ("f_c", "f_v", "bias"):
        truth = getattr(TRUTH, name)
        hits = sum(f.ci[name][0] <= truth <= f.ci[name][1] for _s, f in fits)
        assert hits >= 45, (name, hits)  # >= 90 % of 50 seeds


def test_held_out_rms_near_the_noise_floor(logs, fits):
    for i in range(0, 50, 10):
        _sig, f = fits[i]
        held = _signals(logs[i + 1])  # another log of the same joint
        assert f.rms_on(held) <= 1.10 * _floor(held)


def test_a_zero_prediction_is_much_worse(logs, fits):
    sig, f = fits[0]
    zero = float(np.sqrt(np.mean((sig.y - np.mean(sig.y)) ** 2)))
    assert f.rms < 0.1 * zero


def test_physical_bounds_are_kept_and_reported():
    # a viscous-only joint with a drag that pulls the unconstrained Coulomb term negative
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.004, 0.006, 6000))
    theta = np.sin(2 * np.pi * 0.2 * t)
    v = 2 * np.pi * 0.2 * np.cos(2 * np.pi * 0.2 * t)
    u = 0.5 * v - 0.05 * np.sign(v) + 0.01 * rng.standard_normal(t.size)
    fit = fit_motion_friction(t, u, theta, B=0.0, models=("coulomb",))[0]
    assert fit.estimates["f_c"] == 0.0 and "f_c" in fit.at_bound
    assert any("f_c = 0 at its physical bound" in w for w in fit.warnings)
    assert fit.ci["f_c"][0] >= 0.0
    Friction.coulomb(**fit.friction_params())  # always loads


def test_unconstrained_fit_would_be_unphysical():
    """The case above really needs the bound: least squares without it gives f_c < 0."""
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.004, 0.006, 6000))
    v = 2 * np.pi * 0.2 * np.cos(2 * np.pi * 0.2 * t)
    u = 0.5 * v - 0.05 * np.sign(v)
    X = np.column_stack([np.sign(v), v, np.ones_like(v)])
    assert np.linalg.lstsq(X, u, rcond=None)[0][0] < 0


def test_friction_model_loads(fits):
    _sig, f = fits[0]
    kw = f.friction_params()
    fr = Friction.stribeck(**kw) if f.kind == "stribeck" else Friction.coulomb(**kw)
    assert fr.f_c == pytest.approx(f.estimates["f_c"])


def test_choice_by_held_out_error_says_why(logs):
    sig = _signals(logs[0])
    fitted = fit_motion_friction(None, None, None, signals=sig)
    best, why = choose_model(fitted, [_signals(logs[1])])
    assert why.startswith("smallest held-out RMS (coulomb")
    best2, why2 = choose_model(fitted)
    assert why2.startswith("smallest BIC")
    assert best2.bic == min(f.bic for f in fitted)


def test_ignoring_the_half_sample_of_the_held_command_biases_the_fit(logs):
    """The held command acts over [t_k, t_k+1): integrating it as a sample at t_k (a
    shift of half a tick) is visibly worse than the exact held integral."""
    log = logs[2]
    sig = _signals(log)
    shifted = dict(log)
    # the command seen half a tick late: what a fit sampling u at the stamps assumes
    t = log["t"]
    u_mid = np.interp(t - 0.5 * np.gradient(t), t, log["u"])
    shifted["u"] = u_mid
    good = choose_model(fit_motion_friction(None, None, None, signals=sig))[0]
    bad = choose_model(fit_motion_friction(None, None, None, signals=_signals(shifted)))[0]
    assert good.rms < bad.rms


@pytest.mark.parametrize(
    "kw, field",
    [
        (dict(u=np.zeros(10)), "u"),
        (dict(delay=-1), "delay"),
        (dict(delay=True), "delay"),
        (dict(smooth_s=float("nan")), "smooth_s"),
        (dict(smooth_s="0.05"), "smooth_s"),
    ],
)
def test_bad_input_is_one_line(kw, field):
    rng = np.random.default_rng(0)
    t = np.cumsum(rng.uniform(0.004, 0.006, 500))
    args = dict(t=t, u=np.sin(t), theta=np.sin(t))
    args.update(kw)
    with pytest.raises(ParameterError) as e:
        prepare_motion(**args)
    assert str(e.value).startswith(field + ":") and "\n" not in str(e.value)


def test_non_increasing_stamps_refused():
    t = np.arange(500) * 0.005
    t[100] = t[99]
    with pytest.raises(ParameterError, match="^t:"):
        prepare_motion(t, np.zeros(500), np.zeros(500))


def test_no_motion_refused():
    t = np.arange(500) * 0.005
    with pytest.raises(
        ParameterError, match="^theta: got .no motion., expected a log in which the motor moves"
    ):
        fit_motion_friction(t, np.zeros(500), np.zeros(500))


def test_unknown_model_refused():
    t = np.arange(500) * 0.005
    with pytest.raises(ParameterError, match="^models:"):
        fit_motion_friction(t, np.zeros(500), np.sin(t), models=("lugre2",))


def test_measured_velocity_is_used(logs):
    log = logs[3]
    sig = _signals(log)
    v_meas = np.gradient(log["theta"], log["t"]) * 0 + 1.0  # a deliberately wrong column
    sig2 = prepare_motion(log["t"], log["u"], log["theta"], dtheta=v_meas, delay=1)
    assert np.all(sig2.v_all == 1.0) and not np.all(sig.v_all == 1.0)
    assert math.isfinite(sig2.a[0])
