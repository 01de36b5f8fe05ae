"""The result of an identification: estimates, confidence intervals, warnings, objects.

:class:`Identification` holds the estimates under the toolkit's parameter names
(``Bn``, ``Dn``, ``b``, ``a``, ``K``, ``D``, ``f_c``, ``f_s``, ``v_s``, ``f_v``,
``f_l``, ``sigma0``, ``sigma1``), their 95 % confidence intervals, the warnings, and
the toolkit's own objects (a python-control ``TransferFunction`` for the nominal plant,
a :class:`~flexjoint.models.Drive`, a :class:`~flexjoint.models.Friction`).  A
parameter the data cannot determine has the estimate ``nan`` (``null`` in JSON) and a
warning saying why, never a confident number.

Examples
--------
>>> r = Identification("motor", {"Bn": 2.3, "Dn": math.nan}, {"Bn": (2.2, 2.4)}, ["Dn: ..."])
>>> r.as_dict()["estimates"]
{'Bn': 2.3, 'Dn': None}
>>> print(r.to_toml())
# flexjoint identify: motor model (estimates; 95 % intervals in comments)
Bn = 2.3  # [2.2, 2.4]
# Dn: not determined by the data
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from flexjoint._util import jsonable

__all__ = ["Identification", "fmt_number"]


def fmt_number(x: float) -> str:
    """A float in TOML/JSON-friendly form (``nan``/``inf`` spelled out)."""
    if isinstance(x, float) and not math.isfinite(x):
        return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")
    return f"{x:.6g}"


def _num(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


@dataclass
class Identification:
    """Estimates of one model from one data set.

    Attributes
    ----------
    model : ``motor``, ``stick``, ``tf``, ``joint`` or ``friction``
    estimates : name -> value (``nan`` when not determined)
    ci : name -> (low, high), 95 %
    warnings : what the data cannot show, in words
    objects : toolkit objects (``"tf"``, ``"drive"``, ``"friction"``)
    fits : the individual fits (method -> :class:`~flexjoint.identify.estimators.Fit`)
    info : other numbers (delay, sample period, validation fit %, ...)
    plots : data kept for the report (frequency response, plateau points, ...)
    toml_table : the TOML table the fragment belongs to (e.g. ``friction``)
    """

    model: str
    estimates: dict[str, float]
    ci: dict[str, tuple[float, float]] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    objects: dict[str, Any] = field(default_factory=dict)
    fits: dict[str, Any] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)
    plots: dict[str, Any] = field(default_factory=dict)
    toml_table: str = ""

    def determined(self, name: str) -> bool:
        v = self.estimates.get(name, math.nan)
        return isinstance(v, float) and math.isfinite(v)

    def as_dict(self) -> dict:
        """JSON form: ``model``, ``estimates``, ``ci``, ``warnings``, ``info``, ``fits``,
        ``toml`` (non-finite numbers are ``null``)."""
        out: dict[str, Any] = {
            "model": self.model,
            "estimates": {k: _num(float(v)) for k, v in self.estimates.items()},
            "ci": {
                k: (
                    [_num(float(a)), _num(float(b))]
                    if self.determined(k) and math.isfinite(a) and math.isfinite(b)
                    else None
                )
                for k, (a, b) in self.ci.items()
            },
            "warnings": list(self.warnings),
        }
        if self.info:
            out["info"] = jsonable(self.info)
        if self.fits:
            out["fits"] = {k: jsonable(f.as_dict()) for k, f in self.fits.items()}
        out["toml"] = self.to_toml()
        return out

    def to_toml(self) -> str:
        """A TOML fragment with the determined estimates (the table of a scenario file
        or of a controller they belong in), intervals and warnings in comments."""
        lines = [
            f"# flexjoint identify: {self.model} model (estimates; 95 % intervals in comments)"
        ]
        if self.toml_table:
            lines.append(f"[{self.toml_table}]")
        extra = self.info.get("toml_extra", {})
        for k, v in extra.items():
            lines.append(f"{k} = {_toml_value(v)}")
        comment_only = set(self.info.get("toml_comment_only", ()))
        for k, v in self.estimates.items():
            if self.determined(k):
                a, b = self.ci.get(k, (math.nan, math.nan))
                note = f"  # [{fmt_number(a)}, {fmt_number(b)}]" if k in self.ci else ""
                if k in comment_only:  # an estimate that is not a key of this table
                    lines.append(f"# {k} = {fmt_number(v)}{note.replace('  #', ',')}")
                    continue
                lines.append(f"{k} = {fmt_number(v)}{note}")
            else:
                lines.append(f"# {k}: not determined by the data")
        return "\n".join(lines)


def _toml_value(v: Any) -> str:
    from flexjoint._io import toml_value

    return toml_value(v, fmt_number)
