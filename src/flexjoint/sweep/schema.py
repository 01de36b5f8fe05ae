"""Sweep files: a scenario plus parameter variations, validated into typed objects.

A sweep file is TOML::

    name = "kim2014-friction"
    title = "Kim & Chung testbed: Coulomb friction and inertia against the Q time constant"
    scenario = "kim2014-testbed"      # a shipped scenario name, or a path (relative to this file)
    runs = 300
    seed = 2014

    [overrides]                        # fixed changes applied to every run
    duration = 30.0

    [[vary]]                           # a grid: runs cycle through its points
    field = "variants.2.controllers.0.tau"
    grid = [0.005, 0.01, 0.02, 0.04]

    [[vary]]                           # a random draw per run
    field = "friction.f_c"
    dist = "uniform"
    low = -0.5
    high = 1.0
    mode = "relative"                  # value = nominal * (1 + x): -50 % ... +100 %
    also = ["friction.f_s"]            # the breakaway level moves with the same x

Modes: ``absolute`` (the field takes the drawn value), ``relative`` (nominal × (1 + x)) and
``scale`` (nominal × x).  Distributions: ``uniform`` (``low``, ``high``), ``normal``
(``mean``, ``std``, optional truncation bounds ``low``/``high``, enforced by redrawing) and
``loguniform`` (``low``, ``high`` > 0, log of the value uniform).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import tomllib
from importlib import resources
from typing import Any, Literal, NoReturn

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator
from pydantic_core import PydanticCustomError

from flexjoint._io import TomlInputError, read_toml
from flexjoint.errors import ParameterError

__all__ = [
    "SweepError",
    "Vary",
    "MapSpec",
    "SweepSpec",
    "load_sweep",
    "list_sweeps",
    "sweep_path",
    "flatten",
]

MODES = ("absolute", "relative", "scale")
DISTS = ("uniform", "normal", "loguniform")


class SweepError(ParameterError):
    """A sweep file or sweep option is invalid; one line ``where: field: got X, expected Y``."""

    def __init__(self, name: str, value: Any, expected: str, where: str = ""):
        super().__init__(f"{where}: {name}" if where else name, value, expected)


class Vary(BaseModel):
    """One varied scenario field: a grid of values, or a random distribution."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    field: str = Field(min_length=1)
    also: list[str] = Field(default_factory=list)  # more fields moved by the same variate
    grid: list[Any] | None = None
    dist: Literal["uniform", "normal", "loguniform"] | None = None
    low: float | None = None
    high: float | None = None
    mean: float | None = None
    std: float | None = None
    mode: Literal["absolute", "relative", "scale"] = "absolute"

    @model_validator(mode="after")
    def _check(self):
        f = self.field
        if (self.grid is None) == (self.dist is None):
            _bad(
                "grid/dist",
                "both" if self.grid is not None else "neither",
                "exactly one of grid = [...] or dist = " + " | ".join(repr(d) for d in DISTS),
            )
        if self.grid is not None:
            if len(self.grid) == 0:
                _bad("grid", [], "at least one value")
            for k in ("low", "high", "mean", "std"):
                if getattr(self, k) is not None:
                    _bad(k, getattr(self, k), "nothing (a grid takes no distribution parameters)")
            if self.mode != "absolute":
                for v in self.grid:
                    if (
                        isinstance(v, bool)
                        or not isinstance(v, (int, float))
                        or not math.isfinite(v)
                    ):
                        _bad(
                            "grid",
                            v,
                            f"finite numbers (mode {self.mode!r} scales the nominal value)",
                        )
            return self
        d = self.dist
        if d in ("uniform", "loguniform"):
            if self.low is None or self.high is None:
                _bad(
                    "low" if self.low is None else "high",
                    None,
                    f"a number (dist {d!r} needs low and high)",
                )
            if self.mean is not None or self.std is not None:
                _bad(
                    "mean" if self.mean is not None else "std",
                    self.mean if self.mean is not None else self.std,
                    f"nothing (dist {d!r} takes low and high)",
                )
            _finite(f, "low", self.low)
            _finite(f, "high", self.high)
            if not self.low < self.high:
                _bad("low", self.low, f"a value below high = {self.high!r}")
            if d == "loguniform" and not self.low > 0:
                _bad("low", self.low, "a positive number (loguniform)")
        else:  # normal
            if self.mean is None or self.std is None:
                _bad(
                    "mean" if self.mean is None else "std",
                    None,
                    "a number (dist 'normal' needs mean and std)",
                )
            _finite(f, "mean", self.mean)
            _finite(f, "std", self.std)
            if not self.std > 0:
                _bad("std", self.std, "a positive number")
            lo = -math.inf if self.low is None else self.low
            hi = math.inf if self.high is None else self.high
            if not lo < hi:
                _bad("low", lo, f"a truncation bound below high = {hi!r}")
            # a truncation window holding almost no mass would make redrawing spin
            from scipy.stats import norm

            mass = norm.cdf((hi - self.mean) / self.std) - norm.cdf((lo - self.mean) / self.std)
            if mass < 1e-3:
                _bad(
                    "low/high",
                    [lo, hi],
                    f"a truncation window holding some of the normal's mass "
                    f"(this one keeps {mass:.2g})",
                )
        return self

    @property
    def is_grid(self) -> bool:
        return self.grid is not None

    def grid_points(self) -> list[Any]:
        """The grid of a grid entry (:class:`SweepError` for a random one)."""
        if self.grid is None:
            raise SweepError(
                f"vary {self.field!r}: grid", None, "a grid (this entry is a random draw)"
            )
        return self.grid


def _bad(name: str, value: Any, expected: str) -> NoReturn:
    """Raise a validation error that keeps name, value and expectation apart."""
    raise PydanticCustomError(
        "sweep",
        "{name}: got {value}, expected {expected}",
        {"name": name, "value": repr(value), "expected": expected, "raw": value},
    )


def _finite(field: str, name: str, v: float) -> None:
    if not math.isfinite(v):
        _bad(name, v, "a finite number")


class MapSpec(BaseModel):
    """A robustness map: ``color`` (a metric or claim name) over parameters ``x`` × ``y``."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    x: str
    y: str
    color: str
    bins: int = Field(default=8, ge=2, le=50)


class SweepSpec(BaseModel):
    """A validated sweep: scenario reference, fixed overrides, variations, run count, seed."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    name: str = Field(default="sweep", min_length=1, pattern=r"^[A-Za-z0-9_.\-]+$")
    title: str = ""
    scenario: str = Field(min_length=1)
    runs: int | None = Field(default=None, ge=1, le=10_000_000)
    seed: int = Field(default=0, ge=0, lt=2**63)
    seed_field: str | None = None
    overrides: dict[str, Any] = Field(default_factory=dict)
    vary: list[Vary] = Field(default_factory=list)
    maps: list[MapSpec] = Field(default_factory=list)
    # where the file was read from (scenario paths are relative to it); not part of the hash
    base_dir: str | None = Field(default=None, exclude=True)

    @field_validator("overrides", mode="before")
    @classmethod
    def _flatten(cls, v):
        if not isinstance(v, dict):
            _bad("overrides", v, "a table of field = value")
        return flatten(v)

    @model_validator(mode="after")
    def _check(self):
        seen = set()
        for v in self.vary:
            for f in [v.field, *v.also]:
                if f in seen:
                    _bad("vary", f, "each field varied once (it appears twice)")
                seen.add(f)
                if f in self.overrides:
                    _bad("vary", f, "a field not also fixed in [overrides]")
        for k, m in enumerate(self.maps):
            for ax in ("x", "y"):
                name = getattr(m, ax)
                if name.removeprefix("draw:").removeprefix("param:") not in seen:
                    _bad(f"maps.{k}.{ax}", name, "a varied field (vary.field)")
        if self.seed_field is not None and (
            self.seed_field in seen or self.seed_field in self.overrides
        ):
            _bad("seed_field", self.seed_field, "a field that is neither varied nor fixed")
        if self.runs is None:
            has_random = any(not v.is_grid for v in self.vary) or self.seed_field is not None
            if has_random:
                _bad("runs", None, "a run count (the sweep has random draws)")
            object.__setattr__(self, "runs", self.n_cells)
        return self

    @property
    def fields(self) -> list[str]:
        """Every varied field, including the ``also`` fields, in file order."""
        return [f for v in self.vary for f in (v.field, *v.also)]

    @property
    def grids(self) -> list[Vary]:
        return [v for v in self.vary if v.is_grid]

    @property
    def n_cells(self) -> int:
        """Number of grid points (product of grid sizes; 1 without grids)."""
        n = 1
        for v in self.grids:
            n *= len(v.grid_points())
        return n

    def fingerprint(self) -> str:
        """Hash of everything that determines the runs (not ``runs``, ``title`` nor ``maps``).

        Run ``i`` depends only on (seed, i) and this content, so a results folder can be
        resumed, or extended with a larger ``runs``, as long as the fingerprint matches.
        """
        d = self.model_dump(exclude={"runs", "title", "maps", "name"})
        d["scenario"] = self.scenario_ref()
        text = json.dumps(d, sort_keys=True, default=repr)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def scenario_ref(self) -> str:
        """The scenario as given to ``flexjoint.scenarios.load``: a name, or an absolute path."""
        s = self.scenario
        looks_like_path = s.endswith(".toml") or os.sep in s or "/" in s
        if looks_like_path and not os.path.isabs(s) and self.base_dir:
            return os.path.normpath(os.path.join(self.base_dir, s))
        return s


def flatten(d: dict, prefix: str = "") -> dict[str, Any]:
    """Turn nested TOML tables into dotted field paths: ``{"a": {"b": 1}} -> {"a.b": 1}``."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten(v, key + "."))
        else:
            out[key] = v
    return out


def _data_dir():
    return resources.files("flexjoint.sweep") / "data"


def list_sweeps() -> list[tuple[str, str]]:
    """Shipped sweeps as ``(name, title)`` pairs, sorted by name."""
    out = []
    for entry in sorted(_data_dir().iterdir(), key=lambda p: p.name):
        if entry.name.endswith(".toml"):
            with entry.open("rb") as fh:
                data = tomllib.load(fh)
            out.append((data.get("name", entry.name[:-5]), data.get("title", "")))
    return out


def sweep_path(name_or_path: str | os.PathLike) -> str:
    """Resolve a shipped sweep name or a file path to a file path; raise SweepError if neither."""
    p = os.fspath(name_or_path)
    if os.path.isfile(p):
        return p
    entry = _data_dir() / f"{p}.toml"
    if entry.is_file():
        return str(entry)
    names = ", ".join(n for n, _ in list_sweeps())
    raise SweepError("sweep", p, f"a sweep file or a shipped sweep name ({names})")


def load_sweep(name_or_path: str | os.PathLike | dict, *, base_dir: str | None = None) -> SweepSpec:
    """Read and validate a sweep.

    Parameters
    ----------
    name_or_path : str, path or dict
        A shipped sweep name (see :func:`list_sweeps`), a TOML file, or the parsed table.
    base_dir : str, optional
        Folder that a relative ``scenario`` path is relative to (for a dict input).

    Returns
    -------
    SweepSpec

    Raises
    ------
    SweepError
        One line ``file: field: got X, expected Y``.
    """
    if isinstance(name_or_path, dict):
        data, where = _python_numbers(name_or_path), "sweep"
    else:
        path = sweep_path(name_or_path)
        where = os.path.basename(path)
        try:
            data = read_toml(path)
        except TomlInputError as e:
            raise SweepError(e.where, e.got, e.expected, where) from None
        base_dir = os.path.dirname(os.path.abspath(path))
        data.setdefault("name", os.path.basename(path)[:-5] if path.endswith(".toml") else "sweep")
    if "vary" in data and isinstance(data["vary"], dict):
        data["vary"] = [data["vary"]]
    try:
        spec = SweepSpec.model_validate({**data, "base_dir": base_dir})
    except ValidationError as e:
        raise _one_line(e, where) from None
    return spec


def _python_numbers(v: Any) -> Any:
    """A sweep table given from Python with its numpy scalars as Python numbers (the
    schema is strict: numbers are numbers, and numpy scalars are numbers too)."""
    if isinstance(v, dict):
        return {k: _python_numbers(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return type(v)(_python_numbers(x) for x in v)
    if isinstance(v, np.generic):
        return v.item()
    return v


def _one_line(e: ValidationError, where: str) -> SweepError:
    err = e.errors()[0]
    loc = ".".join(str(x) for x in err["loc"]) or "sweep"
    msg = err["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, ") :]
    if err["type"] == "extra_forbidden":
        return SweepError(
            loc, err.get("input"), "no such key (unknown field in the sweep file)", where
        )
    if err["type"] == "missing":
        return SweepError(loc, "nothing", "a value (required)", where)
    if err["type"] == "sweep":
        ctx = err["ctx"]
        name = ctx["name"]
        if (
            loc.startswith("vary.")
            and isinstance(err.get("input"), dict)
            and "field" in err["input"]
        ):
            loc = f"{loc} ({err['input']['field']})"
        full = (
            name
            if loc in ("sweep", "")
            else f"{loc}.{name}"
            if name not in ("vary", "runs", "overrides", "seed_field")
            else name
        )
        return SweepError(full, ctx["raw"], ctx["expected"], where)
    if err["type"] == "value_error":
        return SweepError(loc, _input(err), msg, where)
    msg = msg.removeprefix("Input should be ").split(", unable to")[0]
    return SweepError(loc, _input(err), msg[:1].lower() + msg[1:], where)


def _input(err) -> Any:
    v = err.get("input")
    if isinstance(v, dict):
        return v.get("field", "table")
    return v
