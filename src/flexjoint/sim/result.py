"""Simulation results: named arrays with units, and conversions to tables."""

from __future__ import annotations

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
        )

    @property
    def n(self) -> int:
        return self.q.shape[1]

    def __len__(self) -> int:
        return self.t.shape[0]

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
        and every block signal; units in ``df.attrs["units"]``."""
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
        df = pd.DataFrame(cols, index=pd.Index(self.t, name="t"))
        df.attrs["units"] = units
        return df

    def to_parquet(self, path) -> None:
        """Write :meth:`to_dataframe` to a Parquet file (atomically: temp file + rename;
        on error no temporary file is left and an existing ``path`` is kept)."""
        from flexjoint._io import atomic_write

        table = self.to_dataframe().reset_index()
        atomic_write(path, lambda tmp: table.to_parquet(tmp, index=False))
