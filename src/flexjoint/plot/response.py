"""Step responses, and the disturbance response of a loop with and without a DOB.

With a perfect nominal model a DOB passes a disturbance ``d`` at the plant input to
the output through ``P_n (1 - Q)`` (docs/design.md, §1); closed by an outer controller
``K`` (``v = -K y``) the output is

    y / d = P_n / (1 + P_n K)              without the DOB,
    y / d = P_n (1 - Q) / (1 + P_n K)      with it (Lee & Jung, Fig. 7).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from flexjoint.errors import ParameterError
from flexjoint.plot.freq import systems_of

__all__ = ["step", "disturbance_response", "disturbance_transfer", "pd"]


def pd(Kp: float, Kd: float):
    """The PD controller ``K(s) = Kp + Kd s`` [Nm/rad, Nm s/rad] as a transfer function.

    >>> [float(c) for c in pd(50.0, 5.0).num[0][0]]
    [5.0, 50.0]
    """
    import control

    return control.tf([float(Kd), float(Kp)], [1.0])


def _coeffs(sys: Any, name: str) -> tuple[np.ndarray, np.ndarray]:
    import control

    if isinstance(sys, control.StateSpace):
        sys = control.ss2tf(sys)
    if not isinstance(sys, control.TransferFunction) or sys.ninputs != 1 or sys.noutputs != 1:
        raise ParameterError(name, sys, "a SISO control.TransferFunction")
    if sys.dt not in (None, 0):
        raise ParameterError(name, sys, "a continuous-time transfer function")
    return np.atleast_1d(sys.num[0][0]).astype(float), np.atleast_1d(sys.den[0][0]).astype(float)


def _num_den(sys: Any) -> tuple[np.ndarray, np.ndarray]:
    import control

    tf = control.ss2tf(sys) if isinstance(sys, control.StateSpace) else sys
    return np.asarray(tf.num[0][0], float), np.asarray(tf.den[0][0], float)


def disturbance_transfer(Pn: Any, K: Any, Q: Any = None):
    """``y/d`` of the loop above: ``P_n (1 - Q) / (1 + P_n K)``, or without ``Q``
    ``P_n / (1 + P_n K)`` (continuous transfer functions).

    >>> import control
    >>> from flexjoint.design import binomial_q
    >>> G = disturbance_transfer(control.tf([1.0], [2.3, 0.01, 0.0]), pd(50.0, 5.0),
    ...                          binomial_q(2, 0, 0.01))
    >>> abs(float(G.dcgain())) < 1e-12        # a constant load is rejected
    True
    """
    import control

    npn, dpn = _coeffs(Pn, "Pn")
    nk, dk = _coeffs(K, "K")
    num = np.polymul(npn, dk)
    den = np.polyadd(np.polymul(dpn, dk), np.polymul(npn, nk))
    if Q is not None:
        nq, dq = _coeffs(Q, "Q")
        num = np.polymul(num, np.polysub(dq, nq))
        den = np.polymul(den, dq)
    return control.minreal(control.tf(num, den), verbose=False)


def _span(systems: Mapping[str, Any]) -> float:
    """A time span showing the slowest mode settle: 12 / min |Re p| (bounded)."""
    rates: list[float] = []
    for s in systems.values():
        p = np.atleast_1d(s.poles())
        dt = getattr(s, "dt", 0)
        if dt not in (None, 0, True):
            p = np.log(p[np.abs(p) > 1e-12].astype(complex)) / float(dt)
        r = np.abs(p.real)
        rates.extend(float(x) for x in r[r > 1e-9])
    return min(max(12.0 / min(rates), 1e-3), 1e4) if rates else 10.0


def step(
    systems: Any,
    *,
    T: Any = None,
    ylabel: str = "output",
    title: str | None = None,
    ax: Any = None,
):
    """Unit-step responses of continuous and discrete systems (discrete: stairs).

    Parameters
    ----------
    systems : a control system, ``{label: system}`` or a DOB filter set
    T : end time [s] or an array of times (default from the slowest pole)
    ylabel : y axis label
    title : axis title
    ax : an existing Axes

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    A DOB's filter set draws ``Q`` and ``1 - Q``: a constant disturbance is rejected
    when ``Q`` settles at 1 and the sensitivity at 0.

    >>> import control
    >>> from flexjoint.design import binomial_q, dob_filters
    >>> dob = dob_filters(control.tf([1.0], [2.3, 17.0, 0.0]), binomial_q(2, 0, 0.05))
    >>> ax = step(dob).axes[0]
    >>> [(ln.get_label(), round(float(ln.get_ydata()[-1]), 3)) for ln in ax.lines]
    [('Q', 1.0), ('1 - Q', 0.0)]
    """
    import control

    items = systems_of(systems)
    for label, sys in items.items():
        num, den = (np.atleast_1d(x) for x in _num_den(sys))
        if np.trim_zeros(num, "f").size > np.trim_zeros(den, "f").size:
            raise ParameterError(
                f"systems[{label!r}]", sys, "a proper system (numerator degree <= denominator's)"
            )
    tend = _span(items) if T is None or np.ndim(T) else float(T)
    if not (math.isfinite(tend) and tend > 0):
        raise ParameterError("T", T, "a positive end time [s] or an array of times")
    if ax is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(7.0, 3.4), layout="constrained")
        ax = fig.subplots(1, 1)
    else:
        fig = ax.figure
    for k, (label, sys) in enumerate(items.items()):
        dt = getattr(sys, "dt", 0)
        discrete = dt not in (None, 0, True)
        if np.ndim(T):
            times = np.asarray(T, float)
        elif discrete:
            times = np.arange(0.0, tend + float(dt) / 2, float(dt))
        else:
            times = np.linspace(0.0, tend, 1000)
        r = control.step_response(sys, times)
        y = np.asarray(r.outputs, float).ravel()
        color = f"C{k % 10}"
        if discrete:
            ax.step(np.asarray(r.time), y, where="post", color=color, lw=1.2, label=label)
        else:
            ax.plot(np.asarray(r.time), y, color=color, lw=1.3, label=label)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small", loc="best")
    if title:
        ax.set_title(title)
    return fig


def disturbance_response(
    Pn: Any,
    K: Any,
    Q: Any = None,
    *,
    amplitude: float = 1.0,
    T: float | None = None,
    title: str | None = None,
    ax: Any = None,
    inset: bool | None = None,
):
    """Output after a step disturbance of ``amplitude`` [Nm] at the plant input, with the
    outer controller ``K`` alone and with each DOB of ``Q`` (ideal loop, nominal plant;
    see the module text).

    Parameters
    ----------
    Pn : nominal plant [rad/Nm], continuous
    K : outer controller [Nm/rad], e.g. :func:`pd` ``(Kp, Kd)``
    Q : a Q-filter or ``{label: Q}``; None: the loop without a DOB only
    amplitude : disturbance step [Nm]
    T : end time [s] (default from the slowest pole)
    title : axis title
    ax : an existing Axes
    inset : None (default): the responses whose peak is below a tenth of the largest
        (a DOB's, beside the loop without it) are drawn again in an inset at their own
        scale, where they do not lie flat; True: always an inset of all but the largest
        response; False: never

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import control
    >>> from flexjoint.design import kim_q
    >>> Pn = control.tf([1.0], [2.3, 0.01, 0.0])
    >>> fig = disturbance_response(Pn, pd(50.0, 5.0), {"3-2, 10 ms": kim_q("3-2", 0.01, 2.3, 0.01)},
    ...                            amplitude=15.0)
    >>> [ln.get_label() for ln in fig.axes[0].lines]
    ['without DOB', 'DOB 3-2, 10 ms']
    """
    amplitude = float(amplitude)
    systems = {"without DOB": disturbance_transfer(Pn, K) * amplitude}
    if Q is not None:
        qs = dict(Q) if isinstance(Q, Mapping) else {"": Q}
        for label, q in qs.items():
            systems[f"DOB {label}".strip()] = disturbance_transfer(Pn, K, q) * amplitude
    fig = step(
        systems,
        T=T,
        ylabel=f"output [rad] for d = {amplitude:g} Nm",
        title=title or "Response to a step disturbance at the plant input",
        ax=ax,
    )
    main = ax if ax is not None else fig.axes[0]
    if inset is not False:
        _magnify(main, force=inset is True)
    return fig


#: a response whose peak is below this share of the largest is shown in the inset
SMALL = 0.1


def _magnify(ax: Any, force: bool = False) -> Any:
    """An inset axis redrawing the responses of ``ax`` whose peak is below
    :data:`SMALL` of the largest (all but the largest with ``force``) at their own
    scale; it sits in the half the largest response leaves free.  Returns the inset
    (None: nothing is small)."""
    lines = [ln for ln in ax.get_lines() if not ln.get_label().startswith("_")]
    peaks = [float(np.nanmax(np.abs(np.asarray(ln.get_ydata(), float)))) for ln in lines]
    if len(lines) < 2 or not max(peaks) > 0:
        return None
    big = int(np.argmax(peaks))
    small = [
        ln
        for k, (ln, p) in enumerate(zip(lines, peaks))
        if k != big and (force or p < SMALL * peaks[big])
    ]
    if not small:
        return None
    y_big = np.asarray(lines[big].get_ydata(), float)
    lo, hi = ax.get_ylim()
    upper = y_big[-1] < (lo + hi) / 2  # the largest response ends low: the top is free
    ins = ax.inset_axes([0.5, 0.52 if upper else 0.1, 0.47, 0.4])
    for ln in small:
        ins.plot(
            ln.get_xdata(),
            ln.get_ydata(),
            color=ln.get_color(),
            ls=ln.get_linestyle(),
            lw=ln.get_linewidth(),
            drawstyle=ln.get_drawstyle(),
        )
    ins.set_title("magnified: " + ", ".join(ln.get_label() for ln in small), fontsize=7)
    ins.tick_params(labelsize=7)
    ins.grid(True, alpha=0.3)
    return ins
