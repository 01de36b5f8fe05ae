"""Time plots of simulation results: series and block signals with their units.

A result is read by its attributes only (``t``, ``n``, ``series(name)``, ``unit(name)``
of :class:`flexjoint.sim.SimulationResult`), so this module does not import the
simulator.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from flexjoint.errors import ParameterError

__all__ = ["plot_signals", "compare", "axis_label", "DEFAULT_SIGNALS"]

#: what ``result.plot()`` shows without arguments
DEFAULT_SIGNALS = ("q", "theta", "u")

_QUANTITY = {
    "rad": "angle",
    "rad/s": "velocity",
    "rad/s²": "acceleration",
    "Nm": "torque",
    "Nm/s": "torque rate",
    "s": "time",
    "–": "ratio",
}


def axis_label(unit: str) -> str:
    """The y label of an axis of signals in ``unit``: ``"angle [rad]"``, ``"torque [Nm]"``.

    >>> axis_label("rad"), axis_label("Nm"), axis_label("")
    ('angle [rad]', 'torque [Nm]', 'value')
    """
    if not unit:
        return "value"
    return f"{_QUANTITY.get(unit, 'value')} [{unit}]"


def _joints(n: int, joints: Any) -> list[int]:
    if joints is None or joints == "all":
        return list(range(n))
    sel = [joints] if isinstance(joints, (int, np.integer)) else list(joints)
    for j in sel:
        if isinstance(j, bool) or not isinstance(j, (int, np.integer)) or not 0 <= j < n:
            raise ParameterError("joints", joints, f"joint indices 0..{n - 1} (or None for all)")
    return [int(j) for j in sel]


def _mask(t: np.ndarray, window: Any) -> np.ndarray:
    if window is None:
        return np.ones(t.shape, bool)
    try:
        t0, t1 = (float(x) for x in window)
    except (TypeError, ValueError):
        raise ParameterError("window", window, "(t0, t1) in seconds") from None
    if not t0 < t1:
        raise ParameterError("window", window, "(t0, t1) with t0 < t1 [s]")
    return (t >= t0) & (t <= t1)


def _signals(signals: Sequence[str]) -> list[str]:
    names = list(signals) if signals else list(DEFAULT_SIGNALS)
    for s in names:
        if not isinstance(s, str):
            raise ParameterError("signals", s, "names of series or block signals (strings)")
    return names


def _groups(result: Any, names: list[str]) -> dict[str, list[str]]:
    """Signals by unit, in the order of first appearance."""
    groups: dict[str, list[str]] = {}
    for s in names:
        groups.setdefault(result.unit(s), []).append(s)
    return groups


def _new_figure(rows: int):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, 0.6 + 2.3 * rows), layout="constrained")
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    return fig, list(axes)


def _finish(ax, ylabel: str) -> None:
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    if ax.lines:
        ax.legend(fontsize="small", loc="best", ncols=2 if len(ax.lines) > 4 else 1)


def plot_signals(
    result: Any,
    signals: Sequence[str] = (),
    *,
    joints: Any = None,
    ax: Any = None,
    window: Any = None,
    label: str | None = None,
):
    """Plot series and block signals of one result against time.

    Parameters
    ----------
    result : a :class:`flexjoint.sim.SimulationResult`
    signals : names (``"q"``, ``"theta_n"``, ``"0.motor_dob.e_n"``); default
        :data:`DEFAULT_SIGNALS`.  Without ``ax`` each unit gets its own axis.
    joints : joint index or indices (default all)
    ax : draw everything on this Axes instead (the y label lists the units)
    window : ``(t0, t1)`` [s]
    label : prefix of the legend entries

    Returns
    -------
    matplotlib.figure.Figure
    """
    names = _signals(signals)
    js = _joints(result.n, joints)
    m = _mask(result.t, window)
    t = result.t[m]
    groups = _groups(result, names)
    if ax is None:
        fig, axes = _new_figure(len(groups))
        targets = dict(zip(groups, axes))
    else:
        fig = ax.figure
        targets = {u: ax for u in groups}
    styles = ["-", "--", ":", "-."]
    for unit, group in groups.items():
        a = targets[unit]
        for si, name in enumerate(group):
            x = result.series(name)
            for j in js:
                text = " ".join(p for p in (label, name) if p) + (f" [{j}]" if result.n > 1 else "")
                # a dash per signal and a wider line under it: a signal drawn over an
                # equal one (theta_n over theta) stays visible
                a.plot(
                    t,
                    x[m, j],
                    styles[si % len(styles)],
                    lw=2.2 if si == 0 else 1.4,
                    label=text,
                )
    if ax is None:
        for unit, a in targets.items():
            _finish(a, axis_label(unit))
        targets[list(groups)[-1]].set_xlabel("t [s]")
    else:
        _finish(ax, " / ".join(axis_label(u) for u in groups))
        ax.set_xlabel("t [s]")
    return fig


def compare(
    results: Sequence[Any] | Mapping[str, Any],
    signals: Sequence[str] | str = ("q",),
    labels: Sequence[str] | None = None,
    *,
    joints: Any = None,
    window: Any = None,
    title: str | None = None,
):
    """Several runs on shared axes: one axis per signal, one colour per run.

    Parameters
    ----------
    results : a list of results, or ``{label: result}``
    signals : one name or several (``("q", "u")``, ``"theta_n"``)
    labels : one label per result (default ``run 1``, ``run 2`` ... or the mapping's keys)
    joints : joint index or indices (default all)
    window : ``(t0, t1)`` [s]
    title : figure title

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from flexjoint.models import FlexibleJointRobot, InertiaLinks, Drive, Step
    >>> from flexjoint.sim import MotorPD, simulate
    >>> robot = FlexibleJointRobot(InertiaLinks((1.0,)), Drive(B=2.3, K=2e4, D=17.0))
    >>> runs = {f"Kc={k:g}": simulate(robot, MotorPD(Kc=k, Kd=5.0), 1.0, reference=Step(0.1))
    ...         for k in (20.0, 50.0)}
    >>> fig = compare(runs, ["q", "u"])
    >>> [ln.get_label() for ln in fig.axes[0].lines]
    ['Kc=20', 'Kc=50']
    """
    if isinstance(results, Mapping):
        labs = list(results.keys()) if labels is None else list(labels)
        runs = list(results.values())
    else:
        runs = list(results)
        labs = [f"run {i + 1}" for i in range(len(runs))] if labels is None else list(labels)
    if not runs:
        raise ParameterError("results", results, "at least one result")
    if len(labs) != len(runs):
        raise ParameterError("labels", labels, f"{len(runs)} labels (one per result)")
    for i, res in enumerate(runs):
        if not (hasattr(res, "t") and hasattr(res, "series")):
            raise ParameterError(f"results[{i}]", res, "a SimulationResult")
    names = [signals] if isinstance(signals, str) else _signals(signals)
    t0 = runs[0].t
    for lab, res in zip(labs, runs):
        if res.t.shape != t0.shape or not np.allclose(res.t, t0, rtol=0, atol=1e-12):
            import warnings

            warnings.warn(
                f"compare: {lab!r} has other sample times than {labs[0]!r} "
                f"({res.t.size} samples over {res.duration:g} s against {t0.size}); each "
                "curve is drawn on its own times",
                stacklevel=2,
            )
            break
    fig, axes = _new_figure(len(names))
    for k, (res, lab) in enumerate(zip(runs, labs)):
        js = _joints(res.n, joints)
        m = _mask(res.t, window)
        for ax, name in zip(axes, names):
            x = res.series(name)
            for jj, j in enumerate(js):
                ax.plot(
                    res.t[m],
                    x[m, j],
                    color=f"C{k % 10}",
                    ls=["-", "--", ":", "-."][jj % 4],
                    # each run thinner than the one before: equal runs stay visible
                    lw=max(2.8 - 0.6 * k, 1.0),
                    zorder=2 + k,
                    label=str(lab) + (f" [{j}]" if res.n > 1 else ""),
                )
    for ax, name in zip(axes, names):
        ax.set_title(name, fontsize="medium", loc="left")
        _finish(ax, axis_label(runs[0].unit(name)))
    axes[-1].set_xlabel("t [s]")
    if title:
        fig.suptitle(title)
    return fig
