"""Nominal plants from simulated rigs with known truth: Kim & Chung's motor, Lee & Jung's
stick, a general transfer function, and the joint stiffness."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from flexjoint.identify import identify
from flexjoint.identify.data import MeasuredData


def _rel(x, truth):
    return abs(x - truth) / abs(truth)


def test_kim_motor_bn_dn_within_3_percent(kim_data):
    r = identify(kim_data, "motor")
    assert _rel(r.estimates["Bn"], 2.3) < 0.03
    assert _rel(r.estimates["Dn"], 0.01) < 0.03
    assert r.info["delay_samples"] == 1  # one sample of sensor delay, found
    lo, hi = r.ci["Bn"]
    assert lo < r.estimates["Bn"] < hi
    # the one warning: Dn's interval is mostly the timing bound (half a sample of
    # unknown sensor latency moves Dn by several times its value on this motor)
    assert len(r.warnings) == 1 and "Dn +-" in r.warnings[0], r.warnings
    assert "mostly the timing bound" in r.warnings[0]
    assert r.info["validation_fit_percent"] > 95.0
    tf = r.objects["tf"]
    assert np.allclose(tf.den[0][0], [r.estimates["Bn"], r.estimates["Dn"], 0.0])


def test_kim_motor_cross_checks_agree(kim_data):
    r = identify(kim_data, "motor")
    assert set(r.fits) == {"fls", "iv", "oe", "frequency"}
    # a fine encoder: the instrumental variables agree with least squares, reported
    assert _rel(r.fits["iv"].p[0], r.fits["fls"].p[0]) < 1e-5
    assert r.info["estimator"] == "filtered least squares"
    assert r.estimates["Bn"] == float(r.fits["fls"].p[0])
    assert _rel(r.fits["oe"].p[0], 2.3) < 0.01
    assert _rel(r.fits["frequency"].p[0], 2.3) < 0.02
    assert r.fits["frequency"].notes[0].split(",")[1].strip() == "periodic estimate"


def test_stick_b_a_within_3_percent_of_lee_jung(stick_data):
    r = identify(stick_data, "stick")
    assert _rel(r.estimates["b"], 0.095) < 0.03
    assert _rel(r.estimates["a"], 5.57) < 0.03
    assert "oe" not in r.fits  # unstable plant: no open-loop simulation
    assert "windows" in r.info["validation"]
    assert r.info["validation_fit_percent"] > 90.0
    assert r.info["toml_extra"]["Pn"]["den"][0] == 1.0


def test_general_tf_recovers_the_stick_as_second_order(stick_data):
    r = identify(stick_data, "tf", num_order=0, den_order=2)
    a1, a0, b0 = (r.estimates[k] for k in ("a1", "a0", "b0"))
    assert abs(a1) < 0.05 and _rel(-a0, 5.57) < 0.03 and _rel(b0, 0.095) < 0.03
    assert r.info["den"][0] == 1.0


def test_joint_stiffness_within_3_percent(joint_data):
    r = identify(joint_data, "joint")
    assert _rel(r.estimates["K"], 2.0e4) < 0.03
    assert _rel(r.estimates["D"], 18.9) < 0.05
    assert 15.0 < r.info["resonance_hz"] < 30.0
    assert r.to_toml().splitlines()[1] == "[drive]"


def test_joint_without_tau_s_needs_the_link_inertia(joint_data):
    d = MeasuredData(joint_data.t, joint_data.u, joint_data.theta, q=joint_data.q)
    with pytest.raises(ValueError, match="link_inertia"):
        identify(d, "joint")
    r = identify(d, "joint", link_inertia=1.0)
    assert _rel(r.estimates["K"], 2.0e4) < 0.05


def test_pure_noise_is_not_a_confident_estimate():
    rng = np.random.default_rng(3)
    n = 20000
    d = MeasuredData(
        np.arange(n) * 1e-3,
        rng.standard_normal(n),
        1e-4 * rng.standard_normal(n),
        tau_s=0.01 * rng.standard_normal(n),
    )
    r = identify(d, "motor", validate=0.0)
    text = " ".join(r.warnings)
    assert "low coherence" in text
    assert any(math.isnan(r.estimates[k]) for k in ("Bn", "Dn"))
    assert "not determined" in text
    assert r.as_dict()["estimates"]["Dn"] is None or r.as_dict()["estimates"]["Bn"] is None


def test_uneven_stamps_are_resampled_with_a_warning(stick_data):
    """A real log's jittered stamps (here every 7th stamp 0.4 ms late): the frequency
    estimators take the log resampled to an even step and say so; the estimates hold."""
    t = stick_data.t.copy()
    t[::7] += 0.0004
    jittered = replace(stick_data, t=t)
    assert jittered.uneven
    r = identify(jittered, "stick")
    assert r.warnings[0].startswith("uneven time stamps (steps 0.0096..0.0104 s")
    assert "resampled to an even step of 0.01 s" in r.warnings[0]
    assert _rel(r.estimates["b"], 0.095) < 0.05 and _rel(-r.estimates["a"], -5.57) < 0.05


def test_a_noisy_torque_input_is_named_not_blamed_on_the_model():
    """Independent generator (fj_motor_rig): 0.5 Nm of JTS noise in u - tau_s biases
    output error (errors in variables); the cross-check says so instead of suggesting a
    wrong model structure, and the reported filtered least squares stays on the truth."""
    from fj_motor_rig import generate

    from flexjoint.identify.plant import input_noise

    lg = generate(0, tau_noise=0.5)
    assert abs(input_noise(lg["tau_s"]) - 0.5) < 0.05
    r = identify(MeasuredData(lg["t"], lg["u"], lg["theta"], tau_s=lg["tau_s"]), "motor")
    assert _rel(r.estimates["Bn"], lg["truth"]["Bn"]) < 0.03
    oe = [w for w in r.warnings if "the oe fit" in w]
    assert oe and all("torque input u - tau_s is noisy" in w for w in oe), r.warnings
    assert not any("model structure" in w for w in r.warnings), r.warnings


def test_a_log_with_gaps_is_split_not_interpolated_across():
    """Independent generator (fj_motor_rig) with 1.5 s of rows lost at 12 s and 0.3 s
    at 30 s: nothing is interpolated across a gap, the warning gives the gaps'
    statistics; the longest stretch gives the delay and the cross-checks, and the
    reported filtered least squares uses all three stretches, each filtered from rest:
    the estimate stays on the truth with an interval narrower than the longest stretch's
    alone (38 200 rows against 16 500)."""
    from fj_motor_rig import generate

    lg = generate(1, tau_noise=0.01)
    t = lg["t"]
    keep = ~(((t >= 12.0) & (t < 13.5)) | ((t >= 30.0) & (t < 30.3)))
    d = MeasuredData(t[keep], lg["u"][keep], lg["theta"][keep], tau_s=lg["tau_s"][keep])
    r = identify(d, "motor")
    note = r.warnings[0]
    assert note.startswith("time stamps with gaps (") and "2 gaps (largest 1.501 s" in note
    assert "longest stretch without one, 13.5..29.999 s (16500 of" in note
    assert "nothing is interpolated across a gap" in note
    assert "the filtered least squares uses 3 stretches" in note and "(38200 of 38200" in note
    assert r.info["samples"] == 16500 and r.info["stretches"] == 3
    assert r.info["samples_fls"] > 37000
    assert _rel(r.estimates["Bn"], lg["truth"]["Bn"]) < 0.03
    longest = identify(d.window(13.5, 30.0), "motor", delay=r.info["delay_samples"])
    assert r.fits["fls"].std[0] < 0.8 * longest.fits["fls"].std[0]
    lo, hi = r.ci["Bn"]
    assert lo <= lg["truth"]["Bn"] <= hi or _rel(r.estimates["Bn"], lg["truth"]["Bn"]) < 0.005


def test_joint_fit_uses_every_stretch_between_two_gaps():
    """Independent generator (fj_joint_rig) with two gaps: K from the three stretches,
    each filtered from rest (its own initial conditions), on the truth within its
    interval (with the quantisation bound), narrower than the stretch 9..19 s alone."""
    from fj_joint_rig import generate

    lg = generate(0, counts=2**14)
    t = lg["t"]
    keep = ~(((t >= 8.0) & (t < 9.0)) | ((t >= 19.0) & (t < 19.5)))
    cols = {k: lg[k][keep] for k in ("t", "u", "theta", "q", "tau_s")}
    d = MeasuredData(cols["t"], cols["u"], cols["theta"], q=cols["q"], tau_s=cols["tau_s"])
    r = identify(d, "joint")
    assert r.info["stretches"] == 3
    assert "the filtered least squares uses 3 stretches" in r.warnings[0]
    K, (lo, hi) = r.estimates["K"], r.ci["K"]
    assert lo <= 2.0e4 <= hi and abs(K / 2.0e4 - 1) < 0.03, (K, lo, hi)
    longest = identify(d.window(9.0, 19.0), "joint")
    assert r.fits["fls"].std[0] < 0.85 * longest.fits["fls"].std[0]


@pytest.mark.parametrize("counts", [2**12, 2**13, 2**14])
def test_joint_k_interval_covers_the_quantisation_biased_truth(counts):
    """Independent generator (fj_joint_rig): coarse encoders bias K low (errors in the
    deflection) by more than its statistical interval; the interval carries the bias
    bound, so it covers the truth, and stays tight (at most 5 %)."""
    from fj_joint_rig import generate

    lg = generate(0, counts=counts)
    d = MeasuredData(lg["t"], lg["u"], lg["theta"], q=lg["q"], tau_s=lg["tau_s"])
    r = identify(d, "joint")
    K, (lo, hi) = r.estimates["K"], r.ci["K"]
    stat = 1.96 * float(r.fits["fls"].std[0])
    assert abs(K - 2.0e4) > stat  # the bias is real: the statistics alone miss the truth
    assert r.info["systematic"]["K"] > 0.5 * abs(K - 2.0e4)
    assert lo <= 2.0e4 <= hi and (hi - lo) / 2 < 0.05 * K, (lo, hi)
    assert r.info["quantum_rad"]["theta"] == pytest.approx(lg["quantum"])


def test_a_coarse_angle_warns_for_models_without_instrumental_variables(stick_data):
    """The stick and tf models fit by least squares alone: a coarsely quantised output
    under feedback is named in a warning (the motor model corrects it instead), and the
    fine-encoder log gives none."""
    assert not any("quantum" in w for w in identify(stick_data, "stick").warnings)
    y = stick_data.q if stick_data.q is not None else stick_data.theta
    quantum = 4.0 * float(np.sqrt(np.mean(np.diff(y) ** 2)))  # 0.25 quanta a tick (RMS)
    coarse_y = np.round(y / quantum) * quantum
    field = "q" if stick_data.q is not None else "theta"
    coarse = replace(stick_data, **{field: coarse_y})
    warned = [w for w in identify(coarse, "stick").warnings if "quantum" in w]
    assert len(warned) == 1 and warned[0].startswith(f"{field} moves by 0.")
    assert "the stick model has no instrumental-variables fit" in warned[0]
