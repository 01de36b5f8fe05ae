"""flexjoint.plot: compare, Bode/Nyquist (continuous and discrete, phase), step and
disturbance responses; numbers checked against the systems they draw."""

import math

import control
import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from flexjoint.design import binomial_q, discretize, discretize_dob, dob_filters, kim_q  # noqa: E402
from flexjoint.errors import ParameterError  # noqa: E402
from flexjoint.models import Drive, FlexibleJointRobot, InertiaLinks, Step  # noqa: E402
from flexjoint.plot import bode, compare, disturbance_response, nyquist, step  # noqa: E402
from flexjoint.plot.response import disturbance_transfer, pd  # noqa: E402
from flexjoint.sim import MotorPD, simulate  # noqa: E402

PN_STICK = control.tf([0.095], [1.0, 0.0, -5.57])
PN_MOTOR = control.tf([1.0], [2.3, 0.01, 0.0])


def test_compare_one_axis_per_signal_one_colour_per_run():
    robot = FlexibleJointRobot(InertiaLinks((1.0,)), Drive(B=2.3, K=2e4, D=17.0))
    runs = [simulate(robot, MotorPD(Kc=k, Kd=5.0), 1.0, reference=Step(0.1)) for k in (20.0, 80.0)]
    fig = compare(runs, ["q", "u"], ["soft", "stiff"], window=(0.0, 0.5))
    assert [a.get_ylabel() for a in fig.axes] == ["angle [rad]", "torque [Nm]"]
    for a in fig.axes:
        assert [ln.get_label() for ln in a.lines] == ["soft", "stiff"]
        assert a.lines[0].get_color() != a.lines[1].get_color()
    np.testing.assert_array_equal(fig.axes[1].lines[1].get_ydata(), runs[1].u[runs[1].t <= 0.5, 0])
    with pytest.raises(ParameterError, match="labels"):
        compare(runs, "q", ["one"])
    with pytest.raises(ParameterError, match="results"):
        compare([], "q")


def test_bode_magnitude_and_phase_of_continuous_and_discrete():
    q = binomial_q(3, 1, 0.2)
    qz = discretize(q, 0.01, "zoh")
    fig = bode({"Q31": q, "Q31(z)": qz}, hz=True)
    mag, ph = fig.axes
    assert mag.get_ylabel() == "magnitude [dB]" and ph.get_ylabel() == "phase [deg]"
    assert ph.get_xlabel() == "frequency [Hz]"
    line = mag.lines[0]
    f = line.get_xdata()
    k = np.argmin(abs(f - 1.0))
    expect = 20 * math.log10(abs(control.evalfr(q, 2j * math.pi * f[k])))
    assert line.get_ydata()[k] == pytest.approx(expect, abs=1e-9)
    phase = np.degrees(np.angle(control.evalfr(q, 2j * math.pi * f[k])))
    assert ph.lines[0].get_ydata()[k] == pytest.approx(phase, abs=1e-6)
    # the discrete response stops below Nyquist (50 Hz), dashed; a line marks Nyquist
    assert max(mag.lines[1].get_xdata()) < 50.0 and mag.lines[1].get_linestyle() == "--"
    assert any(ln.get_xdata()[0] == pytest.approx(50.0) for ln in mag.lines[2:])
    fig_rad = bode(q, hz=False, phase=False)
    assert len(fig_rad.axes) == 1 and fig_rad.axes[0].get_xlabel() == "frequency [rad/s]"


def test_bode_of_dob_filter_sets():
    f = dob_filters(PN_STICK, binomial_q(2, 0, 0.2))
    d = discretize_dob(PN_STICK, binomial_q(2, 0, 0.2), 0.01)
    fig = bode({"cont": f, "disc": d})
    labels = [ln.get_label() for ln in fig.axes[0].lines if not ln.get_label().startswith("_")]
    assert labels == ["cont: Q", "cont: 1 - Q", "disc: Q(z) zoh", "disc: 1 - Q(z)", "Nyquist 50 Hz"]
    # |1 - Q| -> 0 dB at high frequency, |Q| -> very small
    s = fig.axes[0].lines[1].get_ydata()
    assert abs(s[-1]) < 0.1 and fig.axes[0].lines[0].get_ydata()[-1] < -40


def test_nyquist_draws_the_loop_and_the_critical_point():
    L = control.tf([2.0], [1.0, 1.0])
    fig = nyquist({"L": L}, omega=np.logspace(-3, 3, 500))
    ax = fig.axes[0]
    re, im = ax.lines[0].get_xdata(), ax.lines[0].get_ydata()
    assert re[0] == pytest.approx(2.0, rel=1e-5) and abs(im[0]) < 1e-2
    np.testing.assert_allclose(ax.lines[1].get_ydata(), -im)
    assert any(ln.get_label() == "-1" for ln in ax.lines)
    # discrete: evaluated on the unit circle up to Nyquist
    Lz = discretize(L, 0.1, "zoh")
    fig2 = nyquist(Lz)
    re2 = fig2.axes[0].lines[0].get_xdata()
    assert re2[0] == pytest.approx(2.0, rel=1e-3)


def test_nyquist_of_a_loop_with_integrators_is_readable_and_counts():
    import warnings

    L = control.tf([1.0, 0.5], [1.0, 1.0, 0.0, 0.0])  # a double integrator: |L| to 1e8
    fig = nyquist({"L": L}, max_magnitude=20.0)
    ax = fig.axes[0]
    xlim, ylim = ax.get_xlim(), ax.get_ylim()
    assert max(map(abs, xlim + ylim)) < 40.0  # not axes to 1e8
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        count = control.nyquist_response(L).count
    d = fig.nyquist_data["L"]
    assert d.count == count == 0 and d.closed_loop_unstable == 0
    assert ax.lines[0].get_label() == "L: N = 0, P = 0, Z = 0"
    # the far-out image of the indentation is drawn dashed, on the compressed ring
    dashed = [ln for ln in ax.lines if ln.get_linestyle() == "--"]
    assert dashed and all(
        np.nanmax(np.hypot(ln.get_xdata(), ln.get_ydata())) <= 25.0 + 1e-9 for ln in dashed
    )
    assert any(p.get_label() == "|1 + L| < 0.5" for p in ax.patches)
    # an unstable closed loop: encirclements counted and shown
    fig2 = nyquist({"K": control.tf([40.0], [1.0, 3.0, 2.0, 0.0])})
    assert fig2.nyquist_data["K"].count == 2
    assert fig2.axes[0].lines[0].get_label() == "K: N = 2, P = 0, Z = 2"


def test_step_continuous_and_discrete_reach_one():
    q = binomial_q(2, 0, 0.2)
    fig = step({"Q20": q, "Q20(z)": discretize(q, 0.05, "zoh")})
    ax = fig.axes[0]
    assert ax.lines[0].get_ydata()[-1] == pytest.approx(1.0, abs=2e-3)
    assert ax.lines[1].get_ydata()[-1] == pytest.approx(1.0, abs=2e-3)
    assert ax.get_xlabel() == "t [s]"


def test_disturbance_response_dob_rejects_a_constant_load():
    q = kim_q("3-2", 0.01, 2.3, 0.01)
    K = pd(50.0, 5.0)
    fig = disturbance_response(PN_MOTOR, K, {"3-2": q}, amplitude=15.0, T=12.0)
    no_dob, dob = fig.axes[0].lines
    # without the DOB the PD gives d / Kc = 0.3 rad; the DOB returns to 0
    assert no_dob.get_ydata()[-1] == pytest.approx(15.0 / 50.0, rel=1e-2)
    assert abs(dob.get_ydata()[-1]) < 1e-3
    assert "15 Nm" in fig.axes[0].get_ylabel()
    G = disturbance_transfer(PN_STICK, pd(70.0, 10.0), binomial_q(2, 0, 0.2))
    assert np.all(np.real(G.poles()) < 0)
    with pytest.raises(ParameterError, match="continuous"):
        disturbance_transfer(discretize(PN_STICK, 0.01, "zoh"), K)


def test_one_frequency_unit_hz_by_default():
    """Plots, the design command's --plot (design.plots) and the report use Hz."""
    from flexjoint.design.plots import plot_bode, plot_tau_sweep

    q = binomial_q(2, 0, 0.2)
    for fig in (plot_bode(q, Ts=0.01), plot_tau_sweep("binomial:2,0", [0.1]), bode(q)):
        assert fig.axes[-1].get_xlabel() == "frequency [Hz]"
    # the discrete overlay and the Nyquist line of plot_bode in Hz: 50 Hz at Ts = 0.01 s
    fig = plot_bode(q, Ts=0.01)
    assert any(ln.get_xdata()[0] == pytest.approx(50.0) for ln in fig.axes[0].lines)


# --- issue 20: the plot API's misuse is one ParameterError, never a raw error ---------
def _run(duration=0.2, h=1e-4):
    robot = FlexibleJointRobot(InertiaLinks((1.0,)), Drive(B=2.3, K=2e4, D=17.0))
    return simulate(robot, MotorPD(Kc=50.0, Kd=5.0), duration, h=h, reference=Step(0.1))


def test_an_unknown_signal_lists_series_and_block_signals():
    r = _run()
    with pytest.raises(ParameterError) as e:
        r.plot("thta")
    msg = str(e.value)
    assert msg.startswith("signal: got 'thta', expected a series (") and "block signal" in msg
    assert "'theta'" in msg  # did you mean


@pytest.mark.parametrize("bad", ["abc", 3.0, None])
def test_bode_nyquist_step_refuse_what_is_not_a_system(bad):
    for fn in (bode, nyquist, step):
        with pytest.raises(ParameterError, match="^systems: got"):
            fn(bad)
    with pytest.raises(ParameterError, match=r"^systems\['x'\]: got"):
        bode({"x": bad})


def test_step_of_an_improper_system_is_a_parameter_error():
    with pytest.raises(ParameterError, match="a proper system"):
        step(control.tf([1.0, 0.0, 0.0], [1.0, 1.0]))


def test_compare_refuses_a_non_result_and_warns_on_other_time_bases():
    a = _run()
    with pytest.raises(ParameterError, match=r"^results\[1\]: got 'x'"):
        compare([a, "x"])
    b = _run(duration=0.3)
    with pytest.warns(UserWarning, match="other sample times"):
        compare([a, b])


def test_the_nyquist_frequency_line_is_labelled():
    qz = discretize(binomial_q(2, 0, 0.01), 0.001, "zoh")
    fig = bode({"Q(z)": qz})
    labels = [ln.get_label() for ln in fig.axes[0].lines]
    assert any(lab.startswith("Nyquist 500 Hz") for lab in labels)


# --- issue 20: styles that never hide a curve, small responses magnified ---------------
def test_a_discrete_response_never_hides_its_continuous_one():
    """Q(z) follows Q(s) closely below Nyquist: Q(s) is wide and pale underneath, Q(z)
    thin and dashed on top (bode, the design's plot_bode, compare)."""
    from flexjoint.design.plots import plot_bode

    q = binomial_q(3, 1, 0.2)
    fig = bode({"Q": q, "Q(z)": discretize(q, 0.01, "zoh")})
    for ax in fig.axes:
        cont, disc = ax.lines[0], ax.lines[1]
        assert cont.get_linewidth() >= disc.get_linewidth() + 1.0
        assert cont.get_alpha() < 1.0 and disc.get_linestyle() == "--"
        assert disc.get_zorder() > cont.get_zorder()
    ax = plot_bode({"Q31": q}, Ts=0.01).axes[0]
    cont = next(ln for ln in ax.lines if ln.get_label() == "Q31")
    disc = next(ln for ln in ax.lines if ln.get_label() == "Q31(z) zoh")
    assert cont.get_linewidth() >= disc.get_linewidth() + 1.0 and cont.get_alpha() < 1.0
    assert disc.get_zorder() > cont.get_zorder()
    # two equal runs: the second thinner on top of the first
    a = _run()
    lines = compare([a, a], "q", ["one", "two"]).axes[0].lines
    assert lines[0].get_linewidth() > lines[1].get_linewidth() + 0.5
    assert lines[1].get_zorder() > lines[0].get_zorder()


def test_small_disturbance_responses_are_magnified_in_an_inset():
    q = kim_q("3-2", 0.01, 2.3, 0.01)
    fig = disturbance_response(PN_MOTOR, pd(50.0, 5.0), {"3-2": q}, amplitude=15.0, T=12.0)
    main = fig.axes[0]
    no_dob, dob = main.lines
    (inset,) = main.child_axes
    (line,) = inset.lines
    np.testing.assert_array_equal(line.get_ydata(), dob.get_ydata())
    peak = float(np.max(np.abs(dob.get_ydata())))
    lo, hi = inset.get_ylim()
    assert lo <= -peak or lo <= np.min(dob.get_ydata()) and hi >= np.max(dob.get_ydata())
    # at its own scale: the DOB's response fills the inset, not a flat line
    assert peak > 0.3 * (hi - lo)
    assert hi - lo < 0.1 * np.ptp(main.get_ylim())
    assert "3-2" in inset.get_title()
    # not asked, or nothing small: no inset
    off = disturbance_response(PN_MOTOR, pd(50.0, 5.0), {"3-2": q}, amplitude=15.0, inset=False)
    assert not off.axes[0].child_axes
    alone = disturbance_response(PN_MOTOR, pd(50.0, 5.0), amplitude=15.0)
    assert not alone.axes[0].child_axes
