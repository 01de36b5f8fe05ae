"""The design document: the one owner of the design JSON that other programs read.

``flexjoint design ... --json`` prints it, the app saves it, ``flexjoint export filter
--from-json`` and the C++ reader (``cpp/include/flexjoint/design_json.hpp``) read it.
It is a versioned JSON object (docs/design.md, "The design document")::

    {"schema": "flexjoint.design", "version": 2, "kind": "dob", "pn": {...}, ...,
     "ss": {"q": {"A": ..., "B": ..., "C": ..., "D": ...}, ...}, "warnings": []}

``ss`` carries the realisation Python computed for every discrete filter
(:func:`flexjoint.design.realization.to_discrete_ss`: balanced, the same matrices on every
machine), so every reader runs Python's realisation instead of building its own.

Building one is a plain function of the design inputs, no command line involved::

    doc = dob_document(num=[0.095], den=[1, 0, -5.57], q="Q20", tau=0.1, ts=0.01)
    text = doc.to_json()
    assert DesignDocument.from_json(text) == doc

Reading is strict: every malformed field is one :class:`~flexjoint.errors.ParameterError`
line naming the field, the value and what was expected; an unknown version is refused.
Files of version 1 (the same layout without ``schema``, ``version`` and ``kind``, as
flexjoint printed before the document had a version) are read too.
"""

from __future__ import annotations

import json
import math
import os
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexjoint.errors import ParameterError, is_number

from ._common import DesignWarning

__all__ = [
    "SCHEMA",
    "VERSION",
    "READABLE_VERSIONS",
    "KINDS",
    "DesignDocument",
    "DobDesign",
    "QfilterDesign",
    "design_dob",
    "design_qfilter",
    "document_of",
    "dob_document",
    "qfilter_document",
]

#: the value of the ``schema`` field
SCHEMA = "flexjoint.design"
#: the version :meth:`DesignDocument.to_json` writes
VERSION = 2
#: the versions :meth:`DesignDocument.from_json` reads (1: the unversioned layout)
READABLE_VERSIONS = (1, 2)
#: what a document describes: ``flexjoint design dob`` or ``flexjoint design qfilter``
KINDS = ("dob", "qfilter")

#: the discrete filters of a document: their transfer-function field and ``ss`` key
FILTERS = {"q_z": "q", "pn_inv_q_z": "pn_inv_q", "c_z": "c"}


# --------------------------------------------------------------------------- #
# the value
# --------------------------------------------------------------------------- #
@dataclass(frozen=True)
class DesignDocument:
    """One design, as other programs read it.

    Attributes
    ----------
    kind : str
        ``"dob"`` or ``"qfilter"`` (:data:`KINDS`).
    fields : Mapping[str, Any]
        The design's fields in document order (all but ``schema``, ``version`` and
        ``kind``), as JSON values: numbers, strings, booleans, null, lists, dicts.

    Equality compares the kind and every field (``==`` of the JSON values).
    """

    kind: str
    fields: Mapping[str, Any] = field(default_factory=dict)

    __hash__ = None  # type: ignore[assignment]  # the fields are JSON values: lists, dicts

    def __post_init__(self) -> None:
        data = {"schema": SCHEMA, "version": VERSION, "kind": self.kind, **dict(self.fields)}
        _check_document(data, VERSION, "design")
        object.__setattr__(self, "fields", dict(self.fields))

    def __getitem__(self, key: str) -> Any:
        return self.fields[key]

    def get(self, key: str, default: Any = None) -> Any:
        """The field ``key``, or ``default`` when the document has none."""
        return self.fields.get(key, default)

    def __contains__(self, key: object) -> bool:
        return key in self.fields

    def __iter__(self) -> Iterator[str]:
        return iter(self.fields)

    @property
    def ts(self) -> float | None:
        """The sampling period [s] of the discrete filters, None for a continuous
        ``qfilter`` design."""
        ts = self.fields.get("ts")
        return None if ts is None else float(ts)

    def realisation(self, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C, D)`` of the discrete filter ``name`` (``"q"``, ``"pn_inv_q"``,
        ``"c"``): the matrices Python computed, as every reader runs them."""
        ss = self.fields.get("ss", {})
        if name not in ss:
            raise ParameterError("ss", name, f"one of the document's filters {sorted(ss)}")
        m = ss[name]
        n = len(m["A"])
        A = np.array(m["A"], dtype=float).reshape(n, n)
        B = np.array(m["B"], dtype=float).reshape(n, 1)
        C = np.array(m["C"], dtype=float).reshape(1, n)
        D = np.array(m["D"], dtype=float).reshape(1, 1)
        return A, B, C, D

    def as_dict(self) -> dict:
        """The JSON object: ``schema``, ``version``, ``kind``, then the fields."""
        return {"schema": SCHEMA, "version": VERSION, "kind": self.kind, **self.fields}

    def to_json(self, indent: int | None = None) -> str:
        """The JSON text (one line, or indented by ``indent``), ending in a newline.
        Numbers are written with ``repr`` (shortest round-trip), so a reader gets the
        same doubles back."""
        return json.dumps(self.as_dict(), indent=indent, allow_nan=False) + "\n"

    @classmethod
    def from_json(cls, text: str | bytes, source: str = "design") -> DesignDocument:
        """The document of a JSON text of version 1 or 2; one
        :class:`~flexjoint.errors.ParameterError` line otherwise, naming ``source`` and
        the field (``design: ss.q.A: got ..., expected ...``)."""
        from .jsonio import MAX_JSON_BYTES, MAX_JSON_DEPTH, json_depth

        raw = text.encode("utf-8", "surrogatepass") if isinstance(text, str) else bytes(text)
        if len(raw) > MAX_JSON_BYTES:
            raise ParameterError(source, f"{len(raw)} bytes", f"at most {MAX_JSON_BYTES}")
        depth = json_depth(raw)
        if depth > MAX_JSON_DEPTH:
            raise ParameterError(
                source, f"nested {depth} deep", f"a design JSON nested at most {MAX_JSON_DEPTH}"
            )
        try:
            data = json.loads(raw.decode("utf-8"), parse_constant=_no_constant)
        except UnicodeDecodeError:
            raise ParameterError(source, "bytes that are not UTF-8", "a UTF-8 JSON text") from None
        except json.JSONDecodeError as e:
            raise ParameterError(
                source, f"{e.msg} at line {e.lineno}", "the JSON of a design document"
            ) from None
        except ValueError as e:  # NaN / Infinity (parse_constant)
            raise ParameterError(source, str(e), "JSON numbers (no NaN or Infinity)") from None
        return cls.from_dict(data, source)

    @classmethod
    def from_dict(cls, data: Any, source: str = "design") -> DesignDocument:
        """The document of a parsed JSON object (see :meth:`from_json`)."""
        if not isinstance(data, dict):
            raise ParameterError(source, _kind_of(data), "a JSON object (a design document)")
        version = data.get("version", 1)
        if not _is_int(version) or version not in READABLE_VERSIONS:
            raise ParameterError(
                f"{source}: version",
                version,
                f"one of {list(READABLE_VERSIONS)} (this flexjoint reads design documents "
                f"up to version {VERSION}; a newer flexjoint wrote this one)",
            )
        if version == 1:
            data = _upgrade_v1(data, source)
        _check_document(data, VERSION, source)
        fields = {k: v for k, v in data.items() if k not in ("schema", "version", "kind")}
        return cls(data["kind"], fields)

    @classmethod
    def load(cls, path: str | os.PathLike, name: str = "design") -> DesignDocument:
        """The document in the file ``path`` (``"-"``: standard input), read with the
        limits of :func:`flexjoint.design.jsonio.load_design_json`; errors name ``name``
        and the file."""
        from .jsonio import load_design_json

        data = load_design_json(path, name)
        return cls.from_dict(data, f"{name} {os.fspath(path)}")


def _no_constant(name: str) -> Any:
    raise ValueError(name)


# --------------------------------------------------------------------------- #
# the schema: one checker per field
# --------------------------------------------------------------------------- #
def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _kind_of(v: Any) -> Any:
    if isinstance(v, dict):
        return "an object"
    if isinstance(v, list):
        return f"a list of {len(v)}"
    return v  # ParameterError shows it (repr, shortened)


class _Check:
    """Field checks of one document; every error names ``source: field``."""

    def __init__(self, source: str):
        self.source = source

    def bad(self, field: str, value: Any, expected: str) -> ParameterError:
        return ParameterError(f"{self.source}: {field}", value, expected)

    def number(self, v: Any, f: str, *, null: bool = False) -> None:
        if v is None and null:
            return
        if not is_number(v) or not math.isfinite(v):
            raise self.bad(f, v, "a finite number" + (" or null" if null else ""))

    def positive(self, v: Any, f: str) -> None:
        if not is_number(v) or not (math.isfinite(v) and v > 0):
            raise self.bad(f, v, "a positive number [s]")

    def string(self, v: Any, f: str) -> None:
        if not isinstance(v, str):
            raise self.bad(f, v, "a string")

    def boolean(self, v: Any, f: str) -> None:
        if not isinstance(v, bool):
            raise self.bad(f, v, "true or false")

    def integer(self, v: Any, f: str) -> None:
        if not _is_int(v):
            raise self.bad(f, v, "an integer")

    def numbers(self, v: Any, f: str, what: str, *, nonempty: bool = True) -> None:
        if not isinstance(v, list) or (nonempty and not v):
            raise self.bad(f, _kind_of(v), what)
        for k, x in enumerate(v):
            if not is_number(x) or not math.isfinite(x):
                raise self.bad(f"{f}[{k}]", x, "a finite number")

    def strings(self, v: Any, f: str) -> None:
        if not isinstance(v, list):
            raise self.bad(f, _kind_of(v), "a list of strings")
        for k, x in enumerate(v):
            if not isinstance(x, str):
                raise self.bad(f"{f}[{k}]", x, "a string")

    def coeffs(self, v: Any, f: str) -> None:
        what = '{"num": [...], "den": [...]}, highest power first'
        if not isinstance(v, dict) or set(v) != {"num", "den"}:
            raise self.bad(f, _kind_of(v) if not isinstance(v, dict) else sorted(v), what)
        self.numbers(v["num"], f"{f}.num", "a non-empty list of numbers, highest power first")
        self.numbers(v["den"], f"{f}.den", "a non-empty list of numbers, highest power first")
        if v["den"][0] == 0:
            raise self.bad(f"{f}.den[0]", v["den"][0], "a non-zero leading coefficient")

    def matrix(self, v: Any, f: str, rows: int | None, cols: int | None, what: str) -> int:
        if not isinstance(v, list) or (rows is not None and len(v) != rows):
            raise self.bad(f, _kind_of(v), what)
        width = cols
        for i, row in enumerate(v):
            if not isinstance(row, list) or (width is not None and len(row) != width):
                if isinstance(row, list) and cols is None:  # a ragged matrix
                    what = f"{width} numbers, as the row before (rows of one length)"
                raise self.bad(f"{f}[{i}]", _kind_of(row), what)
            width = len(row)
            for j, x in enumerate(row):
                if not is_number(x) or not math.isfinite(x):
                    raise self.bad(f"{f}[{i}][{j}]", x, "a finite number")
        return len(v)

    def ss(self, v: Any, f: str) -> None:
        if not isinstance(v, dict) or set(v) != {"A", "B", "C", "D"}:
            raise self.bad(
                f,
                _kind_of(v) if not isinstance(v, dict) else sorted(v),
                '{"A", "B", "C", "D"}: the state-space realisation of a discrete filter',
            )
        n = self.matrix(v["A"], f"{f}.A", None, None, "a square matrix (a list of rows)")
        if any(len(row) != n for row in v["A"]):
            raise self.bad(f"{f}.A", f"{n} rows of {len(v['A'][0])}", f"a square {n} x {n} matrix")
        self.matrix(v["B"], f"{f}.B", n, 1, f"a column of {n} numbers [[b1], [b2], ...]")
        self.matrix(v["C"], f"{f}.C", 1, n, f"a row of {n} numbers [[c1, c2, ...]]")
        self.matrix(v["D"], f"{f}.D", 1, 1, "[[d]], the direct feedthrough")

    def numbers_dict(self, v: Any, f: str, keys: Sequence[str], strings: Sequence[str] = ()):
        if not isinstance(v, dict):
            raise self.bad(f, _kind_of(v), f"an object with {', '.join(keys)}")
        for k in keys:
            if k not in v:
                raise self.bad(f"{f}.{k}", "nothing", "a number or null (the field is missing)")
            if k in strings:
                self.string(v[k], f"{f}.{k}")
            else:
                self.number(v[k], f"{f}.{k}", null=True)
        extra = sorted(set(v) - set(keys))
        if extra:
            raise self.bad(f"{f}.{extra[0]}", v[extra[0]], f"only {', '.join(keys)} in {f}")


_C = Callable[[_Check, Any, str], None]

# the checks of the schema below, by the value they take
_coeffs, _string, _positive = _Check.coeffs, _Check.string, _Check.positive
_number, _integer, _boolean = _Check.number, _Check.integer, _Check.boolean


def _number_or_null(c: _Check, v: Any, f: str) -> None:
    c.number(v, f, null=True)


def _checked_with_the_filters(c: _Check, v: Any, f: str) -> None:
    """``ss``: checked against the discrete filters (:func:`_check_ss`)."""


_TAU_BOUNDS = ("lower", "upper", "omega_n", "f_n", "rule", "convention")
_NOISE_GAIN = ("torque_peak", "torque_hf", "output_peak", "torque_rms", "output_rms")


def _tau_bounds(c: _Check, v: Any, f: str) -> None:
    c.numbers_dict(v, f, _TAU_BOUNDS, ("rule", "convention"))


def _noise_gain(c: _Check, v: Any, f: str) -> None:
    c.numbers_dict(v, f, _NOISE_GAIN)


def _poles(c: _Check, v: Any, f: str) -> None:
    c.matrix(v, f, None, 2, "a list of [real, imaginary] pairs")


def _kim_gains(c: _Check, v: Any, f: str) -> None:
    if not isinstance(v, dict):
        raise c.bad(f, _kind_of(v), "an object of numbers (the Kim & Chung gains)")
    for k, x in v.items():
        c.number(x, f"{f}.{k}", null=True)


# field -> (check, required) for each kind; the order is the document's.  The fields both
# kinds have in the same place are written once: the rejection bandwidth, and the tail
# (Kim & Chung's c1 + C0(z), optional, then the warnings and the plot).
_BANDWIDTH: dict[str, tuple[_C, bool]] = {
    "rejection_bandwidth_rad_s": (_number_or_null, True),
    "rejection_bandwidth_hz": (_number_or_null, True),
}
_TAIL: dict[str, tuple[_C, bool]] = {
    "c1": (_number, False),
    "c_z": (_coeffs, False),
    "c_z_method": (_string, False),
    "warnings": (_Check.strings, True),
    "plot": (_string, False),
}
_SCHEMA: dict[str, dict[str, tuple[_C, bool]]] = {
    "dob": {
        "pn": (_coeffs, True),
        "q_spec": (_string, True),
        "tau": (_positive, True),
        "ts": (_positive, True),
        "method": (_string, True),
        "q_s": (_coeffs, True),
        "pn_inv_q_s": (_coeffs, True),
        "q_z": (_coeffs, True),
        "pn_inv_q_z": (_coeffs, True),
        "ss": (_checked_with_the_filters, True),
        "tau_bounds": (_tau_bounds, True),
        **_BANDWIDTH,
        "pn_inv_q_improper": (_boolean, True),
        "noise_gain": (_noise_gain, False),
        "c_s": (_coeffs, False),
        **_TAIL,
    },
    "qfilter": {
        "q_spec": (_string, True),
        "tau": (_positive, True),
        "q_s": (_coeffs, True),
        "dc_gain": (_number, True),
        "relative_degree": (_integer, True),
        **_BANDWIDTH,
        "poles": (_poles, True),
        "c_s": (_coeffs, False),
        "kim_gains": (_kim_gains, False),
        "ts": (_positive, False),
        "method": (_string, False),
        "q_z": (_coeffs, False),
        "ss": (_checked_with_the_filters, False),
        **_TAIL,
    },
}

#: fields that come together: each group is all present or all absent
_GROUPS: dict[str, list[tuple[str, ...]]] = {
    "dob": [("c_s", "c1", "c_z", "c_z_method")],
    "qfilter": [("ts", "method", "q_z", "ss"), ("c1", "c_z", "c_z_method")],
}


def _check_document(data: dict, version: int, source: str) -> None:
    c = _Check(source)
    if data.get("schema") != SCHEMA:
        raise c.bad("schema", data.get("schema"), f"{SCHEMA!r} (a flexjoint design document)")
    if data.get("version") != version:
        raise c.bad("version", data.get("version"), str(version))
    kind = data.get("kind")
    if kind not in KINDS:
        raise c.bad("kind", kind, " or ".join(map(repr, KINDS)))
    schema = _SCHEMA[kind]
    for k in data:
        if k not in schema and k not in ("schema", "version", "kind"):
            raise c.bad(k, data[k], f"no such field in a {kind!r} design document")
    for k, (check, required) in schema.items():
        if k not in data:
            if required:
                raise c.bad(k, "nothing", f"the field {k!r} of a {kind!r} design (it is missing)")
            continue
        check(c, data[k], k)
    for group in _GROUPS[kind]:
        have = [k for k in group if k in data]
        if have and len(have) != len(group):
            missing = next(k for k in group if k not in data)
            raise c.bad(
                missing, "nothing", f"{', '.join(group)} together (the document has {have[0]})"
            )
    if kind == "dob" and not data["pn_inv_q_improper"] and "noise_gain" not in data:
        raise c.bad("noise_gain", "nothing", "the noise gains of a proper Pn^-1 Q")
    if "ss" in data:
        _check_ss(c, data)


def _check_ss(c: _Check, data: dict) -> None:
    ss = data["ss"]
    want = [key for tf, key in FILTERS.items() if tf in data]
    if not isinstance(ss, dict):
        raise c.bad("ss", _kind_of(ss), f"an object with the realisations {want}")
    for key in ss:
        if key not in want:
            raise c.bad(f"ss.{key}", "a realisation", f"one per discrete filter: {want}")
    for key in want:
        if key not in ss:
            raise c.bad(f"ss.{key}", "nothing", f"the realisation of the discrete filter {key}")
        c.ss(ss[key], f"ss.{key}")


def _upgrade_v1(data: dict, source: str) -> dict:
    """A version-1 object (no ``schema``/``version``/``kind``) in the version-2 layout:
    the kind from its fields (``pn``: dob), ``q_z_ss`` moved to ``ss.q``, and a
    realisation Python computes for a discrete filter that has none (``c_z`` of a
    ``qfilter`` design)."""
    kind = "dob" if "pn" in data else "qfilter"
    out = {"schema": SCHEMA, "version": VERSION, "kind": kind}
    out.update((k, v) for k, v in data.items() if k not in ("version", "q_z_ss"))
    ss = out.get("ss", {})
    if not isinstance(ss, dict) or "ts" not in data:
        return out  # _check_document names what is wrong
    ss = dict(ss)
    if "q_z_ss" in data:
        if "q" in ss:
            raise ParameterError(f"{source}: q_z_ss", "q_z_ss and ss.q", "one of them")
        ss["q"] = data["q_z_ss"]
    c = _Check(source)
    for tf, key in FILTERS.items():
        if tf in data and key not in ss:
            c.coeffs(data[tf], tf)
            c.positive(data["ts"], "ts")
            ss[key] = _ss_dict(_tf(data[tf], data["ts"]))
    if ss:
        out["ss"] = ss
    return out


def _tf(coeffs: dict, ts: float) -> Any:
    import control

    return control.tf(coeffs["num"], coeffs["den"], float(ts))


def _ss_dict(sysd: Any) -> dict:
    from .realization import to_discrete_ss

    A, B, C, D = to_discrete_ss(sysd)
    return {"A": A.tolist(), "B": B.tolist(), "C": C.tolist(), "D": D.tolist()}


# --------------------------------------------------------------------------- #
# building: design results and their documents
# --------------------------------------------------------------------------- #
def _finite(x: float | None) -> float | None:
    return float(x) if x is not None and math.isfinite(x) else None


def _kim_params(bn, dn, num=None, den=None):
    """``(B_n, D_n)``: the given ones, else those of a plant ``1/(a s^2 + b s)``."""
    if (
        (bn is None or dn is None)
        and num is not None
        and len(num) == 1
        and len(den) == 3
        and den[2] == 0
    ):
        bn = den[0] / num[0] if bn is None else bn
        dn = den[1] / num[0] if dn is None else dn
    return bn, dn


def _kim_order(q: str) -> str | None:
    from .specs import parse_q_spec

    family, params = parse_q_spec(q)
    return params[0] if family == "kim" else None


@dataclass(frozen=True)
class KimDiscrete:
    """``C(s) = c1 s + C0(s)`` as the motor-DOB block runs it: ``c1`` and ``C0(z)``."""

    C: Any
    c1: float
    C0z: Any
    method: str


def _kim_discrete(C: Any, ts: float, method: str, prewarp_hz: float | None) -> KimDiscrete:
    from .dob import discretize_motor_dob

    c1, C0z = discretize_motor_dob(
        C, ts, method, prewarp_hz=prewarp_hz if method == "tustin" else None
    )
    return KimDiscrete(C, float(c1), C0z, method)


@dataclass(frozen=True)
class QfilterDesign:
    """The result of :func:`design_qfilter` (what ``flexjoint design qfilter`` shows)."""

    q: str
    tau: float
    Q: Any
    dc_gain: float
    relative_degree: int
    bandwidth: float
    poles: list
    ts: float | None = None
    method: str | None = None
    Qz: Any = None
    kim_gains: Any = None
    kim: KimDiscrete | None = None
    C: Any = None


@dataclass(frozen=True)
class DobDesign:
    """The result of :func:`design_dob` (what ``flexjoint design dob`` shows)."""

    num: tuple
    den: tuple
    q: str
    tau: float
    ts: float
    method: str
    omega_convention: str
    rule: str
    Pn: Any
    filters: Any  # DOBFilters
    discrete: Any  # DiscreteDOB
    bounds: Any  # TauBounds
    bandwidth: float
    improper: bool
    noise: Any = None  # NoiseGain, None when Pn^-1 Q is improper
    kim: KimDiscrete | None = None


def design_qfilter(
    q: str,
    tau: float,
    ts: float | None = None,
    method: str = "zoh",
    prewarp_hz: float | None = None,
    bn: float | None = None,
    dn: float | None = None,
) -> QfilterDesign:
    """Design the Q-filter ``q`` (a spec such as ``"binomial:3,1"``, ``"kim:3-2"``) with
    time constant ``tau`` and, with ``ts``, discretise it by ``method``; the Kim & Chung
    family also gets its inner controller ``C(s)`` (``bn``, ``dn``) and, with ``ts``,
    ``c1`` and ``C0(z)``.  Design warnings are :class:`~flexjoint.design.DesignWarning`."""
    from . import _poly as P
    from .discretization import discretize
    from .qfilter import check_q, kim_gains, kim_inner_controller, q_from_spec
    from .responses import rejection_bandwidth

    Q = q_from_spec(q, tau, bn, dn)
    check_q(Q)
    num, den = P.tf_coeffs(Q)
    order = _kim_order(q)
    C = g = kim = Qz = None
    if order is not None:
        if bn is None or dn is None:  # q_from_spec has refused this already
            raise ParameterError("--bn/--dn", (bn, dn), "B_n and D_n for a kim: filter")
        C = kim_inner_controller(order, tau, bn, dn)
        g = kim_gains(order, tau, bn, dn)
    if ts is not None:
        Qz = discretize(Q, ts, method, prewarp_hz)
        if C is not None:
            kim = _kim_discrete(C, ts, method, prewarp_hz)
    return QfilterDesign(
        q=q,
        tau=float(tau),
        Q=Q,
        dc_gain=float(P.dc_value(num, den)),
        relative_degree=int(P.rel_degree(num, den)),
        bandwidth=float(rejection_bandwidth(Q)),
        poles=[[float(p.real), float(p.imag)] for p in np.roots(den)],
        ts=None if ts is None else float(ts),
        method=None if ts is None else method,
        Qz=Qz,
        kim_gains=g,
        kim=kim,
        C=C,
    )


def design_dob(
    num: Sequence[float],
    den: Sequence[float],
    q: str,
    tau: float,
    ts: float,
    method: str = "zoh",
    prewarp_hz: float | None = None,
    bn: float | None = None,
    dn: float | None = None,
    omega_convention: str = "lee_jung",
    rule: str = "period",
) -> DobDesign:
    """Design the DOB filters ``Q`` and ``Pn^-1 Q`` for ``Pn = num/den`` (highest power
    first), check them against Lee & Jung's time-constant bounds, discretise them with
    period ``ts`` by ``method``; the Kim & Chung family also gets ``c1`` and ``C0(z)``.
    A bound violation is a :class:`~flexjoint.design.DesignWarning`."""
    import control

    from . import _poly as P
    from .bounds import check_tau_bounds, plant_natural_frequency, tau_bounds
    from .dob import discretize_dob, dob_filters
    from .noise import noise_gain
    from .qfilter import kim_inner_controller, q_from_spec
    from .responses import rejection_bandwidth

    if ts is None:
        raise ParameterError("ts", None, "a sampling period [s] for the discrete DOB filters")
    num, den = [float(x) for x in num], [float(x) for x in den]
    Pn = control.tf(num, den)
    bn, dn = _kim_params(bn, dn, list(P.trim(num)), list(P.trim(den)))
    Q = q_from_spec(q, tau, bn, dn)
    order = _kim_order(q)
    f = dob_filters(Pn, Q, allow_improper=order is not None)
    w = plant_natural_frequency(Pn, omega_convention)
    bounds = tau_bounds(ts, w, rule)
    check_tau_bounds(tau, bounds)
    d = discretize_dob(Pn, Q, ts, method, prewarp_hz, allow_improper=order is not None)
    improper = f.rel_degree_q < f.rel_degree_pn
    ng = None
    if not improper:
        ng = noise_gain(Pn, Q, ts, method if method != "exact" else "zoh")
    kim = None
    if order is not None:
        C = kim_inner_controller(order, tau, bn, dn)
        # "exact" concerns the classic filters; C0 then takes backward Euler
        kim = _kim_discrete(C, ts, "backward_euler" if method == "exact" else method, prewarp_hz)
    return DobDesign(
        num=tuple(num),
        den=tuple(den),
        q=q,
        tau=float(tau),
        ts=float(ts),
        method=d.method,
        omega_convention=omega_convention,
        rule=rule,
        Pn=Pn,
        filters=f,
        discrete=d,
        bounds=bounds,
        bandwidth=float(rejection_bandwidth(Q)),
        improper=bool(improper),
        noise=ng,
        kim=kim,
    )


def document_of(
    result: DobDesign | QfilterDesign,
    warnings: Sequence[str] = (),
    plot: str | None = None,
) -> DesignDocument:
    """The document of a design result, with the design's ``warnings`` (messages) and the
    path of a Bode ``plot`` written beside it."""
    from .realization import coeffs_dict

    wb = result.bandwidth
    fields: dict[str, Any]
    if isinstance(result, DobDesign):
        tb = result.bounds.as_dict()
        tb["convention"] = result.omega_convention
        f, d = result.filters, result.discrete
        ss = {"q": _ss_dict(d.q), "pn_inv_q": _ss_dict(d.pn_inv_q)}
        fields = {
            "pn": coeffs_dict(result.Pn),
            "q_spec": result.q,
            "tau": result.tau,
            "ts": result.ts,
            "method": result.method,
            "q_s": coeffs_dict(f.q),
            "pn_inv_q_s": coeffs_dict(f.pn_inv_q),
            "q_z": coeffs_dict(d.q),
            "pn_inv_q_z": coeffs_dict(d.pn_inv_q),
            "ss": ss,
            "tau_bounds": tb,
            "rejection_bandwidth_rad_s": _finite(wb),
            "rejection_bandwidth_hz": _finite(wb / (2 * math.pi)),
            "pn_inv_q_improper": result.improper,
        }
        if result.noise is not None:
            ng = result.noise
            fields["noise_gain"] = {
                "torque_peak": ng.torque_peak,
                "torque_hf": ng.torque_hf,
                "output_peak": ng.output_peak,
                "torque_rms": ng.torque_rms,
                "output_rms": ng.output_rms,
            }
        if result.kim is not None:
            k = result.kim
            fields["c_s"] = coeffs_dict(k.C)
            fields.update(c1=k.c1, c_z=coeffs_dict(k.C0z), c_z_method=k.method)
            ss["c"] = _ss_dict(k.C0z)
        kind = "dob"
    else:
        fields = {
            "q_spec": result.q,
            "tau": result.tau,
            "q_s": coeffs_dict(result.Q),
            "dc_gain": result.dc_gain,
            "relative_degree": result.relative_degree,
            "rejection_bandwidth_rad_s": _finite(wb),
            "rejection_bandwidth_hz": _finite(wb / (2 * math.pi)),
            "poles": result.poles,
        }
        if result.C is not None:
            g = result.kim_gains
            fields["c_s"] = coeffs_dict(result.C)
            fields["kim_gains"] = {k: _finite(v) for k, v in vars(g).items() if k != "order"}
        if result.ts is not None:
            fields.update(ts=result.ts, method=result.method, q_z=coeffs_dict(result.Qz))
            fields["ss"] = {"q": _ss_dict(result.Qz)}
            if result.kim is not None:
                k = result.kim
                fields.update(c1=k.c1, c_z=coeffs_dict(k.C0z), c_z_method=k.method)
                fields["ss"]["c"] = _ss_dict(k.C0z)
        kind = "qfilter"
    if plot is not None:
        fields["plot"] = plot
    fields["warnings"] = list(warnings)
    return DesignDocument(kind, _plain(fields))


def _plain(v: Any) -> Any:
    """JSON values only: numpy arrays and scalars as lists and Python numbers."""
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple, np.ndarray)):
        return [_plain(x) for x in v]
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.floating):
        return float(v)
    return v


def _recorded(build: Callable[[], DobDesign | QfilterDesign]) -> DesignDocument:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DesignWarning)
        result = build()
    messages = [str(w.message) for w in caught if issubclass(w.category, DesignWarning)]
    return document_of(result, messages)


def dob_document(**inputs: Any) -> DesignDocument:
    """The document of :func:`design_dob` on ``inputs``, its design warnings recorded in
    ``warnings`` (what ``flexjoint design dob ... --json`` prints for the same inputs)."""
    return _recorded(lambda: design_dob(**inputs))


def qfilter_document(**inputs: Any) -> DesignDocument:
    """The document of :func:`design_qfilter` on ``inputs``, its warnings recorded."""
    return _recorded(lambda: design_qfilter(**inputs))
