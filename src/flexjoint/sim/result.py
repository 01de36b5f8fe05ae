"""Simulation results: named arrays with units, conversions to tables, plots and a
notebook summary."""

from __future__ import annotations

import html
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

UNITS = {
    "t": "s",
    "q": "rad",
    "dq": "rad/s",
    "theta": "rad",
    "dtheta": "rad/s",
    "z": "rad",
    "tau_s": "Nm",
    "tau_f": "Nm",
    "u": "Nm",
    "tau_ext_link": "Nm",
    "tau_ext_motor": "Nm",
    "q_d": "rad",
}

SERIES = tuple(k for k in UNITS if k != "t")


def known_series(name: str, signal_names) -> bool:
    """Is ``name`` a result series, or the full name or last part of one of the block
    signals ``signal_names`` (``"0.motor_dob.theta_n"`` or ``"theta_n"``)?"""
    return name in SERIES or any(k == name or k.endswith("." + name) for k in signal_names)


#: Units of the blocks' logged signals, by the signal's own name (the last part of
#: ``"<i>.<kind>.<name>"``); the names are those the native blocks log
#: (docs/controllers.md, docs/controllers-letien.md).  A name not listed has no unit.
SIGNAL_UNITS = {
    # motor PD, gravity-compensated PD, inertia reshaping (Kim & Chung)
    "e_theta": "rad",
    "theta_d": "rad",
    "g_d": "Nm",
    "tau_c": "Nm",
    "r": "–",
    # Kim & Chung's motor-side DOB
    "theta_n": "rad",
    "dtheta_n": "rad/s",
    "e_n": "rad",
    "tau_a": "Nm",
    "tau_k": "Nm",
    # Lee & Jung's classic DOB
    "d_hat": "Nm",
    "v": "Nm",
    "y": "rad",
    # Le-Tien & Albu-Schäffer's cascade
    "tau_d": "Nm",
    "dtau_d": "Nm/s",
    "ddtau_d": "Nm/s²",
    "e_q": "rad",
    "e_tau": "Nm",
    "xi": "rad s",
    "tau_f_hat": "Nm",
}


@dataclass
class SimulationResult:
    """Time series of one simulation, each an array of shape (samples, n) except ``t``.

    Attributes
    ----------
    t : sample times [s]
    q, dq : link angle [rad] and velocity [rad/s]
    theta, dtheta : motor angle and velocity on the link side [rad], [rad/s]
    z : LuGre bristle deflection [rad]
    tau_s : joint torque [Nm];  tau_f : motor friction torque [Nm]
    u : motor torque applied (after saturation) [Nm]
    tau_ext_link, tau_ext_motor : external torques [Nm]
    q_d : reference [rad]
    signals : every block's logged internal signals, ``"<i>.<kind>.<name>"`` -> (samples, n)
    bus : the sampled bus, with ``log_sampled_bus`` (else empty): one row per controller
        tick, ``"t"`` -> (ticks,) and the bus fields as the controllers saw them
        (``"theta"``, ``"dtheta"``, ``"q"``, ``"dq"``, ``"tau_s"``, ``"dtau_s"``, ``"q_d"``,
        ``"dq_d"``, ``"ddq_d"``, the set-point fields when a block writes them, ``"u"`` the
        command at the end of the tick and ``"u_ff"``) -> (ticks, n); its own keys, apart
        from the true-state series (docs/engine.md)
    diverged : whether the run stopped early; then ``t_diverged`` [s] and ``diverged_state``
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    z: np.ndarray
    tau_s: np.ndarray
    tau_f: np.ndarray
    u: np.ndarray
    tau_ext_link: np.ndarray
    tau_ext_motor: np.ndarray
    q_d: np.ndarray
    signals: dict = field(default_factory=dict)
    diverged: bool = False
    t_diverged: float | None = None
    diverged_state: str | None = None
    meta: dict = field(default_factory=dict)
    bus: dict = field(default_factory=dict)

    units = UNITS

    @classmethod
    def from_core(cls, d: dict, meta: dict[str, Any]) -> SimulationResult:
        kw = {k: np.asarray(d[k]) for k in ("t",) + SERIES}
        return cls(
            **kw,
            signals={k: np.asarray(v) for k, v in d["blocks"].items()},
            diverged=bool(d["diverged"]),
            t_diverged=float(d["t_diverged"]) if d["diverged"] else None,
            diverged_state=str(d["diverged_state"]) if d["diverged"] else None,
            meta=meta,
            bus={k: np.asarray(v) for k, v in d.get("bus", {}).items()},
        )

    @property
    def n(self) -> int:
        return self.q.shape[1]

    def __len__(self) -> int:
        return self.t.shape[0]

    def unit(self, name: str) -> str:
        """The unit of a series (``"q"``: ``"rad"``) or of a block signal, by full name or
        by its own name (``"0.motor_dob.theta_n"`` or ``"theta_n"``: ``"rad"``); ``""``
        when the name has no known unit.

        >>> SimulationResult.unit_of("tau_s"), SimulationResult.unit_of("1.motor_dob.e_n")
        ('Nm', 'rad')
        """
        return self.unit_of(name)

    @staticmethod
    def unit_of(name: str) -> str:
        """:meth:`unit` without a result (the tables :data:`UNITS`, :data:`SIGNAL_UNITS`)."""
        if name in UNITS:
            return UNITS[name]
        return SIGNAL_UNITS.get(name.rsplit(".", 1)[-1], "")

    def series(self, name: str) -> np.ndarray:
        """A logged series (``"q"``, ``"u"``, ...) or a block signal (:meth:`signal`), as a
        (samples, n) array."""
        if name in SERIES:
            return getattr(self, name)
        if isinstance(name, str) and known_series(name, self.signals):
            return self.signal(name)
        from flexjoint.errors import ParameterError, did_you_mean

        known = list(SERIES) + list(self.signals)
        raise ParameterError(
            "signal",
            name,
            "a series ("
            + ", ".join(SERIES)
            + ") or a block signal ("
            + (", ".join(self.signals) or "none logged")
            + ")"
            + (did_you_mean(name, known) if isinstance(name, str) else ""),
        )

    @property
    def duration(self) -> float:
        """Simulated time [s] (up to the divergence for a run that stopped early)."""
        return float(self.t[-1] - self.t[0]) if len(self) else 0.0

    def plot(self, *signals: str, joints=None, ax=None, window=None, label: str | None = None):
        """Plot series or block signals against time, with units and labels.

        Parameters
        ----------
        *signals : names of series (``"q"``, ``"theta"``, ``"u"``, ``"tau_ext_link"``, ...)
            or block signals (``"theta_n"``, ``"0.motor_dob.e_n"``); default
            ``"q", "theta", "u"``.  Signals of one unit share an axis.
        joints : a joint index or a list of them (default all)
        ax : a matplotlib Axes to draw every signal on (default: a new Figure with one
            axis per unit)
        window : ``(t0, t1)`` [s] to show
        label : prefix of the legend entries (e.g. the controller's name)

        Returns
        -------
        matplotlib.figure.Figure

        Examples
        --------
        >>> from flexjoint.models import FlexibleJointRobot, InertiaLinks, Drive, Step
        >>> from flexjoint.sim import MotorPD, simulate
        >>> robot = FlexibleJointRobot(InertiaLinks((1.0,)), Drive(B=2.3, K=2e4, D=17.0))
        >>> r = simulate(robot, MotorPD(Kc=50.0, Kd=5.0), 1.0, reference=Step(0.1))
        >>> fig = r.plot("q", "theta", "u")
        >>> [a.get_ylabel() for a in fig.axes]
        ['angle [rad]', 'torque [Nm]']
        """
        from flexjoint.plot.time import plot_signals

        return plot_signals(self, signals, joints=joints, ax=ax, window=window, label=label)

    def __repr__(self) -> str:
        rates = ", ".join(
            f"{b} {r:g} Hz"
            for b, r in zip(self.meta.get("blocks", ()), self.meta.get("rates_hz", ()))
        )
        end = (
            f", diverged at t = {self.t_diverged:.4g} s ({self.diverged_state})"
            if self.diverged and self.t_diverged is not None
            else ""
        )
        return (
            f"<SimulationResult {self.n} joint{'s' if self.n != 1 else ''}, "
            f"{self.duration:g} s, {len(self)} samples, {len(self.signals)} block signals"
            + (f"; {rates}" if rates else "")
            + end
            + ">"
        )

    def _repr_html_(self) -> str:
        """A summary for notebooks: duration, steps and rates, series and block signals
        with their units, divergence."""
        e = html.escape
        m = self.meta
        dt = float(np.median(np.diff(self.t))) if len(self) > 1 else math.nan
        rows = [
            ("duration", f"{self.duration:g} s ({len(self)} samples, one every {dt:.3g} s)"),
            ("joints", str(self.n)),
        ]
        if "h" in m:
            rows.append(("physics step h", f"{m['h']:g} s, {m.get('integrator', '')}"))
        blocks = list(zip(m.get("blocks", ()), m.get("rates_hz", ())))
        if blocks:
            rows.append(("blocks", ", ".join(f"{b} at {r:g} Hz" for b, r in blocks)))
        rows.append(("series", ", ".join(f"{k} [{UNITS[k]}]" for k in SERIES)))
        sig = ", ".join(f"{k} [{self.unit(k)}]" if self.unit(k) else k for k in self.signals)
        rows.append(("block signals", sig or "none"))
        if self.diverged:
            status = (
                f'<span style="color:#a4161a;font-weight:600">diverged</span> at t = '
                f"{self.t_diverged:.6g} s: {e(str(self.diverged_state))}"
            )
        else:
            status = '<span style="color:#146c2e">finite to the end</span>'
        body = "".join(
            f'<tr><th style="text-align:left;padding-right:1em">{e(k)}</th>'
            f'<td style="text-align:left">{e(v)}</td></tr>'
            for k, v in rows
        )
        body += (
            '<tr><th style="text-align:left;padding-right:1em">state</th>'
            f'<td style="text-align:left">{status}</td></tr>'
        )
        return f"<table><caption><b>SimulationResult</b></caption>{body}</table>" + self._svg()

    def _svg(self) -> str:
        """The small figure of the notebook summary: ``q`` and ``u`` of every joint
        against time (inline SVG, at most 400 points a line); "" for an empty result."""
        if len(self) < 2:
            return ""
        from matplotlib.figure import Figure

        from flexjoint.design.plots import REPR_SIZE, inline_svg

        step = max(1, math.ceil(len(self) / 400))
        t = self.t[::step]
        fig = Figure(figsize=(REPR_SIZE[0] * 1.5, REPR_SIZE[1]), layout="constrained")
        axs = fig.subplots(1, 2)
        for ax, name in zip(axs, ("q", "u")):
            y = getattr(self, name)[::step]
            for j in range(self.n):
                ax.plot(t, y[:, j], color=f"C{j % 10}", lw=1.1, label=f"joint {j + 1}")
            ax.set_xlabel("t [s]", fontsize=8)
            ax.set_ylabel(f"{name} [{UNITS[name]}]", fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(True, alpha=0.3)
        if self.n > 1:
            axs[0].legend(fontsize=7)
        return f"<div>{inline_svg(fig)}</div>"

    def signal(self, name: str) -> np.ndarray:
        """A block signal by full name (``"1.dob.theta_n"``) or by unique suffix
        (``"theta_n"``)."""
        if name in self.signals:
            return self.signals[name]
        hits = [k for k in self.signals if k.endswith("." + name)]
        if len(hits) == 1:
            return self.signals[hits[0]]
        from flexjoint.errors import ParameterError

        raise ParameterError(
            "signal",
            name,
            "one of " + ", ".join(self.signals)
            if not hits
            else "a unique name; candidates: " + ", ".join(hits),
        )

    def to_dataframe(self) -> Any:
        """A wide pandas DataFrame indexed by ``t``: columns ``q[0]``, ``theta[0]``, ...
        and every block signal; units of every column (``""`` for none) in
        ``df.attrs["units"]``, which :meth:`to_parquet` keeps in the file."""
        import pandas as pd

        cols: dict[str, np.ndarray] = {}
        units: dict[str, str] = {}
        for k in SERIES:
            arr = getattr(self, k)
            for j in range(arr.shape[1]):
                cols[f"{k}[{j}]"] = arr[:, j]
                units[f"{k}[{j}]"] = UNITS[k]
        for k, arr in self.signals.items():
            for j in range(arr.shape[1]):
                cols[f"{k}[{j}]"] = arr[:, j]
                units[f"{k}[{j}]"] = self.unit(k)
        df = pd.DataFrame(cols, index=pd.Index(self.t, name="t"))
        df.attrs["units"] = units
        return df

    def to_parquet(self, path) -> None:
        """Write :meth:`to_dataframe` to a Parquet file (atomically: temp file + rename;
        on error no temporary file is left and an existing ``path`` is kept).  The units
        travel in the file: ``pandas.read_parquet(path).attrs["units"]``."""
        from flexjoint._io import atomic_write

        df = self.to_dataframe()
        table = df.reset_index()
        table.attrs["units"] = {"t": UNITS["t"], **df.attrs["units"]}
        atomic_write(path, lambda tmp: table.to_parquet(tmp, index=False))
