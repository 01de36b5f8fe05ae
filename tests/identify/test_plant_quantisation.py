"""The motor model under a coarse encoder and a feedback controller on that angle: the
quantisation error enters the regressors and, through the controller, the command;
filtered least squares is biased beyond its interval, the reported instrumental
variables are not.  On the independent generator ``fj_motor_rig`` (a PD on the
quantised angle, one tick of delay, Bn = 0.8)."""

from __future__ import annotations

import pytest
from fj_motor_rig import generate

from flexjoint.identify import identify
from flexjoint.identify.data import MeasuredData
from flexjoint.identify.plant import IV_SWITCH, coarse_angle_warning

BN, DN = 0.8, 0.05


def _identify(seed: int, counts: int, tau_noise: float = 0.01):
    lg = generate(seed, counts=counts, tau_noise=tau_noise, duration=20.0)
    d = MeasuredData(lg["t"], lg["u"], lg["theta"], tau_s=lg["tau_s"])
    return identify(d, "motor", validate=0.0, oe=False)


@pytest.mark.parametrize("counts", [2**12, 2**13, 2**14])
def test_intervals_cover_the_truth_under_a_coarse_encoder(counts):
    """Over three seeds the Bn and Dn intervals (statistical + timing) cover the truth;
    at 2^12 counts (0.34 quanta a tick) least squares alone is biased by about -1 %,
    outside its own interval (+-0.4 %), and the bias it had is reported; no warning
    about the quantum is left (it was given instead of a bound before)."""
    for seed in range(3):
        r = _identify(seed, counts)
        assert r.info["estimator"] == "instrumental variables"
        lo, hi = r.ci["Bn"]
        assert lo <= BN <= hi, (seed, r.estimates, r.ci)
        assert r.ci["Dn"][0] <= DN <= r.ci["Dn"][1], (seed, r.estimates, r.ci)
        assert (hi - lo) / 2 < {2**12: 0.006, 2**13: 0.0025, 2**14: 0.0015}[counts] * BN
        assert not any("of its quantum" in w for w in r.warnings), r.warnings
        qi = r.info["quantisation"]
        assert qi["quantum_rad"] == pytest.approx(2 * 3.141592653589793 / counts)
        fls = r.fits["fls"]
        if counts == 2**12:
            assert 0.3 < qi["step_quanta"] < 0.4
            half_ls = 1.96 * float(fls.std[0]) + r.info["systematic"]["Bn"]
            assert abs(fls.p[0] - BN) > half_ls  # least squares misses the truth
            assert qi["fls_bias"]["Bn"] < -0.008 * BN  # and the bias it had is reported
            assert abs(r.estimates["Bn"] - BN) < 0.004 * BN
            assert qi["note"].startswith("estimates from instrumental variables: theta moves")


def test_a_fine_encoder_reports_least_squares_unchanged():
    """2^17 counts (4.5 quanta a tick): least squares differs from the instrumental
    variables by 0.06 of its statistical half-width (under IV_SWITCH), so it is
    reported as before, with its interval (+-0.05 %, mostly the timing bound)."""
    for seed in range(2):
        r = _identify(seed, 2**17)
        fls = r.fits["fls"]
        assert r.info["estimator"] == "filtered least squares"
        assert "note" not in r.info["quantisation"]
        assert r.estimates["Bn"] == float(fls.p[0]) and r.estimates["Dn"] == float(fls.p[1])
        gap = abs(r.info["quantisation"]["fls_bias"]["Bn"])
        assert 0 < gap < IV_SWITCH * 1.96 * float(fls.std[0])
        lo, hi = r.ci["Bn"]
        assert lo <= BN <= hi and (hi - lo) / 2 < 6e-4 * BN


def test_the_torque_sensor_noise_in_the_instruments_is_accounted_for():
    """0.5 Nm RMS of JTS noise: it enters the instruments (simulated from u - tau_s) and
    biased them by +0.07 % against least squares, which is consistent here (fine
    encoder); its expectation, from the noise level and the impulse responses, is
    removed, leaving the two within 0.02 %."""
    for seed in range(2):
        r = _identify(seed, 2**17, tau_noise=0.5)
        assert r.info["estimator"] == "filtered least squares"
        iv, fls = r.fits["iv"], r.fits["fls"]
        assert any("input-noise bias removed: Bn -0.000" in n for n in iv.notes), iv.notes
        assert abs(float(iv.p[0] - fls.p[0])) < 2e-4 * BN, (iv.p, fls.p)
        assert r.ci["Bn"][0] <= BN <= r.ci["Bn"][1]


def test_very_coarse_encoder_still_covered():
    """2^10 counts (0.17 quanta a tick): least squares is biased by about -30 %, the
    instrumental variables cover the truth with an interval under +-3 %."""
    r = _identify(0, 2**10)
    assert r.fits["fls"].p[0] < 0.8 * BN
    lo, hi = r.ci["Bn"]
    assert lo <= BN <= hi and (hi - lo) / 2 < 0.03 * BN


def test_the_coarse_angle_warning_text():
    """Kept for a motor fit whose instrumental variables fail: it names the step."""
    lg = generate(0, counts=2**12, tau_noise=0.01, duration=5.0)
    text = coarse_angle_warning(lg["theta"])
    assert text.startswith("theta moves by 0.3") and "of its quantum" in text
    assert coarse_angle_warning(generate(0, counts=2**17, duration=5.0)["theta"]) == ""


def test_the_cli_says_which_fit_it_reports(tmp_path, capsys):
    """`flexjoint identify --model motor` on a 2^12-count log: a note line names the
    instrumental variables and least squares' difference; the JSON has the same."""
    import json

    import numpy as np

    from flexjoint.cli import main

    lg = generate(0, counts=2**12, tau_noise=0.01, duration=10.0)
    path = tmp_path / "coarse.csv"
    cols = np.column_stack([lg["t"], lg["u"], lg["theta"], lg["tau_s"]])
    np.savetxt(path, cols, delimiter=",", header="t,u,theta,tau_s", comments="", fmt="%.12g")
    assert main(["identify", str(path), "--model", "motor", "--delay", "1"]) == 0
    text = capsys.readouterr().out
    assert "  note: estimates from instrumental variables: theta moves by 0.3" in text
    assert "warning: theta moves by" not in text  # no coarse-angle warning
    assert main(["identify", str(path), "--model", "motor", "--delay", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["info"]["estimator"] == "instrumental variables" and "iv" in out["fits"]
    assert out["info"]["quantisation"]["fls_bias"]["Bn"] < 0
