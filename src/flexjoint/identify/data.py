"""Measured joint data: reading a rig's log (CSV or Parquet), units, validation.

A log has one row per controller tick and named columns:

=========  ===========================================  ==============
column     meaning                                      default unit
=========  ===========================================  ==============
``t``      time of the tick                             s
``u``      motor torque command (or ``tau_m``)          Nm
``theta``  motor angle, link side of the gear           rad
``q``      link angle (optional)                        rad
``tau_s``  joint torque from the JTS (optional)         Nm
``r``      the excitation added to the command          Nm
           (optional; closed-loop experiments)
=========  ===========================================  ==============

Units are given in the header (``theta [deg]``, ``theta[deg]``) or by ``units=``
(``{"theta": "deg"}``); everything is converted to SI.  Every problem is one
:class:`DataError` line naming the column or the row (rows count data rows from 1).

Examples
--------
>>> import numpy as np
>>> d = MeasuredData.from_columns({"t": np.arange(300) * 1e-3, "u": np.zeros(300),
...                                "theta [deg]": np.full(300, 90.0)})
>>> round(float(d.theta[0]), 6), d.Ts
(1.570796, 0.001)
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from flexjoint.errors import ParameterError, did_you_mean

__all__ = [
    "DataError",
    "MeasuredData",
    "COLUMNS",
    "UNITS",
    "MIN_SAMPLES",
    "load_data",
    "parse_units",
    "concat",
]

#: the columns flexjoint reads (``tau_m`` is accepted for ``u``)
COLUMNS = ("t", "u", "theta", "q", "tau_s", "r")
_ALIASES = {"tau_m": "u"}
_KIND = {"t": "time", "u": "torque", "theta": "angle", "q": "angle", "tau_s": "torque"}
_KIND["r"] = "torque"
#: unit name -> (quantity, factor to SI)
UNITS: dict[str, tuple[str, float]] = {
    "s": ("time", 1.0),
    "ms": ("time", 1e-3),
    "us": ("time", 1e-6),
    "rad": ("angle", 1.0),
    "mrad": ("angle", 1e-3),
    "urad": ("angle", 1e-6),
    "deg": ("angle", math.pi / 180.0),
    "rev": ("angle", 2.0 * math.pi),
    "nm": ("torque", 1.0),
    "n m": ("torque", 1.0),
    "n*m": ("torque", 1.0),
    "n.m": ("torque", 1.0),
    "mnm": ("torque", 1e-3),
    "ncm": ("torque", 1e-2),
    "knm": ("torque", 1e3),
}
_SI = {"time": "s", "angle": "rad", "torque": "Nm"}
#: fewest samples any estimator accepts
MIN_SAMPLES = 256
#: largest relative deviation of a time step from the median step
JITTER = 0.01


class DataError(ParameterError):
    """Bad measured data: a missing or misnamed column, a bad row, a unit that does not
    parse.  One line naming the file, the column or the row."""

    def __init__(self, name: str, value: Any, expected: str):
        super().__init__(name, value, expected)
        # the value is a description here, not a Python object: no repr quotes
        Exception.__init__(self, f"{name}: got {value}, expected {expected}")


def _unit_key(text: str) -> str:
    return re.sub(r"\s+", " ", text.strip().lower())


def parse_units(spec: str | Mapping[str, str] | None, where: str = "units") -> dict[str, str]:
    """``{"theta": "deg", ...}`` from ``"theta=deg,u=mNm"`` or a mapping; each unit must
    fit its column's quantity (time, angle, torque).

    >>> parse_units("theta=deg, u=mNm")
    {'theta': 'deg', 'u': 'mNm'}
    """
    if spec is None:
        return {}
    if isinstance(spec, str):
        items: dict[str, str] = {}
        for part in spec.split(","):
            if not part.strip():
                continue
            if "=" not in part:
                raise DataError(where, repr(part.strip()), "COLUMN=UNIT pairs, e.g. theta=deg")
            k, v = part.split("=", 1)
            items[k.strip()] = v.strip()
    else:
        items = {str(k): str(v) for k, v in spec.items()}
    out = {}
    for col, unit in items.items():
        name = _ALIASES.get(col, col)
        if name not in _KIND:
            raise DataError(
                f"{where}: column {col!r}",
                "an unknown column",
                "one of " + ", ".join(COLUMNS) + did_you_mean(col, COLUMNS),
            )
        _factor(name, unit, f"{where}: column {col!r}")
        out[col] = unit
    return out


def _factor(column: str, unit: str, where: str) -> float:
    kind = _KIND[column]
    hit = UNITS.get(_unit_key(unit))
    choices = sorted({k for k, (q, _) in UNITS.items() if q == kind and " " not in k})
    if hit is None or hit[0] != kind:
        raise DataError(
            f"{where} unit",
            repr(unit),
            f"a {kind} unit: " + ", ".join(choices) + did_you_mean(unit, choices),
        )
    return hit[1]


_HEADER = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\[([^\]]*)\]|\(([^)]*)\))?\s*$")


@dataclass(frozen=True)
class MeasuredData:
    """A validated log in SI units, one row per controller tick.

    Attributes
    ----------
    t : times [s], evenly spaced, increasing
    u : motor torque command [Nm] (held until the next tick)
    theta : motor angle [rad]
    q, tau_s, r : link angle [rad], joint torque [Nm], excitation [Nm], or None
    source : where the data came from (file name, or a description)
    units : the unit each column had in the source
    meta : free-form information (a rig simulation stores its truth here)
    """

    t: np.ndarray
    u: np.ndarray
    theta: np.ndarray
    q: np.ndarray | None = None
    tau_s: np.ndarray | None = None
    r: np.ndarray | None = None
    source: str = "data"
    units: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)

    @property
    def Ts(self) -> float:
        """Sample period [s] (the median step, rounded to 12 significant digits)."""
        return float(f"{float(np.median(np.diff(self.t))):.12g}")

    def __len__(self) -> int:
        return int(self.t.size)

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    def has(self, column: str) -> bool:
        return getattr(self, column, None) is not None

    def columns(self) -> dict[str, np.ndarray]:
        """The present columns, in the order of :data:`COLUMNS`."""
        return {c: getattr(self, c) for c in COLUMNS if getattr(self, c) is not None}

    def window(self, t0: float, t1: float) -> MeasuredData:
        """The rows with ``t0 <= t < t1``."""
        k = (self.t >= t0) & (self.t < t1)
        cols: dict[str, Any] = {c: v[k] for c, v in self.columns().items()}
        return replace(self, **cols)

    def split(self, fraction: float = 0.7) -> tuple[MeasuredData, MeasuredData]:
        """(estimation part, held-out validation part): the first ``fraction`` of the
        record and the rest."""
        t_cut = self.t[0] + fraction * (self.t[-1] - self.t[0] + self.Ts)
        return self.window(-math.inf, t_cut), self.window(t_cut, math.inf)

    def to_frame(self) -> Any:
        """A pandas DataFrame with the columns (SI units)."""
        import pandas as pd

        return pd.DataFrame(self.columns())

    def to_csv(self, path: str | os.PathLike) -> None:
        """Write a CSV with SI units in the header (``theta [rad]``), atomically."""
        from flexjoint._io import atomic_write

        cols = self.columns()
        df = self.to_frame()
        df.columns = [f"{c} [{_SI[_KIND[c]]}]" for c in cols]
        atomic_write(path, lambda tmp: df.to_csv(tmp, index=False, float_format="%.10g"))

    def to_parquet(self, path: str | os.PathLike) -> None:
        """Write a Parquet file (SI units, plain column names), atomically."""
        from flexjoint._io import atomic_write

        df = self.to_frame()
        atomic_write(path, lambda tmp: df.to_parquet(tmp, index=False))

    @classmethod
    def from_columns(
        cls,
        columns: Mapping[str, Any],
        units: str | Mapping[str, str] | None = None,
        source: str = "data",
        meta: Mapping[str, Any] | None = None,
        min_samples: int = MIN_SAMPLES,
    ) -> MeasuredData:
        """Validate named columns (header names may carry a unit, ``theta [deg]``) and
        convert them to SI.  Columns flexjoint does not read are ignored."""
        given = parse_units(units, f"{source}: units")
        found: dict[str, tuple[str, Any, str | None]] = {}
        for header, values in columns.items():
            m = _HEADER.match(str(header))
            if not m:
                continue
            raw_name, unit = m.group(1), m.group(2) or m.group(3)
            name = _ALIASES.get(raw_name, raw_name)
            if name not in _KIND:
                continue
            if name in found:
                raise DataError(
                    f"{source}: column {str(header)!r}",
                    "a second column for " + repr(name),
                    "one column per quantity",
                )
            found[name] = (str(header), values, unit.strip() if unit else None)
        missing = [c for c in ("t", "u", "theta") if c not in found]
        if missing:
            c = missing[0]
            names = [str(h) for h in columns]
            label = "'u' (or 'tau_m')" if c == "u" else repr(c)
            raise DataError(
                f"{source}: column {label}",
                "no such column (columns: " + ", ".join(names) + ")",
                f"a column named {label}" + did_you_mean(c, names),
            )
        arrays: dict[str, np.ndarray] = {}
        unit_of: dict[str, str] = {}
        n = None
        for name, (header, values, unit) in found.items():
            explicit = given.get(name, given.get(_raw(header)))
            if explicit is not None and unit is not None and _unit_key(explicit) != _unit_key(unit):
                raise DataError(
                    f"{source}: column {header!r} unit",
                    f"{unit!r} in the header and {explicit!r} in units",
                    "one unit",
                )
            u = explicit or unit or _SI[_KIND[name]]
            factor = _factor(name, u, f"{source}: column {header!r}")
            arr = _numeric(values, header, source)
            if n is not None and arr.size != n:
                raise DataError(
                    f"{source}: column {header!r}", f"{arr.size} rows", f"{n} (as many as 't')"
                )
            n = arr.size
            arrays[name] = arr * factor if factor != 1.0 else arr
            unit_of[name] = u
        t = arrays["t"]
        _check_time(t, source, min_samples)
        return cls(
            t=t - t[0] if t[0] != 0.0 else t,
            u=arrays["u"],
            theta=arrays["theta"],
            q=arrays.get("q"),
            tau_s=arrays.get("tau_s"),
            r=arrays.get("r"),
            source=source,
            units=unit_of,
            meta=dict(meta or {}),
        )


def _raw(header: str) -> str:
    m = _HEADER.match(header)
    return m.group(1) if m else header


def _numeric(values: Any, header: str, source: str) -> np.ndarray:
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        import pandas as pd

        coerced = pd.to_numeric(pd.Series(list(values)), errors="coerce").to_numpy(float)
        bad = int(np.flatnonzero(np.isnan(coerced))[0])
        raise DataError(
            f"{source}: column {header!r}, row {bad + 1}",
            repr(list(values)[bad]),
            "a number",
        ) from None
    if arr.ndim != 1:
        raise DataError(f"{source}: column {header!r}", f"shape {arr.shape}", "one value a row")
    bad_rows = np.flatnonzero(~np.isfinite(arr))
    if bad_rows.size:
        i = int(bad_rows[0])
        raise DataError(
            f"{source}: column {header!r}, row {i + 1}", repr(float(arr[i])), "a finite number"
        )
    return arr


def _check_time(t: np.ndarray, source: str, min_samples: int) -> None:
    if t.size < min_samples:
        raise DataError(f"{source}: column 't'", f"{t.size} samples", f"at least {min_samples}")
    dt = np.diff(t)
    back = np.flatnonzero(dt <= 0.0)
    if back.size:
        i = int(back[0]) + 1
        raise DataError(
            f"{source}: column 't', row {i + 1}",
            f"t = {t[i]:.9g} s after {t[i - 1]:.9g} s",
            "strictly increasing times",
        )
    med = float(np.median(dt))
    off = np.flatnonzero(np.abs(dt - med) > JITTER * med)
    if off.size:
        i = int(off[0]) + 1
        raise DataError(
            f"{source}: column 't', row {i + 1}",
            f"a step of {dt[i - 1]:.6g} s",
            f"evenly spaced times (step {med:.6g} s within {JITTER:.0%}; resample the log)",
        )


def load_data(
    path: str | os.PathLike,
    units: str | Mapping[str, str] | None = None,
    min_samples: int = MIN_SAMPLES,
    joint: int = 0,
) -> MeasuredData:
    """Read a CSV (``.csv``, ``.txt``) or Parquet (``.parquet``, ``.pq``) log.

    flexjoint's own time series (``SimulationResult.to_parquet``, a run directory's
    ``timeseries/*.parquet``: per-joint columns ``theta[0]``, ``u[0]`` ... with their units
    in the file's metadata) are read too: ``joint`` picks the joint.

    Raises :class:`DataError` (one line, naming the column or row) for bad content and
    :class:`OSError` for a missing file.
    """
    p = os.fspath(path)
    name = os.path.basename(p)
    ext = os.path.splitext(p)[1].lower()
    if not os.path.exists(p):
        raise FileNotFoundError(2, "No such file or directory", p)
    import pandas as pd

    if ext in (".parquet", ".pq"):
        try:
            df = pd.read_parquet(p)
        except Exception as e:  # pyarrow's errors have no common base class
            raise DataError(
                name, f"an unreadable Parquet file ({type(e).__name__})", "Parquet"
            ) from None
    elif ext in (".csv", ".txt", ""):
        try:
            df = pd.read_csv(p, comment="#", skipinitialspace=True)
        except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as e:
            first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            raise DataError(name, f"unreadable CSV ({first})", "comma-separated columns") from None
    else:
        raise DataError(name, repr(ext), "a .csv or .parquet file")
    cols = {str(c): df[c].to_numpy() for c in df.columns}
    cols, units = _per_joint_columns(cols, dict(df.attrs.get("units") or {}), units, joint, name)
    return MeasuredData.from_columns(cols, units=units, source=name, min_samples=min_samples)


_JOINT_COLUMN = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)\[(\d+)\]$")


def _per_joint_columns(cols: dict, file_units: dict, units, joint: int, source: str):
    """The columns of one joint of a flexjoint time series (``theta[0]`` -> ``theta``),
    with the units the file records for them (explicit ``units`` win); other logs pass
    through unchanged."""
    per = {h: m for h in cols if (m := _JOINT_COLUMN.match(h))}
    if not per:
        return cols, units
    joints = sorted({int(m.group(2)) for m in per.values()})
    if isinstance(joint, bool) or not isinstance(joint, int) or joint not in joints:
        raise DataError(f"{source}: joint", joint, f"one of the file's joints {joints}")
    out = {h: v for h, v in cols.items() if h not in per}
    found = {}
    for h, m in per.items():
        if int(m.group(2)) == joint:
            out[m.group(1)] = cols[h]
            if h in file_units and _ALIASES.get(m.group(1), m.group(1)) in _KIND:
                found[m.group(1)] = file_units[h]
    if "t" in file_units:
        found["t"] = file_units["t"]
    found.update(parse_units(units, f"{source}: units"))
    return out, found


def concat(records: list[MeasuredData], gap: float | None = None) -> MeasuredData:
    """One record from several of the same sample period, one after the other (times
    shifted so that they stay evenly spaced); the columns every record has, and the
    simulated rigs' segments shifted with them."""
    if not records:
        raise DataError("records", "none", "at least one record")
    Ts = records[0].Ts
    for r in records[1:]:
        if abs(r.Ts - Ts) > 1e-9 * Ts:
            raise DataError(r.source, f"a sample period of {r.Ts:g} s", f"{Ts:g} s like the first")
    cols = [c for c in COLUMNS if all(getattr(r, c) is not None for r in records)]
    out: dict[str, Any] = {c: [] for c in cols}
    segs: list = []
    offset = 0.0
    for r in records:
        for c in cols:
            v = getattr(r, c)
            out[c].append(v + offset if c == "t" else v)
        segs += [(n, a + offset, b + offset) for n, a, b in r.meta.get("segments", [])]
        offset += r.t[-1] - r.t[0] + Ts
    arrays = {c: np.concatenate(v) for c, v in out.items()}
    meta = dict(records[0].meta)
    meta["segments"] = segs
    return MeasuredData(
        t=arrays["t"],
        u=arrays["u"],
        theta=arrays["theta"],
        q=arrays.get("q"),
        tau_s=arrays.get("tau_s"),
        r=arrays.get("r"),
        source=" + ".join(r.source for r in records),
        units=records[0].units,
        meta=meta,
    )
