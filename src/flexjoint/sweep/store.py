"""Results folder of a sweep: one small file per finished run, assembled into one table.

Layout of ``OUT``::

    OUT/sweep.json           the sweep (its fingerprint guards against mixing two sweeps)
    OUT/runs/r00000042.json  one record per finished run, written atomically
    OUT/results.parquet      the table, one row per run (assembled from OUT/runs/)
    OUT/figures/*.png        summary figures

A record is written to a temporary file in ``OUT/runs/`` and moved into place with
``os.replace`` (atomic on POSIX, see :func:`flexjoint._io.atomic_write`), so a sweep killed
at any moment leaves either the whole record or none; the file name is the run index, so a
run can never appear twice.  ``sweep.json`` and ``results.parquet`` are written the same way.
With ``durable`` the file and its directory are also fsynced (survives an OS crash).
Temporary files of a killed sweep are removed by :meth:`RunStore.clean_temporaries`.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Iterable
from typing import Any

from flexjoint._io import atomic_write, temp_name_pattern
from flexjoint._util import jsonable
from flexjoint.sweep.schema import SweepError, SweepSpec

__all__ = ["RunStore", "STATUSES", "records_to_frame"]

STATUSES = ("ok", "diverged", "failed")
_NAME = re.compile(r"^r(\d{8,})\.json$")
TABLE = "results.parquet"
META = "sweep.json"
# temporary files in OUT/ of atomic_write, and of the versions before it (NAME.<pid>.tmp)
_OUT_TEMPS = (
    temp_name_pattern(TABLE),
    temp_name_pattern(META),
    re.compile(rf"^(?:{re.escape(TABLE)}|{re.escape(META)})\.\d+\.tmp$"),
)


class RunStore:
    """The results folder ``out`` of one sweep."""

    def __init__(self, out: str | os.PathLike, spec: SweepSpec, *, durable: bool = False):
        self.out = os.path.abspath(os.fspath(out))
        self.runs_dir = os.path.join(self.out, "runs")
        self.spec = spec
        self.durable = durable

    # --- folder -----------------------------------------------------------------------
    def open(self) -> None:
        """Create the folder, or check that it holds results of this same sweep."""
        meta_path = os.path.join(self.out, META)
        fp = self.spec.fingerprint()
        if os.path.exists(meta_path):
            try:
                with open(meta_path) as fh:
                    meta = json.load(fh)
            except (OSError, ValueError) as e:
                raise SweepError(
                    "--out", self.out, f"a sweep results folder ({meta_path}: {e})"
                ) from None
            if meta.get("fingerprint") != fp:
                raise SweepError(
                    "--out",
                    self.out,
                    f"a folder of this sweep or a new one (it holds results of sweep "
                    f"{meta.get('name')!r}, fingerprint {meta.get('fingerprint')}, not {fp}: "
                    f"use another --out or delete it)",
                )
        elif os.path.exists(self.out) and not os.path.isdir(self.out):
            raise SweepError("--out", self.out, "a folder (it is a file)")
        elif os.path.isdir(self.out) and os.listdir(self.out):
            raise SweepError("--out", self.out, "an empty folder or a results folder of this sweep")
        os.makedirs(self.runs_dir, exist_ok=True)
        meta = {
            "name": self.spec.name,
            "title": self.spec.title,
            "fingerprint": fp,
            "runs": self.spec.runs,
            "spec": self.spec.model_dump(mode="json"),
        }
        _write_atomic(meta_path, json.dumps(meta, indent=2, default=repr), durable=True)

    def path(self, index: int) -> str:
        return os.path.join(self.runs_dir, f"r{index:08d}.json")

    # --- records ------------------------------------------------------------------------
    def write(self, record: dict) -> dict:
        """Persist one finished run (atomically); return the record as stored (what
        :meth:`records` will read back: numpy values converted, tuples as lists, ...)."""
        text = json.dumps(
            jsonable(record, other=repr, finite=False), allow_nan=True, separators=(",", ":")
        )
        _write_atomic(self.path(int(record["index"])), text, durable=self.durable)
        return json.loads(text)

    def done(self) -> set[int]:
        """Indices of the runs already persisted."""
        out: set[int] = set()
        if not os.path.isdir(self.runs_dir):
            return out
        for name in os.listdir(self.runs_dir):
            m = _NAME.match(name)
            if m:
                out.add(int(m.group(1)))
        return out

    def records(self, limit: int | None = None) -> list[dict]:
        """Every persisted record (index < ``limit`` if given), sorted by index."""
        out = []
        for index in sorted(self.done()):
            if limit is not None and index >= limit:
                continue
            with open(self.path(index)) as fh:
                out.append(json.load(fh))
        return out

    def clean_temporaries(self) -> None:
        """Remove temporary files left by a sweep that was killed while writing: every
        ``*.tmp`` in ``OUT/runs/`` and the temporaries of ``results.parquet`` and
        ``sweep.json`` in ``OUT/`` (nothing else in ``OUT/`` is touched)."""
        for d, keep in (
            (self.runs_dir, lambda n: n.endswith(".tmp")),
            (self.out, lambda n: any(p.match(n) for p in _OUT_TEMPS)),
        ):
            if not os.path.isdir(d):
                continue
            for name in os.listdir(d):
                if keep(name):
                    try:
                        os.unlink(os.path.join(d, name))
                    except FileNotFoundError:
                        pass

    def write_table(
        self,
        limit: int | None = None,
        records: Iterable[dict] | None = None,
        units: dict[str, str] | None = None,
    ) -> str:
        """Assemble ``results.parquet`` (atomically) and return its path.

        ``records`` are the rows; by default every persisted record (index < ``limit``
        if given) is read from ``OUT/runs/``.  A caller that already holds them (as
        stored, see :meth:`write`) passes them to avoid reading every file again.
        ``units`` (``{"metric:<variant>.<name>": "Nm/rad", ...}``) are stored with the
        columns' own (``diverged_t``, ``elapsed_s``, ``diverged:<variant>``: s) in the
        file: ``pandas.read_parquet(path).attrs["units"]``.
        """
        if records is None:
            records = self.records(limit)
        elif limit is not None:
            records = [r for r in records if int(r["index"]) < limit]
        df = records_to_frame(records, self.spec)
        known = {"diverged_t": "s", "elapsed_s": "s", **(units or {})}
        df.attrs["units"] = {
            c: known.get(c, "s" if c.startswith("diverged:") else "")
            for c in df.columns
            if c in known or c.startswith("diverged:")
        }
        path = os.path.join(self.out, TABLE)
        atomic_write(path, lambda tmp: df.to_parquet(tmp, index=False), durable=self.durable)
        return path


def _write_atomic(path: str, text: str, *, durable: bool) -> None:
    def write(tmp: str) -> None:
        with open(tmp, "w") as fh:
            fh.write(text)

    atomic_write(path, write, durable=durable)


def records_to_frame(records: Iterable[dict], spec: SweepSpec):
    """One row per run.

    Columns: ``index``, ``cell``, ``status`` (ok / diverged / failed), ``error``,
    ``diverged_t`` [s], ``diverged_state``, ``attempts``, ``elapsed_s`` [s], ``worker``,
    then ``param:<field>`` (value applied to the scenario field), ``draw:<field>`` (the
    variate before a relative/scale mode), ``diverged:<variant>`` (time [s] at which that
    variant diverged, NaN if it did not), ``metric:<name>`` (every scenario metric; NaN
    where a run has none) and ``claim:<name>`` (whether each claim held; missing for
    failed runs).
    """
    import pandas as pd

    records = list(records)
    fields = spec.fields
    draws = [v.field for v in spec.vary if v.mode != "absolute"]
    metric_names: dict[str, None] = {}
    claim_names: dict[str, None] = {}
    variant_names: dict[str, None] = {}
    for r in records:
        for k in r.get("diverged") or {}:
            variant_names.setdefault(k)
        for k in r.get("metrics") or {}:
            metric_names.setdefault(k)
        for k in r.get("claims") or {}:
            claim_names.setdefault(k)
    cols: dict[str, list] = {
        k: []
        for k in (
            "index",
            "cell",
            "status",
            "error",
            "diverged_t",
            "diverged_state",
            "attempts",
            "elapsed_s",
            "worker",
        )
    }
    for f in fields:
        cols[f"param:{f}"] = []
    for f in draws:
        cols[f"draw:{f}"] = []
    if spec.seed_field is not None:
        cols[f"param:{spec.seed_field}"] = []
    for v in variant_names:
        cols[f"diverged:{v}"] = []
    for m in metric_names:
        cols[f"metric:{m}"] = []
    for c in claim_names:
        cols[f"claim:{c}"] = []
    for r in records:
        cols["index"].append(int(r["index"]))
        cols["cell"].append(int(r.get("cell", 0)))
        cols["status"].append(r["status"])
        cols["error"].append(r.get("error"))
        cols["diverged_t"].append(_num(r.get("diverged_t")))
        cols["diverged_state"].append(r.get("diverged_state"))
        cols["attempts"].append(int(r.get("attempts", 1)))
        cols["elapsed_s"].append(_num(r.get("elapsed_s")))
        cols["worker"].append(r.get("worker"))
        params = r.get("params") or {}
        variates = r.get("variates") or {}
        for f in fields:
            cols[f"param:{f}"].append(params.get(f))
        for f in draws:
            cols[f"draw:{f}"].append(variates.get(f))
        if spec.seed_field is not None:
            cols[f"param:{spec.seed_field}"].append(params.get(spec.seed_field))
        div = r.get("diverged") or {}
        for v in variant_names:
            cols[f"diverged:{v}"].append(_num((div.get(v) or {}).get("t")))
        metrics = r.get("metrics") or {}
        for m in metric_names:
            cols[f"metric:{m}"].append(_num(metrics.get(m)))
        claims = r.get("claims") or {}
        for c in claim_names:
            claim = claims.get(c)
            cols[f"claim:{c}"].append(None if claim is None else bool(claim))
    df = pd.DataFrame(cols)
    for c in claim_names:
        df[f"claim:{c}"] = df[f"claim:{c}"].astype("boolean")
    for k in ("error", "diverged_state", "worker", "status"):
        df[k] = df[k].astype("string")
    for k in ("diverged_t", "elapsed_s"):
        df[k] = df[k].astype(float)
    return df.sort_values("index", kind="stable").reset_index(drop=True)


def _num(v: Any) -> float:
    if v is None:
        return math.nan
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan
