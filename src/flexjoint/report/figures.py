"""Figures of a scenario run (matplotlib, Agg, no pyplot): time series per variant,
Bode plots of the Q-filters used, Cartesian errors.  Returned as PNG bytes."""

from __future__ import annotations

import io
from typing import Any

import numpy as np

__all__ = ["scenario_figures", "png_bytes"]


def png_bytes(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    return buf.getvalue()


def _joints(n: int, joint) -> list[int]:
    if joint == "all":
        return list(range(n))
    return [joint] if isinstance(joint, int) else list(joint)


def _time_plot(p, run, variants, labels):
    from matplotlib.figure import Figure

    from flexjoint.errors import ParameterError
    from flexjoint.scenarios.series import series

    fig = Figure(figsize=(8.0, 3.0 + 0.4 * len(p.series)), layout="constrained")
    ax = fig.subplots(1, 1)
    styles = ["-", "--", ":", "-."]
    for vi, v in enumerate(variants):
        res = run.results.get(v)
        if res is None or len(res) == 0:
            continue
        t = res.t
        m = np.ones_like(t, bool) if p.window is None else (t >= p.window[0]) & (t <= p.window[1])
        for si, expr in enumerate(p.series):
            try:
                x = series(res, expr)
            except ParameterError:
                continue  # this variant does not log that block signal
            for j in _joints(x.shape[1], p.joint):
                lab = (
                    labels[v]
                    + (f" {expr}" if len(p.series) > 1 else "")
                    + (f" [{j + 1}]" if x.shape[1] > 1 else "")
                )
                ax.plot(t[m], x[m, j], styles[si % len(styles)], color=f"C{vi}", lw=1.1, label=lab)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(p.ylabel or ", ".join(p.series))
    ax.grid(True, alpha=0.3)
    ax.set_title(p.title or ", ".join(p.series), fontsize=10)
    if ax.lines:
        ax.legend(fontsize=7, ncols=2)
    return fig


def _q_filters(sc, variants) -> dict:
    """The continuous Q-filters of the variants' DOBs (the first joint's), by label."""
    from flexjoint.design import kim_q
    from flexjoint.scenarios import build
    from flexjoint.sim.controllers import ClassicDOB, MotorDOB

    out = {}
    for v in variants:
        var = sc.model.variants[sc.variants.index(v)]
        label = var.label or v
        for c in build.controllers(sc, var):
            if isinstance(c, MotorDOB) and c.c is None and c.q is None:
                Bn = np.atleast_1d(np.asarray(c.Bn, float))[0]
                Dn = np.atleast_1d(np.asarray(c.Dn, float))[0]
                out[f"{label} (Kim {c.order}, tau={c.tau:g})"] = kim_q(c.order, c.tau, Bn, Dn)
            elif isinstance(c, ClassicDOB) and c.q_filter is not None:
                name = c.Q if isinstance(c.Q, str) else "Q"
                tau = f", tau={c.tau:g}" if c.tau is not None else ""
                out[f"{label} ({name}{tau})"] = c.q_filter
    return out


def _bode_plot(p, sc, variants, Ts):
    from flexjoint.design.plots import plot_bode

    qs = _q_filters(sc, variants)
    if not qs:
        return None
    return plot_bode(qs, Ts=Ts, hz=True, title=p.title or "Q-filters")


def _cartesian_plot(p, run, variants, labels):
    from matplotlib.figure import Figure

    from flexjoint.scenarios.kinematics import cartesian_error

    fig = Figure(figsize=(8.0, 3.2), layout="constrained")
    ax = fig.subplots(1, 1)
    for vi, v in enumerate(variants):
        res = run.results.get(v)
        if res is None or len(res) == 0 or res.diverged:
            continue
        e = cartesian_error(res, run.scenario)
        ax.plot(res.t, e * 1e3, color=f"C{vi}", lw=1.1, label=labels[v])
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|x_d - x| [mm]")
    ax.grid(True, alpha=0.3)
    ax.set_title(p.title or "End-effector position error", fontsize=10)
    if ax.lines:
        ax.legend(fontsize=7)
    return fig


def scenario_figures(run) -> list[tuple[str, bytes]]:
    """``[(title, png bytes), ...]`` for the ``[[plots]]`` of a scenario run."""
    sc = run.scenario
    labels = {v.name: (v.label or v.name) for v in sc.model.variants}
    out = []
    for i, p in enumerate(sc.model.plots):
        variants = [v for v in (p.variants or sc.variants) if v in run.results or p.kind == "bode"]
        if p.kind == "time":
            fig = _time_plot(p, run, variants, labels)
        elif p.kind == "bode":
            Ts = _dob_period(sc, variants)
            fig = _bode_plot(p, sc, variants, Ts)
        else:
            fig = _cartesian_plot(p, run, variants, labels)
        if fig is not None:
            out.append((p.title or f"plot {i + 1}", png_bytes(fig)))
    return out


def _dob_period(sc, variants) -> Any:
    """The sampling period [s] of the first DOB among the variants (None: no DOB)."""
    from flexjoint.scenarios import build
    from flexjoint.sim.controllers import ClassicDOB, MotorDOB

    for v in variants:
        var = sc.model.variants[sc.variants.index(v)]
        for c in build.controllers(sc, var):
            if isinstance(c, (MotorDOB, ClassicDOB)):
                return 1.0 / c.rate_hz
    return None
