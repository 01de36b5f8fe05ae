"""The designer's verdict comes from the sampled loop the simulation runs (the blocks'
own filters, the ZOH plant, at the nominal plant and every vertex of the uncertainty
box), and a run that fails always overrides it; the loop view's numbers; the tau input's
bounds (the sampling rule tau > Ts)."""

from dataclasses import replace

import numpy as np
import pytest

from flexjoint.app import model as M
from flexjoint.errors import ParameterError

#: Lee & Jung's stick form with an unstable nominal plant the PD 70/10 cannot hold
UNSTABLE_PLANT = replace(M.defaults("custom"), den=(1.0, 0.0, -50.0))
#: the shipped testbed's DOB at tau = 2.5 ms (Ts = 2 ms): the run diverges
DIVERGING = replace(M.defaults("kim"), tau=0.0025)


def _verdict(inp):
    fv, lv, cl = M.frequency_view(inp), M.loop_view(inp), M.run_closed_loop(inp)
    return fv, lv, cl, M.verdict(inp, fv, lv, cl)


def test_the_shipped_designs_are_green_and_robust():
    for inp in (M.defaults("kim"), M.defaults("stick")):
        _, lv, _, v = _verdict(inp)
        assert v["level"] == "green" and v["robust"], v
        assert v["text"].startswith("robust: sampled loop stable at the nominal plant and 4")
        assert lv["stable"] and all(ok for _, ok, _ in lv["points"])


def test_an_unstable_plant_is_red_with_the_reason():
    fv, lv, cl, v = _verdict(UNSTABLE_PLANT)
    assert fv["robust"]  # the small-gain test alone passes (margin 4): it is not the verdict
    assert v["level"] == "red" and not v["robust"]
    assert "the DOB run left ±π rad (the angle reached" in v["text"]
    assert (
        "the sampled closed loop is unstable at the nominal plant (pole at |z| = 1.06" in v["text"]
    )
    assert not lv["stable"] and lv["nyquist"].closed_loop_unstable >= 1


def test_a_diverging_run_is_red_with_the_reason():
    fv, lv, cl, v = _verdict(DIVERGING)
    assert cl["results"]["dob"].diverged and fv["robust"]
    assert v["level"] == "red"
    assert v["text"].startswith("unstable: the DOB run diverged at t = ")
    assert (
        "the sampled closed loop is unstable at the nominal plant (pole at |z| = 1.64" in v["text"]
    )
    # the Nyquist count of the loop at the plant input agrees with the poles
    assert lv["nyquist"].closed_loop_unstable == int(np.sum(np.abs(lv["poles"]) > 1.0))


def test_a_failed_run_overrides_a_stable_analysis():
    inp = M.defaults("kim")
    fv, lv = M.frequency_view(inp), M.loop_view(inp)
    assert lv["stable"]
    failed = M.run_closed_loop(DIVERGING)  # a run that diverged, with a green analysis
    v = M.verdict(inp, fv, lv, failed)
    assert v["level"] == "red" and v["text"].startswith("unstable: the DOB run diverged")


def _simulated_block(inp):
    """The DOB block of the scenario the app saves, as ``flexjoint run`` builds it."""
    from flexjoint.scenarios import build

    sc = M._scenario(M.scenario_raw(inp), M._base_name(inp))
    (ctrl,) = build.controllers(sc, sc.model.variants[sc.variants.index("dob")])
    return ctrl


def test_the_loop_view_is_the_simulated_blocks_loop():
    from flexjoint.design.sampled import classic_dob_loop, motor_dob_loop

    inp = M.defaults("kim")
    lv = M.loop_view(inp)
    ctrl = _simulated_block(inp)
    c1, C0z = ctrl.inner_controllers()[0]
    loop = motor_dob_loop(M.plant_tf(inp), 2.3, 0.01, c1, C0z, 50.0, 5.0, 0.002)
    np.testing.assert_allclose(np.sort_complex(lv["poles"]), np.sort_complex(loop.poles))
    stick = M.defaults("stick")
    pq, qz = _simulated_block(stick).filters
    loop = classic_dob_loop(M.plant_tf(stick), pq, qz, 70.0, 10.0, 0.01, velocity="difference")
    np.testing.assert_allclose(
        np.sort_complex(M.loop_view(stick)["poles"]), np.sort_complex(loop.poles)
    )
    assert [k for k, _, _ in lv["points"]][:2] == ["the nominal plant", "den × (0.8, 0.8)"]
    assert len(lv["vertex_poles"]) == 4 * len(lv["poles"])
    assert max(lv["f"]) == pytest.approx(250.0)  # up to Nyquist, 1/(2 Ts)
    assert np.all(np.abs(lv["nyquist"].scaled) <= 1.25 * 10.0 + 1e-9)
    for key in ("margins", "outer_margins", "pd_margins"):
        assert set(lv[key]) == {"gm_db", "pm_deg", "f_pc_hz", "f_gc_hz", "sm"}


def test_a_biproper_plant_is_not_analysed_and_says_why():
    inp = replace(M.defaults("custom"), num=(1.0, 1.0), den=(1.0, 2.0))
    lv = M.loop_view(inp)
    assert "strictly proper" in lv["error"]


def test_tau_range_starts_above_ts():
    for dob in ("motor", "classic"):
        for ts in M.TS_CHOICES:
            start, end, step = M.tau_range(dob, ts)
            assert start > ts and start - step <= max(ts, M.TAU_RANGE[dob][0]) + 1e-12
            assert end >= start
    assert M.tau_range("motor", 0.002) == (0.0025, 0.1, 0.0005)
    assert M.tau_range("classic", 0.02) == (0.025, 1.0, 0.005)


@pytest.mark.parametrize(
    "text, message",
    [
        ("0.002", "tau: got 0.002, expected a time constant above Ts = 2 ms (the sampling rule"),
        ("0.0001", "tau: got 0.0001, expected a time constant above Ts = 2 ms"),
        ("0.5", "tau: got 0.5, expected a time constant from 0.0025 to 0.1 s"),
        ("ten", "tau: got 'ten', expected a number of seconds from 0.0025 to 0.1 s"),
        ("nan", "tau: got 'nan', expected a number of seconds"),
    ],
)
def test_a_typed_tau_out_of_range_is_refused_in_the_users_words(text, message):
    with pytest.raises(ParameterError) as e:
        M.parse_tau(text, "motor", 0.002)
    assert str(e.value).startswith(message), str(e.value)
    assert M.parse_tau("0.0025", "motor", 0.002) == 0.0025
    assert M.parse_tau("0.02 s", "motor", 0.002) == 0.02
