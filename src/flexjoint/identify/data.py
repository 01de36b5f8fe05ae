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
    "MAX_COLUMNS",
    "load_data",
    "sample_period",
    "parse_units",
    "concat",
    "stamp_stats",
    "split_latency",
    "check_latency",
]

#: the columns flexjoint reads (``tau_m`` is accepted for ``u``)
COLUMNS = ("t", "u", "theta", "q", "tau_s", "r", "dtheta", "dq")
_ALIASES = {"tau_m": "u"}
_KIND = {"t": "time", "u": "torque", "theta": "angle", "q": "angle", "tau_s": "torque"}
_KIND.update({"r": "torque", "dtheta": "velocity", "dq": "velocity"})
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
    "rad/s": ("velocity", 1.0),
    "deg/s": ("velocity", math.pi / 180.0),
    "rpm": ("velocity", 2.0 * math.pi / 60.0),
}
_SI = {"time": "s", "angle": "rad", "torque": "Nm", "velocity": "rad/s"}
#: fewest samples any estimator accepts
MIN_SAMPLES = 256
#: largest relative deviation of a time step from the median step
JITTER = 0.01
#: a step longer than this many median steps is a gap
GAP = 3.0
#: most columns a log may have (a flexjoint time series has about 15 a joint); a wider
#: file is refused from its header, before any row is read
MAX_COLUMNS = 10_000
#: longest header line read [bytes]
MAX_HEADER_BYTES = 1 << 20


def sample_period(t: np.ndarray) -> float:
    """The sample period [s] of the times ``t``, as reported and used by the fits.

    The median step, snapped to the value with the fewest significant digits (one to
    six) that lies within the stamps' jitter of it: the median absolute deviation of the
    steps from the median, or 1e-9 of it when the steps are all but equal.  Stamps
    written with ten digits give steps like 0.000500000000102 s, reported as 0.0005 s;
    a period with no short form within the jitter (1/3 ms) keeps nine digits.

    >>> sample_period(np.round(np.arange(1000) * 5e-4 + 123.4, 10))
    0.0005
    >>> sample_period(np.arange(1000) / 3000.0)
    0.000333333333
    """
    dt = np.diff(np.asarray(t, dtype=float))
    med = float(np.median(dt))
    tol = max(float(np.median(np.abs(dt - med))), 1e-9 * abs(med))
    for digits in range(1, 7):
        short = float(f"{med:.{digits}g}")
        if abs(short - med) <= tol:
            return short
    return float(f"{med:.9g}")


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
    t : times [s], increasing; a real robot's stamps may jitter (:attr:`uneven`):
        the time-domain friction fit uses them as they are, the frequency-domain
        estimators take :meth:`resampled`
    u : motor torque command [Nm] (held until the next tick)
    theta : motor angle [rad]
    q, tau_s, r : link angle [rad], joint torque [Nm], excitation [Nm], or None
    dtheta, dq : measured motor and link velocity [rad/s], or None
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
    dtheta: np.ndarray | None = None
    dq: np.ndarray | None = None

    @property
    def uneven(self) -> bool:
        """Whether a step differs from the median step by more than 1 %."""
        return bool(stamp_stats(self.t)["uneven"])

    def stamp_stats(self) -> dict[str, Any]:
        """The statistics of the time stamps (:func:`stamp_stats`)."""
        return stamp_stats(self.t)

    def resampled(self, Ts: float | None = None) -> MeasuredData:
        """The log on an even grid of step ``Ts`` (default :attr:`Ts`) over the same
        span: measurements (angles, torques, velocities) interpolated linearly, the
        commands ``u`` and ``r`` held (the value in force at each new stamp).
        ``meta["resampled"]`` holds the stamps' statistics before."""
        Ts = self.Ts if Ts is None else float(Ts)
        n = int(math.floor((self.t[-1] - self.t[0]) / Ts + 1e-9)) + 1
        t = self.t[0] + Ts * np.arange(n)
        held = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.t.size - 1)
        cols: dict[str, Any] = {"t": t}
        for c, v in self.columns().items():
            if c == "t":
                continue
            cols[c] = v[held] if c in ("u", "r") else np.interp(t, self.t, v)
        meta = dict(self.meta)
        meta["resampled"] = self.stamp_stats()
        return replace(self, **cols, meta=meta)

    @property
    def Ts(self) -> float:
        """Sample period [s]: the median step snapped within the jitter
        (:func:`sample_period`)."""
        return sample_period(self.t)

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
        _check_required(found, [str(h) for h in columns], source)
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
            dtheta=arrays.get("dtheta"),
            dq=arrays.get("dq"),
        )


def _check_required(found: Any, names: list[str], source: str) -> None:
    """Raise naming the first of ``t``, ``u``, ``theta`` not in ``found`` (the header's
    names listed, the first 20 of a wide one)."""
    missing = [c for c in ("t", "u", "theta") if c not in found]
    if not missing:
        return
    c = missing[0]
    label = "'u' (or 'tau_m')" if c == "u" else repr(c)
    shown = ", ".join(names[:20]) + (f", ... ({len(names)} in all)" if len(names) > 20 else "")
    raise DataError(
        f"{source}: column {label}",
        "no such column (columns: " + shown + ")",
        f"a column named {label}" + did_you_mean(c, names),
    )


def stamp_stats(t: np.ndarray) -> dict[str, Any]:
    """Statistics of a log's time stamps: median, smallest and largest step [s], RMS
    jitter about the median [s], the number of gaps (steps over :data:`GAP` median
    steps), the largest gap and their sum [s], and whether any step is off the median by
    more than :data:`JITTER`."""
    dt = np.diff(np.asarray(t, float))
    med = float(np.median(dt))
    return {
        "median_step_s": med,
        "min_step_s": float(dt.min()),
        "max_step_s": float(dt.max()),
        "jitter_rms_s": float(np.sqrt(np.mean((dt - med) ** 2))),
        "gaps": int(np.count_nonzero(dt > GAP * med)),
        "largest_gap_s": float(dt.max()) if np.any(dt > GAP * med) else 0.0,
        "gap_total_s": float(np.sum(dt[dt > GAP * med])),
        "uneven": bool(np.any(np.abs(dt - med) > JITTER * med)),
    }


def gap_stretches(t: np.ndarray) -> list[tuple[int, int]]:
    """The row ranges ``[k0, k1)`` of a log between its gaps (steps over :data:`GAP`
    median steps), in time order."""
    dt = np.diff(np.asarray(t, float))
    cut = np.flatnonzero(dt > GAP * float(np.median(dt))) + 1
    edges = [0, *cut.tolist(), int(np.asarray(t).size)]
    return [(a, b) for a, b in zip(edges[:-1], edges[1:])]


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


def check_increasing(
    t: np.ndarray, where: str, item: str, value: str, expected: str, fmt: str = ".9g"
) -> None:
    """A :class:`DataError` at the first sample of ``t`` that is not after the one before
    it: ``"<where>, <item> <k>: got <value><t_k> s after <t_k-1> s, expected <expected>"``
    (``k`` counts from 1, the times are printed with ``fmt``)."""
    back = np.flatnonzero(np.diff(t) <= 0.0)
    if back.size:
        i = int(back[0]) + 1
        raise DataError(
            f"{where}, {item} {i + 1}",
            f"{value}{t[i]:{fmt}} s after {t[i - 1]:{fmt}} s",
            expected,
        )


def _check_time(t: np.ndarray, source: str, min_samples: int) -> None:
    if t.size < min_samples:
        raise DataError(f"{source}: column 't'", f"{t.size} samples", f"at least {min_samples}")
    check_increasing(t, f"{source}: column 't'", "row", "t = ", "strictly increasing times")
    # uneven (jittered) stamps are a real robot's: kept, reported by
    # MeasuredData.stamp_stats, resampled only by the estimators that need an even step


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
    if os.path.isdir(p):
        raise DataError(name, "a folder", "a .csv or .parquet file")
    import pandas as pd

    if ext in (".parquet", ".pq"):
        names = _parquet_names(p, name)
        keep = _wanted(names, joint, name)
        try:
            df = pd.read_parquet(p, columns=[names[i] for i in keep])
        except Exception as e:  # pyarrow's errors have no common base class
            raise DataError(
                name, f"an unreadable Parquet file ({type(e).__name__})", "Parquet"
            ) from None
    elif ext in (".csv", ".txt", ""):
        names = _csv_header(p, name)
        keep = _wanted(names, joint, name)
        try:
            df = pd.read_csv(p, comment="#", skipinitialspace=True, usecols=keep)
        except (
            pd.errors.ParserError,
            pd.errors.EmptyDataError,
            UnicodeDecodeError,
            ValueError,
        ) as e:
            first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            raise DataError(name, f"unreadable CSV ({first})", "comma-separated columns") from None
    else:
        raise DataError(name, repr(ext), "a .csv or .parquet file")
    cols = {str(c): df[c].to_numpy() for c in df.columns}
    cols, units = _per_joint_columns(cols, dict(df.attrs.get("units") or {}), units, joint, name)
    return MeasuredData.from_columns(cols, units=units, source=name, min_samples=min_samples)


def _csv_header(path: str, source: str) -> list[str]:
    """The column names of a CSV log: its first line that is not blank or a ``#``
    comment, split as pandas splits it (at most :data:`MAX_HEADER_BYTES` are read)."""
    import csv

    with open(path, "rb") as f:
        while True:
            raw = f.readline(MAX_HEADER_BYTES + 1)
            if not raw:
                raise DataError(source, "no header line", "a CSV header of column names")
            if len(raw) > MAX_HEADER_BYTES:
                raise DataError(
                    source,
                    f"a header line longer than {MAX_HEADER_BYTES} bytes",
                    f"at most {MAX_COLUMNS} named columns",
                )
            try:
                line = raw.decode("utf-8-sig")
            except UnicodeDecodeError:
                raise DataError(source, "a header that is not UTF-8 text", "a CSV file") from None
            line = line.split("#", 1)[0]
            if line.strip():
                break
    names = next(csv.reader([line.rstrip("\r\n")], skipinitialspace=True))
    _check_width(len(names), source)
    return [str(n) for n in names]


def _parquet_names(path: str, source: str) -> list[str]:
    """The column names in a Parquet file's schema (nothing else is read)."""
    try:
        import pyarrow.parquet as pq

        schema = pq.read_schema(path)
    except Exception as e:  # pyarrow's errors have no common base class
        raise DataError(
            source, f"an unreadable Parquet file ({type(e).__name__})", "Parquet"
        ) from None
    names = [str(n) for n in schema.names if n != "__index_level_0__"]
    _check_width(len(names), source)
    return names


def _check_width(n: int, source: str) -> None:
    if n > MAX_COLUMNS:
        raise DataError(source, f"{n} columns", f"at most {MAX_COLUMNS} columns")


def _quantity(header: str) -> str | None:
    """The column flexjoint reads under ``header`` (``theta [deg]`` -> ``theta``,
    ``tau_m`` -> ``u``), or None."""
    m = _HEADER.match(header)
    if not m:
        return None
    name = _ALIASES.get(m.group(1), m.group(1))
    return name if name in _KIND else None


def _wanted(names: list[str], joint: Any, source: str) -> list[int]:
    """Positions of the columns to read: those flexjoint uses, of the chosen joint of a
    per-joint time series.  A second column for a quantity, or a joint the file does not
    have, is refused here, from the header alone."""
    per = {i: m for i, h in enumerate(names) if (m := _JOINT_COLUMN.match(h))}
    if per:
        joints = sorted({int(m.group(2)) for m in per.values()})
    else:
        joints = [0]
    if isinstance(joint, bool) or not isinstance(joint, int) or joint not in joints:
        what = (
            f"one of the file's joints {joints}"
            if per
            else "0 (the log has one joint: no per-joint columns such as theta[0])"
        )
        raise DataError(f"{source}: joint", joint, what)
    keep: list[int] = []
    seen: dict[str, str] = {}
    for i, h in enumerate(names):
        if i in per:
            m = per[i]
            if int(m.group(2)) != joint:
                continue
            q = _quantity(m.group(1))
        else:
            q = _quantity(h)
        if q is None:
            continue
        if q in seen:
            raise DataError(
                f"{source}: column {h!r}",
                f"a second column for {q!r} (after {seen[q]!r})",
                "one column per quantity",
            )
        seen[q] = h
        keep.append(i)
    _check_required(seen, names, source)
    return keep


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


# --------------------------------------------------------------------------- channels of a fit
@dataclass(frozen=True)
class Channels:
    """Aligned input and output of a fit: ``w`` held over each sample period, ``y`` the
    output at the same instants, ``r`` the excitation (or None).

    ``shift`` [s], in ``[0, Ts)``: the command acts that long after each output sample
    (a measurement latency that is not a whole number of ticks); ``u`` is then the
    command of each row (the one before it acts over the first ``shift`` seconds of
    the row) and ``w`` holds each period's mean input (exact for the integral over
    the period; the filtered least squares filters ``u`` exactly,
    :func:`flexjoint.identify.estimators.svf_filtered`)."""

    w: np.ndarray
    y: np.ndarray
    r: np.ndarray | None
    Ts: float
    delay: int
    u: np.ndarray | None = None
    shift: float = 0.0

    def __len__(self) -> int:
        return int(self.w.size)

    def window(self, k0: int, k1: int) -> Channels:
        return Channels(
            self.w[k0:k1],
            self.y[k0:k1],
            None if self.r is None else self.r[k0:k1],
            self.Ts,
            self.delay,
            None if self.u is None else self.u[k0:k1],
            self.shift,
        )

    def command_mean(self) -> np.ndarray:
        """The mean over each period of the command part of ``w`` (``u`` moved by
        ``shift``); ``w`` less it is the measured part (``-tau_s``)."""
        assert self.u is not None
        a = self.shift / self.Ts
        prev = np.concatenate([self.u[:1], self.u[:-1]])
        return (1.0 - a) * self.u + a * prev


def align(
    u: np.ndarray,
    y: np.ndarray,
    Ts: float,
    delay: int,
    tau_s: np.ndarray | None = None,
    r: np.ndarray | None = None,
    shift: float = 0.0,
    tau_lag: float = 0.0,
) -> Channels:
    """Undo a measurement delay of ``delay`` samples and build the held input.

    ``y[k + delay]`` was measured at tick ``k`` (``shift`` seconds before it, when
    given: the command then acts ``shift`` after the output sample); the held input
    over ``[t_k, t_k+1)`` is ``u[k]`` minus the mean joint torque over the interval
    (the trapezoid ``(tau_s[k] + tau_s[k+1]) / 2`` of the samples after
    :func:`smooth_correction`, taken ``tau_lag`` samples later than ``y``: a torque
    sensor whose delay differs from the encoder's, fractions interpolated linearly).
    """
    if not isinstance(delay, (int, np.integer)) or delay < 0:
        raise ParameterError("delay", delay, "an integer >= 0 [samples]")
    if not 0.0 <= shift < Ts:
        raise ParameterError("shift", shift, f"a time in [0, {Ts:g}) s")
    n = u.size - delay - 1
    if n < 16:
        raise ParameterError("samples", u.size, f"more than {delay + 17} samples")
    ya = y[delay : delay + n]
    w = u[:n].astype(float).copy()
    uc = None
    if shift > 0.0:
        uc = w.copy()
        a = shift / Ts
        w = (1.0 - a) * w + a * np.concatenate([w[:1], w[:-1]])
    if tau_s is not None:
        if tau_lag == 0.0:
            ta = smooth_correction(tau_s[delay : delay + n + 1].astype(float))
        else:
            ts = smooth_correction(np.asarray(tau_s, float))
            pos = delay + tau_lag + np.arange(n + 1, dtype=float)
            ta = np.interp(pos, np.arange(ts.size, dtype=float), ts)
        w -= 0.5 * (ta[:-1] + ta[1:])
    ra = None if r is None else r[:n]
    return Channels(w, ya.astype(float), ra, Ts, int(delay), uc, float(shift))


def smooth_correction(x: np.ndarray) -> np.ndarray:
    """``x - delta^2 x / 12``: samples whose linear interpolation (first-order hold, or
    the trapezoid mean over a period) matches the smooth signal to O((omega Ts)^4)
    instead of O((omega Ts)^2) (the interpolation's response is ``sinc^2(omega Ts/2)
    ~ 1 - (omega Ts)^2 / 12``)."""
    if x.size < 3:
        return x.copy()
    d2 = np.empty_like(x)
    d2[1:-1] = x[2:] - 2.0 * x[1:-1] + x[:-2]
    d2[0], d2[-1] = d2[1], d2[-2]
    return x - d2 / 12.0


def split_latency(latency_s: float, Ts: float) -> tuple[int, float]:
    """``(delay, shift)``: a latency [s] as whole samples and the rest, ``0 <= shift <
    Ts`` (a latency within 1e-9 of a whole number of samples is that number)."""
    k = latency_s / Ts
    d = int(math.floor(k + 1e-9))
    shift = max(latency_s - d * Ts, 0.0) if abs(k - round(k)) > 1e-9 else 0.0
    if shift >= Ts:
        d, shift = d + 1, 0.0
    return d, shift


def latency_rows(
    latency_s: float,
    Ts: float,
    delay: int | None,
    names: tuple[str, str] = ("latency_s", "delay"),
) -> tuple[int, float]:
    """:func:`split_latency`, with a ``delay`` given as well required to be the
    latency's whole samples (one line naming ``names[1]``, the delay's option, if not)."""
    d, shift = split_latency(latency_s, Ts)
    if delay is not None and int(delay) != d:
        raise ParameterError(
            names[1],
            delay,
            f"{d}, the whole samples of {names[0]} = {latency_s:g} s (or no {names[1]})",
        )
    return d, shift


def check_latency(
    latency_s: float | None,
    latency_tol_s: float | None,
    data: MeasuredData,
    names: tuple[str, str] = ("latency_s", "latency_tol_s"),
) -> tuple[float | None, float | None]:
    """``(latency_s, latency_tol_s)`` checked (one line naming the option): the latency a
    finite time in [0, the log's duration), the tolerance a finite time in [0, one
    sample] (default a tenth of the median step) and only with a latency."""
    Ts = data.Ts
    if latency_s is None:
        if latency_tol_s is not None:
            raise ParameterError(names[1], latency_tol_s, f"a {names[0]} to go with it")
        return None, None
    dur = float(data.t[-1] - data.t[0])
    if isinstance(latency_s, bool) or not (
        isinstance(latency_s, (int, float)) and math.isfinite(latency_s) and 0 <= latency_s < dur
    ):
        raise ParameterError(
            names[0], latency_s, f"a time in [0, {dur:.6g}) s (shorter than the log)"
        )
    if latency_tol_s is None:
        latency_tol_s = 0.1 * Ts
    if isinstance(latency_tol_s, bool) or not (
        isinstance(latency_tol_s, (int, float))
        and math.isfinite(latency_tol_s)
        and 0 <= latency_tol_s <= Ts
    ):
        raise ParameterError(
            names[1], latency_tol_s, f"a time in [0, {Ts:g}] s (at most one sample)"
        )
    return float(latency_s), float(latency_tol_s)
