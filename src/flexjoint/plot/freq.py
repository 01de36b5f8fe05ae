"""Bode and Nyquist plots of continuous and discrete systems and of DOB filter sets.

Responses come from :func:`flexjoint.design.responses.frequency_response` (``s = jω``
for a continuous system, ``z = e^{jωTs}`` for a discrete one, drawn dashed up to its
Nyquist frequency ``1/(2 Ts)``).  Frequency axes are in Hz unless ``hz=False``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from flexjoint.design.dob import DiscreteDOB, DOBFilters
from flexjoint.design.plots import line_style
from flexjoint.design.responses import frequency_response, magnitude_db, phase_deg, sensitivity
from flexjoint.errors import ParameterError

__all__ = ["bode", "nyquist", "systems_of", "default_omega", "line_style"]


def systems_of(systems: Any) -> dict[str, Any]:
    """``{label: system}`` of what the plot functions accept: one system, a mapping of
    them, or a DOB filter set (:class:`flexjoint.design.dob.DOBFilters`: ``Q``, ``1 - Q``;
    :class:`flexjoint.design.dob.DiscreteDOB`: ``Q(z)``, ``1 - Q(z)``)."""
    if isinstance(systems, DOBFilters):
        return {"Q": systems.q, "1 - Q": systems.sensitivity}
    if isinstance(systems, DiscreteDOB):
        return {f"Q(z) {systems.method}": systems.q, "1 - Q(z)": sensitivity(systems.q)}
    if isinstance(systems, Mapping):
        out: dict[str, Any] = {}
        for k, v in systems.items():
            if isinstance(v, (DOBFilters, DiscreteDOB)):
                out.update({f"{k}: {kk}": vv for kk, vv in systems_of(v).items()})
            else:
                out[str(k)] = _lti(f"systems[{k!r}]", v)
        if not out:
            raise ParameterError("systems", systems, "at least one system")
        return out
    return {"G": _lti("systems", systems)}


def _lti(name: str, sys: Any) -> Any:
    """``sys`` if it is a python-control system, else a one-line ParameterError."""
    import control

    if not isinstance(sys, (control.TransferFunction, control.StateSpace)):
        raise ParameterError(
            name, sys, "a control.TransferFunction or StateSpace, a mapping of them, or a DOB"
        )
    return sys


def _dt(sys: Any) -> float:
    dt = getattr(sys, "dt", 0)
    return 0.0 if dt in (None, True, False, 0) else float(dt)


def default_omega(systems: Mapping[str, Any], points: int = 600) -> np.ndarray:
    """Frequencies [rad/s] spanning the systems' poles and zeros +- 2 decades (capped at
    the Nyquist frequency of a discrete system)."""
    mags: list[float] = []
    nyq = []
    for s in systems.values():
        dt = _dt(s)
        if dt:
            nyq.append(math.pi / dt)
            roots = np.concatenate([np.atleast_1d(s.poles()), np.atleast_1d(s.zeros())])
            roots = roots[np.abs(roots) > 1e-12]
            cont = np.log(roots.astype(complex)) / dt
        else:
            cont = np.concatenate([np.atleast_1d(s.poles()), np.atleast_1d(s.zeros())])
        a = np.abs(cont)
        mags.extend(float(x) for x in a[(a > 1e-9) & np.isfinite(a)])
    lo = min(mags) / 100 if mags else 1e-2
    hi = max(mags) * 100 if mags else 1e3
    if nyq:
        hi = max(hi, max(nyq))
    return np.logspace(math.log10(lo), math.log10(hi), points)


def bode(
    systems: Any,
    *,
    omega: Any = None,
    hz: bool = True,
    phase: bool = True,
    title: str | None = None,
    axes: Any = None,
):
    """Bode plot: magnitude [dB] and (with ``phase``) phase [deg] of each system.

    Parameters
    ----------
    systems : a control system, ``{label: system}``, or a DOB filter set; continuous
        systems are drawn solid, wide and pale, discrete ones thin and dashed on top
        up to their Nyquist frequency (marked by a vertical line), so that neither hides
        the other
    omega : frequencies [rad/s] (default :func:`default_omega`)
    hz : frequency axis in Hz (default) or rad/s
    phase : draw the phase axis
    title : figure title
    axes : existing Axes to draw on (one, or two with ``phase``)

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from flexjoint.design import binomial_q, discretize
    >>> q = binomial_q(3, 1, 0.2)
    >>> fig = bode({"Q31": q, "Q31 zoh": discretize(q, 0.01, "zoh")})
    >>> [a.get_ylabel() for a in fig.axes]
    ['magnitude [dB]', 'phase [deg]']
    """
    items = systems_of(systems)
    w = default_omega(items) if omega is None else np.asarray(omega, dtype=float)
    if w.ndim != 1 or w.size < 2 or np.any(w <= 0):
        raise ParameterError("omega", omega, "at least two positive frequencies [rad/s]")
    scale = 1 / (2 * math.pi) if hz else 1.0
    if axes is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(7.5, 5.2 if phase else 3.0), layout="constrained")
        axs = list(fig.subplots(2 if phase else 1, 1, sharex=True, squeeze=False)[:, 0])
    else:
        axs = list(np.atleast_1d(axes))
        if len(axs) != (2 if phase else 1):
            raise ParameterError("axes", axes, f"{2 if phase else 1} Axes")
        fig = axs[0].figure
    nyquists = set()
    for k, (label, sys) in enumerate(items.items()):
        dt = _dt(sys)
        ww = w[w < math.pi / dt] if dt else w
        g = frequency_response(sys, ww)
        color = f"C{k % 10}"
        for a, y in zip(axs, (magnitude_db(g), phase_deg(g))):
            a.semilogx(ww * scale, y, color=color, label=label, **line_style(bool(dt)))
        if dt:
            nyquists.add(math.pi / dt)
    for wn in sorted(nyquists):
        for a in axs:
            a.axvline(
                wn * scale,
                color="k",
                lw=0.8,
                alpha=0.5,
                ls=":",
                label=(
                    f"Nyquist {wn * scale:.4g} {'Hz' if hz else 'rad/s'}" if a is axs[0] else None
                ),
            )
    axs[0].set_ylabel("magnitude [dB]")
    if phase:
        axs[1].set_ylabel("phase [deg]")
    axs[-1].set_xlabel("frequency [Hz]" if hz else "frequency [rad/s]")
    for a in axs:
        a.grid(True, which="both", alpha=0.3)
    axs[0].legend(fontsize="small", loc="best")
    if title:
        fig.suptitle(title)
    return fig


def nyquist(
    systems: Any,
    *,
    omega: Any = None,
    title: str | None = None,
    ax: Any = None,
    max_magnitude: float = 20.0,
    indent_radius: float = 1e-4,
):
    """Nyquist plot of open loops on the indented Nyquist contour, as python-control
    draws it, from :func:`flexjoint.design.analysis.nyquist_data` (one computation for
    this plot and the app's loop view).

    The contour is ``s = jω`` (``z = e^{jωTs}`` for a discrete loop) bent around the
    poles on it (integrators, undamped modes) by small half circles; their far-out image
    (``|L| > max_magnitude``) is drawn dashed, compressed onto a ring just outside
    ``max_magnitude``, so the axes keep a readable scale.  ω > 0 is solid, ω < 0 (the
    mirror image) dotted, arrows show increasing ω; the critical point −1 and the region
    ``|1 + L| < 0.5`` (sensitivity above 6 dB) are marked.  The legend gives each loop's
    clockwise encirclements of −1, ``N``, its open-loop poles outside the stable region,
    ``P``, and the closed loop's, ``Z = N + P``; the numbers are also in the figure's
    attribute ``nyquist_data`` (``{label: NyquistData}``).

    Parameters
    ----------
    systems : a control system (an open loop ``L``), ``{label: system}`` or a DOB
        filter set; a discrete system is evaluated on the unit circle up to Nyquist
    omega : frequencies [rad/s] whose range (smallest positive to largest) and count
        set the contour's grid (default: the loop's poles and zeros +- 2 decades)
    title : figure title
    ax : an existing Axes
    max_magnitude : ``|L|`` beyond which the curve is drawn compressed
    indent_radius : radius [rad/s] of the contour's half circles

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import control
    >>> fig = nyquist({"L": control.tf([2.0], [1.0, 1.0, 0.0])})   # an integrator
    >>> fig.axes[0].get_xlabel(), fig.nyquist_data["L"].count
    ('Re', 0)
    """
    from flexjoint.design.nyquist import nyquist_data

    items = systems_of(systems)
    limits, points = None, 1500
    if omega is not None:
        w = np.asarray(omega, dtype=float)
        if w.ndim != 1 or w.size < 2 or np.any(w < 0) or not np.all(np.isfinite(w)):
            raise ParameterError("omega", omega, "at least two non-negative frequencies [rad/s]")
        wp = w[w > 0]
        if wp.size < 2 or wp.min() >= wp.max():
            raise ParameterError("omega", omega, "at least two positive frequencies [rad/s]")
        limits, points = (float(wp.min()), float(wp.max())), max(int(w.size), 10)
    if ax is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(5.5, 5.0), layout="constrained")
        ax = fig.subplots(1, 1)
    else:
        fig = ax.figure
    from matplotlib.patches import Circle

    ax.add_patch(Circle((-1.0, 0.0), 0.5, color="C3", alpha=0.12, lw=0, label="|1 + L| < 0.5"))
    data = {}
    for k, (label, sys) in enumerate(items.items()):
        d = nyquist_data(
            sys,
            omega_limits=limits,
            points=points,
            max_magnitude=max_magnitude,
            indent_radius=indent_radius,
        )
        data[label] = d
        pos = d.omega >= 0
        g = d.scaled[pos]
        near = np.where(d.far[pos], np.nan, g)
        farc = np.where(d.far[pos], g, np.nan)
        color = f"C{k % 10}"
        text = f"{label}: N = {d.count}, P = {d.open_loop_unstable}, Z = {d.closed_loop_unstable}"
        ax.plot(near.real, near.imag, color=color, lw=1.3, label=text)
        ax.plot(near.real, -near.imag, ":", color=color, lw=1.0)
        if np.any(d.far[pos]):
            ax.plot(farc.real, farc.imag, "--", color=color, lw=1.0, alpha=0.7)
            ax.plot(farc.real, -farc.imag, "--", color=color, lw=0.8, alpha=0.5)
        ok = np.nonzero(~d.far[pos])[0]
        for frac in (0.3, 0.7):  # direction of increasing frequency
            if ok.size > 4:
                i = ok[int(frac * (ok.size - 2))]
                for sgn in (1.0, -1.0):
                    a, b = (g[i], g[i + 1]) if sgn > 0 else (g[i + 1], g[i])
                    ax.annotate(
                        "",
                        xy=(b.real, sgn * b.imag),
                        xytext=(a.real, sgn * a.imag),
                        arrowprops={"arrowstyle": "->", "color": color},
                    )
    ax.plot([-1.0], [0.0], "r+", ms=12, mew=2, label="-1")
    ax.axhline(0.0, color="k", lw=0.6, alpha=0.5)
    ax.axvline(0.0, color="k", lw=0.6, alpha=0.5)
    ax.set_xlabel("Re")
    ax.set_ylabel("Im")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small", loc="best")
    if title:
        ax.set_title(title)
    setattr(fig, "nyquist_data", data)  # noqa: B010  (a Figure has no such field)
    return fig
