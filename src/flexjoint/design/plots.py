"""Plots of DOB designs (matplotlib is imported inside the functions).

The functions build a :class:`matplotlib.figure.Figure` directly, without
``pyplot``, so they work with the Agg backend, in threads and on headless
machines; save with ``fig.savefig("file.png")``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from flexjoint.errors import ParameterError

from . import _poly as P
from .qfilter import q_family
from .responses import magnitude_db, phase_deg

__all__ = ["plot_bode", "plot_tau_sweep", "inline_svg", "magnitude_svg", "line_style"]

#: continuous responses wide and pale, drawn under discrete ones (thin, dashed): a
#: Q(z) that follows its Q(s) never hides it (every frequency plot of flexjoint)
CONTINUOUS_STYLE: dict[str, Any] = {"ls": "-", "lw": 2.8, "alpha": 0.55, "zorder": 2}
DISCRETE_STYLE: dict[str, Any] = {"ls": "--", "lw": 1.2, "alpha": 1.0, "zorder": 3}


def line_style(discrete: bool) -> dict[str, Any]:
    """The matplotlib line style of a continuous or discrete response."""
    return dict(DISCRETE_STYLE if discrete else CONTINUOUS_STYLE)


#: the size [in] of the small figures of the notebook summaries
REPR_SIZE = (4.8, 2.2)


def inline_svg(fig: Any) -> str:
    """The ``<svg>`` element of a matplotlib figure, to inline in HTML (no XML prolog,
    text as paths: nothing to fetch, no font needed)."""
    import io

    buf = io.StringIO()
    fig.savefig(buf, format="svg", metadata={"Date": None})
    text = buf.getvalue()
    return text[text.index("<svg") :]


def magnitude_svg(systems: Mapping[str, Any], title: str) -> str:
    """A small inline-SVG magnitude plot [dB] of ``{label: system}`` against frequency
    [Hz] (a discrete system up to its Nyquist frequency, dashed): the figure of a design's
    notebook summary."""
    from matplotlib.figure import Figure

    items = dict(systems)
    conts = [s for s in items.values() if not s.dt]
    w = _default_omega(conts) if conts else np.logspace(-2, 3, 400)
    w = w[:: max(1, len(w) // 200)]
    fig = Figure(figsize=REPR_SIZE, layout="constrained")
    ax = fig.subplots(1, 1)
    for k, (label, sys) in enumerate(items.items()):
        num, den = P.tf_coeffs(sys)
        if sys.dt:
            ww = w[w < math.pi / sys.dt]
            v = P.evaluate(num, den, np.exp(1j * ww * sys.dt))
            ax.semilogx(
                ww / (2 * math.pi),
                magnitude_db(v),
                color=f"C{k % 10}",
                label=label,
                **line_style(True),
            )
        else:
            v = P.evaluate(num, den, 1j * w)
            ax.semilogx(
                w / (2 * math.pi),
                magnitude_db(v),
                color=f"C{k % 10}",
                label=label,
                **line_style(False),
            )
    ax.set_ylim(bottom=max(ax.get_ylim()[0], -80))
    ax.set_xlabel("frequency [Hz]", fontsize=8)
    ax.set_ylabel("magnitude [dB]", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(title, fontsize=8)
    return inline_svg(fig)


def _default_omega(systems: Sequence[Any]) -> np.ndarray:
    mags = []
    for s in systems:
        _, den = P.tf_coeffs(s)
        r = np.roots(den) if len(den) > 1 else np.array([])
        mags.extend(np.abs(r[np.abs(r) > 0]).tolist())
    if not mags:
        return np.logspace(-2, 3, 800)
    return np.logspace(math.log10(min(mags)) - 2.5, math.log10(max(mags)) + 2.5, 800)


def plot_bode(
    Q: Any | Mapping[str, Any],
    Pn: Any = None,
    *,
    Ts: float | None = None,
    method: str = "zoh",
    omega: Any = None,
    hz: bool = True,
    title: str | None = None,
) -> Any:
    r"""Bode plot of ``Q``, ``1 - Q`` and (with ``Pn``) ``P_n^{-1} Q``.

    Top axis: ``|Q|`` and ``|1 - Q|`` [dB]; middle: phase of ``Q`` [deg];
    bottom (only with ``Pn``): ``|P_n^{-1} Q|`` [dB re 1 N m/rad].  With
    ``Ts`` the discretised filters are overlaid (dashed) up to Nyquist.

    Parameters
    ----------
    Q : control.TransferFunction or mapping of label -> TransferFunction
        One or several continuous Q-filters.
    Pn : control.TransferFunction, optional
        Nominal plant.
    Ts : float, optional
        Sampling period [s] for the discrete overlay.
    method : str
        Discretisation method for the overlay.
    omega : array_like, optional
        Frequencies [rad/s]; default spans the filter poles +- 2.5 decades.
    hz : bool
        Frequency axis in Hz (default, the unit of docs/conventions.md) or rad/s.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure

    References
    ----------
    Lee & Jung Fig. 8 (magnitude of Q); Kim & Chung eq. (3)-(5).

    Examples
    --------
    >>> import control
    >>> from flexjoint.design.qfilter import binomial_q
    >>> fig = plot_bode({"Q20": binomial_q(2, 0, 0.2), "Q31": binomial_q(3, 1, 0.2)},
    ...                 control.tf([0.095], [1, 0, -5.57]), Ts=0.01)
    >>> len(fig.axes)
    3
    """
    from matplotlib.figure import Figure

    from .discretization import discretize
    from .dob import dob_filters

    items = dict(Q) if isinstance(Q, Mapping) else {"Q": Q}
    if not items:
        raise ParameterError("Q", Q, "at least one Q-filter")
    w = _default_omega(list(items.values())) if omega is None else np.asarray(omega, dtype=float)
    x = w / (2 * math.pi) if hz else w
    nrows = 3 if Pn is not None else 2
    fig = Figure(figsize=(7.5, 2.6 * nrows), layout="constrained")
    axes = fig.subplots(nrows, 1, sharex=True)
    for k, (label, q) in enumerate(items.items()):
        color = f"C{k % 10}"
        qn, qd = P.tf_coeffs(q, "Q")
        jw = 1j * w
        qv = P.evaluate(qn, qd, jw)
        axes[0].semilogx(x, magnitude_db(qv), color=color, label=f"{label}", **line_style(False))
        axes[0].semilogx(
            x, magnitude_db(1.0 - qv), color=color, ls=":", lw=1.5, label=f"1 - {label}"
        )
        axes[1].semilogx(x, phase_deg(qv), color=color, label=label, **line_style(False))
        filters = dob_filters(Pn, q) if Pn is not None else None
        if filters is not None:
            pv = P.evaluate(*P.tf_coeffs(filters.pn_inv_q), jw)
            axes[2].semilogx(
                x, magnitude_db(pv), color=color, label=f"Pn^-1 {label}", **line_style(False)
            )
        if Ts is not None:
            wn = w[w < math.pi / Ts]
            z = np.exp(1j * wn * Ts)
            xd = wn / (2 * math.pi) if hz else wn
            qz = discretize(q, Ts, method)
            qzv = P.evaluate(*P.tf_coeffs(qz), z)
            axes[0].semilogx(
                xd, magnitude_db(qzv), color=color, label=f"{label}(z) {method}", **line_style(True)
            )
            if filters is not None:
                pz = discretize(filters.pn_inv_q, Ts, method)
                axes[2].semilogx(
                    xd,
                    magnitude_db(P.evaluate(*P.tf_coeffs(pz), z)),
                    color=color,
                    label=f"Pn^-1 {label}(z)",
                    **line_style(True),
                )
    axes[0].set_ylabel("magnitude [dB]")
    axes[0].set_ylim(bottom=max(axes[0].get_ylim()[0], -100))
    axes[1].set_ylabel("phase of Q [deg]")
    if Pn is not None:
        axes[2].set_ylabel("|Pn^-1 Q| [dB]")
    axes[-1].set_xlabel("frequency [Hz]" if hz else "frequency [rad/s]")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize="small", loc="best")
    if Ts is not None:
        for ax in axes:
            ax.axvline((0.5 / Ts) if hz else math.pi / Ts, color="k", lw=0.8, alpha=0.5)
    if title:
        fig.suptitle(title)
    return fig


def plot_tau_sweep(
    family: str | Callable[[float], Any] = "binomial:2,0",
    taus: Sequence[float] = (0.01, 0.05, 0.1, 0.2, 0.5, 1.13),
    *,
    omega: Any = None,
    hz: bool = True,
    Bn: float | None = None,
    Dn: float | None = None,
    title: str | None = None,
) -> Any:
    r"""Q-filter characteristics against the time constant (Lee & Jung Fig. 8).

    Plots ``|Q(jω)|`` (top) and ``|1 - Q(jω)|`` (bottom) in dB for each ``τ``:
    the smaller ``τ``, the wider the disturbance-rejection band.

    Parameters
    ----------
    family : str or callable
        A spec for :func:`flexjoint.design.qfilter.q_from_spec`
        (``"binomial:2,0"``, ``"kim:3-2"``, ...) or ``tau -> Q``.
    taus : sequence of float
        Time constants [s].
    omega : array_like, optional
        Frequencies [rad/s] (default ``1e-2 .. 1e4``).
    hz : bool
        Frequency axis in Hz (default) or rad/s.
    Bn, Dn : float, optional
        Nominal parameters for a Kim & Chung family.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure

    References
    ----------
    Lee & Jung, Fig. 8 and eq. (19).

    Examples
    --------
    >>> fig = plot_tau_sweep("binomial:3,1", [0.05, 0.2, 1.0])
    >>> len(fig.axes[0].lines)
    3
    """
    from matplotlib.figure import Figure

    make = q_family(family, "family", Bn, Dn)
    label = family if isinstance(family, str) else getattr(family, "__name__", "Q")
    taus = list(taus)
    if not taus:
        raise ParameterError("taus", taus, "at least one time constant")
    w = np.logspace(-2, 4, 800) if omega is None else np.asarray(omega, dtype=float)
    x = w / (2 * math.pi) if hz else w
    fig = Figure(figsize=(7.5, 5.5), layout="constrained")
    ax_q, ax_s = fig.subplots(2, 1, sharex=True)
    for k, tau in enumerate(taus):
        q = make(float(tau))
        v = P.evaluate(*P.tf_coeffs(q, "Q"), 1j * w)
        ax_q.semilogx(x, magnitude_db(v), color=f"C{k % 10}", label=f"tau = {tau:g} s")
        ax_s.semilogx(x, magnitude_db(1.0 - v), color=f"C{k % 10}", label=f"tau = {tau:g} s")
    ax_q.set_ylabel("|Q| [dB]")
    ax_s.set_ylabel("|1 - Q| [dB]")
    ax_q.set_ylim(-80, 10)
    ax_s.set_ylim(-80, 10)
    ax_s.set_xlabel("frequency [Hz]" if hz else "frequency [rad/s]")
    for ax in (ax_q, ax_s):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize="small", loc="best")
    fig.suptitle(title or f"{label}: Q-filter characteristics against tau")
    return fig
