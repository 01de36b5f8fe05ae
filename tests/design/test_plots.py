import os

import pytest
from fj_design_helpers import REPO

from flexjoint.design.plots import plot_bode, plot_tau_sweep
from flexjoint.design.qfilter import binomial_q
from flexjoint.errors import ParameterError


def test_plot_bode_with_plant_and_discrete(tmp_path, pn_onewheel):
    from matplotlib.figure import Figure

    fig = plot_bode(
        {"Q20": binomial_q(2, 0, 0.2), "Q31": binomial_q(3, 1, 0.2)},
        pn_onewheel,
        Ts=0.01,
        title="one-wheel",
    )
    assert isinstance(fig, Figure) and len(fig.axes) == 3
    # Q and 1-Q per filter plus the discrete overlay on the top axis
    assert len(fig.axes[0].lines) >= 6
    out = tmp_path / "bode.png"
    fig.savefig(out)
    assert out.stat().st_size > 5000 and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plot_bode_single_q():
    fig = plot_bode(binomial_q(2, 0, 0.2))
    assert len(fig.axes) == 2


def test_plot_tau_sweep(tmp_path):
    taus = [0.01, 0.2, 1.13]
    fig = plot_tau_sweep("binomial:2,0", taus, hz=True)
    assert [line.get_label() for line in fig.axes[0].lines] == [f"tau = {t:g} s" for t in taus]
    fig.savefig(tmp_path / "sweep.png")
    fig2 = plot_tau_sweep(lambda tau: binomial_q(3, 1, tau), [0.1])
    assert len(fig2.axes[1].lines) == 1
    with pytest.raises(ParameterError):
        plot_tau_sweep("binomial:2,0", [])


def test_matplotlib_imported_lazily():
    # python-control itself imports matplotlib, so check our modules' top-level imports instead
    import ast

    folder = os.path.join(REPO, "src", "flexjoint", "design")
    names = sorted(f[:-3] for f in os.listdir(folder) if f.endswith(".py"))
    assert {"qfilter", "dob", "responses", "plots", "cli"} <= set(names)
    for name in names:
        path = os.path.join(folder, name + ".py")
        tree = ast.parse(open(path, encoding="utf-8").read())
        for node in tree.body:
            if isinstance(node, ast.Import):
                assert not any(a.name.startswith("matplotlib") for a in node.names), name
            if isinstance(node, ast.ImportFrom):
                assert not (node.module or "").startswith("matplotlib"), name
