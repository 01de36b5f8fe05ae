"""SimulationResult: units of series and block signals (also in the Parquet file), the
short repr, the notebook summary and the plot method."""

import matplotlib
import numpy as np
import pandas as pd
import pytest

matplotlib.use("Agg")

from flexjoint.errors import ParameterError  # noqa: E402
from flexjoint.models import Drive, FlexibleJointRobot, Friction, InertiaLinks, Pulse  # noqa: E402
from flexjoint.sim import MotorPD, simulate  # noqa: E402
from flexjoint.sim.controllers import MotorDOB  # noqa: E402
from flexjoint.sim.result import SIGNAL_UNITS, UNITS, SimulationResult  # noqa: E402

ROBOT = FlexibleJointRobot(
    InertiaLinks((1.0,)),
    Drive(B=2.3, K=2e4, D=18.9),
    Friction.lugre(f_c=12.0, f_s=14.0, v_s=0.05, sigma0=5e3, sigma1=50.0, f_v=0.5),
)


@pytest.fixture(scope="module")
def dob_run():
    dob = MotorDOB(inner=MotorPD(Kc=50.0, Kd=5.0, rate_hz=500.0), Bn=2.3, Dn=0.01, tau=0.01)
    return simulate(
        ROBOT, dob, 6.0, log_every=20, external_torque_link=Pulse(15.0, 1.0, 3.0, ramp=1.0)
    )


def test_every_logged_signal_has_a_unit(dob_run):
    assert set(dob_run.signals) == {
        "0.motor_dob.theta_n",
        "0.motor_dob.dtheta_n",
        "0.motor_dob.e_n",
        "0.motor_dob.tau_a",
        "0.motor_dob.tau_c",
        "0.motor_dob.tau_k",
        "0.motor_dob.motor_pd.e_theta",
    }
    assert {k: dob_run.unit(k) for k in dob_run.signals} == {
        "0.motor_dob.theta_n": "rad",
        "0.motor_dob.dtheta_n": "rad/s",
        "0.motor_dob.e_n": "rad",
        "0.motor_dob.tau_a": "Nm",
        "0.motor_dob.tau_c": "Nm",
        "0.motor_dob.tau_k": "Nm",
        "0.motor_dob.motor_pd.e_theta": "rad",
    }
    assert dob_run.unit("theta_n") == "rad" and dob_run.unit("u") == "Nm"
    assert dob_run.unit("no_such_thing") == ""


def test_signal_unit_table_covers_the_native_blocks():
    """Every name a native block logs (the C++ visit_log tables) has a unit."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[2] / "cpp" / "include" / "flexjoint"
    names = set()
    for hdr in root.glob("*.hpp"):
        names |= set(re.findall(r'v\.signal\("([A-Za-z_0-9]+)"', hdr.read_text()))
    assert len(names) > 10
    assert names <= set(SIGNAL_UNITS), sorted(names - set(SIGNAL_UNITS))


def test_parquet_keeps_the_units_of_series_and_block_signals(dob_run, tmp_path):
    path = tmp_path / "run.parquet"
    dob_run.to_parquet(path)
    df = pd.read_parquet(path)
    units = df.attrs["units"]
    assert units["t"] == "s" and units["q[0]"] == "rad" and units["u[0]"] == "Nm"
    assert units["0.motor_dob.theta_n[0]"] == "rad"
    assert units["0.motor_dob.tau_a[0]"] == "Nm"
    assert set(units) == set(df.columns)


def test_short_repr_and_notebook_summary(dob_run):
    text = repr(dob_run)
    assert text.startswith("<SimulationResult 1 joint, 6 s, ") and len(text) < 200
    assert "motor_dob 500 Hz" in text and "diverged" not in text
    page = dob_run._repr_html_()
    for part in ("6 s", "motor_dob at 500 Hz", "theta_n [rad]", "tau_s [Nm]", "finite"):
        assert part in page, part


def test_notebook_summary_carries_a_small_inline_svg_figure(dob_run):
    page = dob_run._repr_html_()
    assert page.count("<svg") == 1 and "<?xml" not in page
    svg = page[page.index("<svg") : page.index("</svg>")]
    assert len(svg) < 200_000  # small: at most 400 points a line
    # q and u against t: two axes, each one line of the one joint
    assert svg.count('id="axes_') == 2
    assert svg.count('id="line2d_') >= 2


def test_diverged_run_says_so():
    from flexjoint.models import InvertedStick, Step

    # Lee & Jung's PD gains (Kp = 4 < M g L = 58.5) on the inverted stick: it falls

    robot = FlexibleJointRobot(InvertedStick(inertia=10.5, mgl=58.5), Drive(B=0.01, K=1e5, D=44))
    r = simulate(
        robot,
        MotorPD(Kc=4.0, Kd=0.4, rate_hz=100.0),
        20.0,
        q0=[0.01],
        state_bound=2.0,
        raise_on_divergence=False,
        reference=Step(0.0),
    )
    assert r.diverged
    assert "diverged at t = " in repr(r)
    assert "diverged</span> at t = " in r._repr_html_()


def test_plot_groups_signals_by_unit(dob_run):
    fig = dob_run.plot("theta", "theta_n", "u", "tau_ext_link", window=(0.5, 4.0))
    assert [a.get_ylabel() for a in fig.axes] == ["angle [rad]", "torque [Nm]"]
    assert [ln.get_label() for ln in fig.axes[0].lines] == ["theta", "theta_n"]
    assert [ln.get_label() for ln in fig.axes[1].lines] == ["u", "tau_ext_link"]
    assert fig.axes[-1].get_xlabel() == "t [s]"
    t = fig.axes[0].lines[0].get_xdata()
    assert t.min() >= 0.5 and t.max() <= 4.0
    y = fig.axes[0].lines[1].get_ydata()
    m = (dob_run.t >= 0.5) & (dob_run.t <= 4.0)
    np.testing.assert_array_equal(y, dob_run.signal("theta_n")[m, 0])


def test_plot_defaults_and_given_axes(dob_run):
    from matplotlib.figure import Figure

    fig = dob_run.plot()
    assert [ln.get_label() for a in fig.axes for ln in a.lines] == ["q", "theta", "u"]
    ax = Figure().subplots()
    out = dob_run.plot("e_n", "q", ax=ax, label="dob")
    assert out is ax.figure and [ln.get_label() for ln in ax.lines] == ["dob e_n", "dob q"]
    assert ax.get_ylabel() == "angle [rad]"


@pytest.mark.parametrize(
    "kw, name",
    [({"joints": 3}, "joints"), ({"window": (2.0, 1.0)}, "window")],
)
def test_plot_bad_arguments_are_parameter_errors(dob_run, kw, name):
    with pytest.raises(ParameterError, match=name):
        dob_run.plot("q", **kw)
    with pytest.raises(ParameterError, match="signal"):
        dob_run.plot("no_such_signal")


def test_unit_tables_agree():
    assert SimulationResult.units is UNITS
    assert SimulationResult.unit_of("tau_ext_motor") == "Nm"
