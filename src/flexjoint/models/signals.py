"""Scalar time signals with exact first and second derivatives.

Used for external torques (link or motor side), feed-forward torques and reference
trajectories.  Signals add: ``Step(1.0, t0=2) + Sine(0.1, freq_hz=0.5)``.

Examples
--------
>>> s = Quintic(t0=0.0, t1=2.0, y0=0.0, y1=1.0)
>>> s.value(1.0)
0.5
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from flexjoint.errors import (
    ParameterError,
    as_numbers,
    check_finite,
    check_nonnegative,
    check_positive,
    is_finite_number,
)
from flexjoint.models._fields import check_fields, checked


class Signal:
    """Sum of elementary terms; evaluated in the native core at every tick."""

    def __init__(self, terms: Sequence[Signal] = ()):
        flat: list = []
        for t in terms:
            for term in t.terms:
                flat.extend(term._expanded())
        self._terms = tuple(flat)

    @property
    def terms(self) -> tuple:
        return self._terms

    def __add__(self, other: Signal) -> Signal:
        other = as_signal(other, "signal")
        return Signal([self, other])

    __radd__ = __add__

    def __repr__(self) -> str:
        return " + ".join(repr(t) for t in self.terms) or "Signal()"

    def to_core(self):
        from flexjoint import _core

        sig = _core.Signal()
        for t in self.terms:
            sig.add(t._term())
        return sig

    def evaluate(self, t) -> np.ndarray:
        """Values and first two derivatives at the times ``t`` [s]: array (len(t), 3)."""
        return self.to_core().eval(np.atleast_1d(np.asarray(t, dtype=float)))

    def value(self, t: float) -> float:
        return float(self.evaluate([t])[0, 0])


class _Term(Signal):
    """An elementary term; subclasses define ``_term()`` returning the core term, or
    declare their fields with :func:`flexjoint.models._fields.checked` and the name of
    each in the core's term (``core``): then the checks run in the order of the fields
    (a message names ``<kind>.<field>``, the kind being the class's name in lower case,
    the core's ``TermKind``) and the core term is made from the fields."""

    @property
    def terms(self) -> tuple:
        return (self,)

    def _expanded(self) -> tuple:
        return (self,)

    def _core_term(self, kind: str, **fields):
        from flexjoint import _core

        term = _core.SignalTerm()
        term.kind = getattr(_core.TermKind, kind)
        for k, v in fields.items():
            setattr(term, k, v)
        return term

    def __post_init__(self):
        check_fields(self, type(self).__name__.lower())

    def _term(self):
        declared = dataclasses.fields(self)  # type: ignore[arg-type]
        fields = {f.metadata["core"]: getattr(self, f.name) for f in declared}
        return self._core_term(type(self).__name__.lower(), **fields)


@dataclass(frozen=True, repr=True)
class Constant(_Term):
    """``y = value``."""

    value_: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "value_", check_finite("signal.value", self.value_))

    def _term(self):
        return self._core_term("constant", a=self.value_)


@dataclass(frozen=True)
class Step(_Term):
    """``y = amplitude`` for ``t >= t0`` [s], else 0."""

    amplitude: float = checked(check_finite, core="a")
    t0: float = checked(check_nonnegative, "s", core="t0", default=0.0)


@dataclass(frozen=True)
class Pulse(_Term):
    """``amplitude`` on ``[t_on, t_off)`` [s] with linear ramps of ``ramp`` seconds at both
    edges (a hand pushing: ramp of ~1-2 s; an ideal step: ramp 0)."""

    amplitude: float = checked(check_finite, core="a")
    t_on: float = checked(check_nonnegative, "s", core="t0")
    t_off: float = checked(None, core="t1")  # after t_on + ramp: checked below
    ramp: float = checked(check_nonnegative, "s", core="ramp", default=0.0)

    def __post_init__(self):
        super().__post_init__()
        if not check_finite("pulse.t_off", self.t_off, "s") > self.t_on + self.ramp:
            raise ParameterError(
                "pulse.t_off", self.t_off, f"a time after t_on + ramp = {self.t_on + self.ramp} [s]"
            )


@dataclass(frozen=True)
class Sine(_Term):
    """``amplitude sin(2 pi freq_hz (t - t0) + phase) + offset`` for ``t >= t0``."""

    amplitude: float = checked(check_finite, core="a")
    freq_hz: float = checked(check_positive, "Hz", core="f")
    phase: float = checked(check_finite, "rad", core="phase", default=0.0)
    offset: float = checked(check_finite, core="b", default=0.0)
    t0: float = checked(check_nonnegative, "s", core="t0", default=0.0)


@dataclass(frozen=True)
class Quintic(_Term):
    """Point-to-point motion from ``y0`` at ``t0`` to ``y1`` at ``t1`` with zero velocity
    and acceleration at both ends (fifth-order polynomial)."""

    t0: float
    t1: float
    y0: float = 0.0
    y1: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "t0", check_nonnegative("quintic.t0", self.t0, "s"))
        if not check_finite("quintic.t1", self.t1, "s") > self.t0:
            raise ParameterError("quintic.t1", self.t1, f"a time after t0 = {self.t0} [s]")
        object.__setattr__(self, "y0", check_finite("quintic.y0", self.y0))
        object.__setattr__(self, "y1", check_finite("quintic.y1", self.y1))

    def _expanded(self) -> tuple:
        if self.y0 == 0.0:
            return (self,)
        return (Quintic(self.t0, self.t1, 0.0, self.y1 - self.y0), Constant(self.y0))

    def _term(self):
        return self._core_term("quintic", a=self.y1 - self.y0, t0=self.t0, t1=self.t1)

    def to_core(self):
        return Signal([self]).to_core()


@dataclass(frozen=True)
class Ramp(_Term):
    """``slope (t - t0)`` for ``t >= t0``."""

    slope: float = checked(check_finite, core="a")
    t0: float = checked(check_nonnegative, "s", core="t0", default=0.0)


class Table(_Term):
    """Piecewise-linear through the points ``(t[i], y[i])``; constant outside."""

    def __init__(self, t: Sequence[float], y: Sequence[float]):
        tt = as_numbers("table.t", t, "at least two times [s]")
        yy = as_numbers("table.y", y, "numbers (as many as table.t)")
        if tt.ndim != 1 or tt.size < 2:
            raise ParameterError("table.t", t, "at least two times [s]")
        if yy.shape != tt.shape:
            raise ParameterError("table.y", y, f"{tt.size} values (as many as table.t)")
        if not (np.all(np.isfinite(tt)) and np.all(np.isfinite(yy))):
            raise ParameterError("table", (t, y), "finite numbers")
        if np.any(np.diff(tt) <= 0):
            raise ParameterError("table.t", t, "strictly increasing times [s]")
        self.t = tuple(tt.tolist())
        self.y = tuple(yy.tolist())

    def __repr__(self) -> str:
        return f"Table(<{len(self.t)} points>)"

    def _term(self):
        return self._core_term("table", ts=list(self.t), ys=list(self.y))


def as_signal(value, name: str) -> Signal:
    """A Signal from a Signal, a number (constant) or None (zero)."""
    if value is None:
        return Signal()
    if isinstance(value, Signal):
        return value
    if is_finite_number(value):
        return Constant(float(value))
    raise ParameterError(name, value, "a flexjoint Signal or a number")
