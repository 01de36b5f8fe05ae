"""Figures of a scenario run (matplotlib, Agg, no pyplot): time series per variant,
Bode plots of the Q-filters used, Cartesian errors.  Returned as PNG bytes."""

from __future__ import annotations

import io
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["scenario_figures", "png_bytes", "dob_filters_of", "DobView"]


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
    if len(ax.lines) > 8:  # many lines (joints of variants): the legend beside the axes
        fig.legend(loc="outside right upper", fontsize=6)
    elif ax.lines:
        ax.legend(fontsize=7, ncols=2)
    return fig


@dataclass(frozen=True)
class DobView:
    """The Q-filter of one DOB variant (``label``; ``filter`` names the filter) as drawn
    by the report: ``q`` continuous,
    ``qz`` discrete as the variant runs it (``method`` at its period ``Ts``)."""

    label: str
    filter: str
    q: Any
    qz: Any
    Ts: float
    method: str


def dob_filters_of(sc, variants) -> list[DobView]:
    """The Q-filters of the variants' DOBs (the first joint's), each discretised with
    the variant's own method and period: a classic DOB's ``Q(z)`` is the filter the block
    runs; a motor-side DOB's is ``Q(s)`` discretised with the method of its ``C_0(z)``."""
    from flexjoint.design import discretize, kim_q
    from flexjoint.design.qfilter import kim_nominal_plant, q_from_c
    from flexjoint.scenarios import build
    from flexjoint.sim.controllers import ClassicDOB, MotorDOB

    out = []
    for v in variants:
        var = sc.model.variants[sc.variants.index(v)]
        label = var.label or v
        for c in build.controllers(sc, var):
            if isinstance(c, MotorDOB):
                Ts = 1.0 / c.rate_hz
                Bn = float(np.atleast_1d(np.asarray(c.Bn, float))[0])
                Dn = float(np.atleast_1d(np.asarray(c.Dn, float))[0])
                if c.q is not None:
                    q, what = c.q, "Q"
                elif c.c is not None:
                    q, what = q_from_c(c.c, kim_nominal_plant(Bn, Dn)), "Q of C"
                else:
                    q, what = kim_q(c.order, c.tau, Bn, Dn), f"Kim {c.order}, tau={c.tau:g}"
                qz = discretize(q, Ts, c.method)
                out.append(DobView(label, what, q, qz, Ts, c.method))
            elif isinstance(c, ClassicDOB) and c.q_filter is not None:
                name = c.Q if isinstance(c.Q, str) else "Q"
                tau = f", tau={c.tau:g}" if c.tau is not None else ""
                Ts = 1.0 / c.rate_hz
                out.append(DobView(label, f"{name}{tau}", c.q_filter, c.filters[1], Ts, c.method))
    return out


def _bode_plot(p, sc, variants):
    """|Q|, |1 - Q| and |Q(z)| (top), the phases of Q and Q(z) (bottom) of each DOB
    variant in its colour: Q wide and pale under Q(z), thin and dashed, up to Nyquist."""
    import math

    from matplotlib.figure import Figure

    from flexjoint.design import frequency_response
    from flexjoint.design.plots import line_style
    from flexjoint.design.responses import magnitude_db, phase_deg

    dobs = dob_filters_of(sc, variants)
    if not dobs:
        return None
    poles = [abs(complex(x)) for d in dobs for x in np.atleast_1d(d.q.poles())]
    lo = min(poles) / 100 if poles else 1e-2
    hi = max(max(poles) * 100 if poles else 1e3, max(math.pi / d.Ts for d in dobs))
    w = np.logspace(math.log10(lo), math.log10(hi), 600)
    fig = Figure(figsize=(8.0, 5.4), layout="constrained")
    mag, ph = fig.subplots(2, 1, sharex=True)
    for k, d in enumerate(dobs):
        c = f"C{k % 10}"
        g = frequency_response(d.q, w)
        wz = w[w < math.pi / d.Ts]
        gz = frequency_response(d.qz, wz)
        f, fz = w / (2 * math.pi), wz / (2 * math.pi)
        cont, disc = line_style(False), line_style(True)
        mag.semilogx(f, magnitude_db(g), color=c, label=f"Q {d.label} ({d.filter})", **cont)
        mag.semilogx(f, magnitude_db(1 - g), ":", color=c, lw=1.4, label=f"1 - Q {d.label}")
        mag.semilogx(
            fz, magnitude_db(gz), color=c, label=f"Q(z) {d.method}, Ts = {d.Ts:g} s", **disc
        )
        ph.semilogx(f, phase_deg(g), color=c, **cont)
        ph.semilogx(fz, phase_deg(gz), color=c, **disc)
    for Ts in sorted({d.Ts for d in dobs}):
        for a in (mag, ph):
            a.axvline(
                0.5 / Ts,
                color="k",
                lw=0.8,
                ls="-.",
                alpha=0.6,
                label=f"Nyquist {0.5 / Ts:g} Hz" if a is mag else None,
            )
    mag.set_ylim(bottom=max(mag.get_ylim()[0], -80))
    mag.set_ylabel("magnitude [dB]")
    ph.set_ylabel("phase [deg]")
    ph.set_xlabel("frequency [Hz]")
    for a in (mag, ph):
        a.grid(True, which="both", alpha=0.3)
    mag.legend(fontsize=7)
    fig.suptitle(p.title or "Q-filters", fontsize=10)
    return fig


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
            fig = _bode_plot(p, sc, variants)
        else:
            fig = _cartesian_plot(p, run, variants, labels)
        if fig is not None:
            out.append((p.title or f"plot {i + 1}", png_bytes(fig)))
    return out
