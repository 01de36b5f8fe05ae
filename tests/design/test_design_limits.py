"""Bounded design inputs: tau, filter orders, the command line's options and output
paths are refused with one line before any work (docs/design.md, section 6)."""

from __future__ import annotations

import argparse

import pytest

from flexjoint.design import MAX_Q_ORDER, TAU_RANGE, cli
from flexjoint.design.qfilter import binomial_q, butterworth_q, kim_q, q_from_spec
from flexjoint.design.specs import parse_q_spec
from flexjoint.errors import ParameterError


def _design(argv, capsys):
    top = argparse.ArgumentParser(prog="flexjoint")
    cli.register(top.add_subparsers(dest="command"))
    try:
        args = top.parse_args(["design", *argv])
        rc = args.func(args)
    except SystemExit as exc:
        rc = exc.code
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.mark.parametrize("tau", [1e300, 1e-300, 1e-7, 2e4])
def test_tau_outside_its_range_is_refused_by_every_family(tau):
    for build in (
        lambda: binomial_q(2, 0, tau),
        lambda: butterworth_q(3, tau),
        lambda: kim_q("3-1", tau, 2.3, 0.01),
        lambda: q_from_spec("Q31", tau),
    ):
        with pytest.raises(ParameterError, match=r"^tau: got .*expected a time constant in"):
            build()


def test_tau_at_the_ends_of_its_range_builds_a_filter():
    for tau in TAU_RANGE:
        Q = binomial_q(3, 1, tau)
        den = Q.den[0][0]
        assert den[0] == 1.0 and all(abs(c) < float("inf") for c in den)


@pytest.mark.parametrize(
    "spec, name",
    [("binomial:500,0", "m"), ("binomial:11,0", "m"), ("butterworth:500", "order")],
)
def test_orders_above_the_limit_are_refused_by_the_python_api(spec, name):
    with pytest.raises(ParameterError, match=rf"^{name}: got \d+, expected an integer in 1\.\.10"):
        q_from_spec(spec, 0.1)
    with pytest.raises(ParameterError):
        parse_q_spec(spec)


def test_the_largest_order_builds():
    assert parse_q_spec(f"binomial:{MAX_Q_ORDER},0") == ("binomial", (MAX_Q_ORDER, 0))
    assert len(binomial_q(MAX_Q_ORDER, 0, 0.1).den[0][0]) == MAX_Q_ORDER + 1
    with pytest.raises(ParameterError, match="^order: got 11"):
        butterworth_q(MAX_Q_ORDER + 1, 0.1)


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["qfilter", "--q", "Q20", "--tau", "1e300"], "--tau: got 1e+300, expected a time"),
        (["qfilter", "--q", "Q20", "--tau", "1e-300"], "--tau: got 1e-300, expected a time"),
        (["qfilter", "--q", "Q20", "--tau", "0.2", "--ts", "-1"], "--ts: got -1.0"),
        (["qfilter", "--q", "Q20", "--tau", "0.2", "--ts", "nan"], "--ts: got nan"),
        (["qfilter", "--q", "binomial:500,0", "--tau", "0.2"], "m: got 500"),
        (["qfilter", "--q", "Q20", "--tau", "0.2", "--bn", "-2"], "--bn: got -2.0"),
        (["qfilter", "--q", "kim:3-1", "--tau", "0.2", "--bn", "1", "--dn", "-1"], "--dn"),
        (
            ["qfilter", "--q", "Q20", "--tau", "0.2", "--ts", "0.01", "--prewarp-hz", "0"],
            "--prewarp-hz: got 0.0",
        ),  # fmt: skip
        (["qfilter", "--q", "Q20", "--tau", "0.2", "--method", "exact"], "--method: got 'exact'"),
    ],
)
def test_cli_bad_numbers_one_line_exit_2(argv, needle, capsys):
    rc, out, err = _design(argv, capsys)
    assert rc == 2 and out == ""
    assert err.count("\n") == 1 and needle in err and "Traceback" not in err


def test_cli_plot_path_is_checked_before_the_design(tmp_path, capsys, monkeypatch):
    """A folder that does not exist, a folder, or a format matplotlib cannot write is
    one line before any design work (the design functions are never called)."""
    import flexjoint.design.qfilter as qf

    def boom(*a, **k):
        raise AssertionError("the design ran before the output path was checked")

    monkeypatch.setattr(qf, "q_from_spec", boom)
    base = ["qfilter", "--q", "Q20", "--tau", "0.2", "--plot"]
    for plot, needle in (
        (str(tmp_path / "nope" / "q.png"), "a file in an existing folder"),
        (str(tmp_path), "(it is a folder)"),
        (str(tmp_path / "q.nosuchformat"), "a file name ending in"),
        (str(tmp_path / "q"), "a file name ending in"),
    ):
        rc, out, err = _design(base + [plot], capsys)
        assert rc == 2 and err.count("\n") == 1 and f"--plot: got {plot!r}" in err, err
        assert needle in err
    assert list(tmp_path.iterdir()) == []


def test_cli_plot_path_that_is_fine_still_writes(tmp_path, capsys):
    target = tmp_path / "q.png"
    rc, out, err = _design(["qfilter", "--q", "Q20", "--tau", "0.2", "--plot", str(target)], capsys)
    assert rc == 0 and target.stat().st_size > 0
