"""Error types and small validation helpers shared by every layer.

Every check raises :class:`ParameterError` (a :class:`ValueError`) whose
message names the parameter, the value received and what was expected, in one
line, e.g. ``drive.B: got -1.0, expected a positive number [kg m^2]``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from typing import Any

import numpy as np

__all__ = [
    "FlexjointError",
    "ParameterError",
    "SimulationDiverged",
    "check_positive",
    "check_nonnegative",
    "check_finite",
    "check_int",
    "check_vector",
    "as_numbers",
    "parse_coefficients",
    "is_number",
    "is_finite_number",
    "check_choice",
    "did_you_mean",
    "exit_text",
]


class FlexjointError(Exception):
    """Base class of every error flexjoint raises on purpose."""


class ParameterError(FlexjointError, ValueError):
    """A parameter is out of range, of the wrong size or of the wrong kind."""

    def __init__(self, name: str, value: Any, expected: str):
        self.name = name
        self.value = value
        self.expected = expected
        super().__init__(f"{name}: got {_short(value)}, expected {expected}")

    def __reduce__(self):  # picklable: errors cross process-pool and Dask boundaries
        return (type(self), (self.name, self.value, self.expected))


class SimulationDiverged(FlexjointError, RuntimeError):
    """A simulation stopped because the state became non-finite or left its bound.

    The samples computed before the divergence are kept in :attr:`result`.
    """

    def __init__(self, message: str, t: float, state: str, result: Any = None):
        self.t = t
        self.state = state
        self.result = result
        super().__init__(message)

    def __reduce__(self):
        return (type(self), (self.args[0], self.t, self.state, self.result))


def _short(value: Any) -> str:
    try:
        text = repr(value)
    except (RecursionError, ValueError):  # nested thousands deep; an int of 5000 digits
        text = f"<{type(value).__name__} too large to print>"
    if isinstance(value, np.ndarray):
        text = np.array2string(value, precision=6, threshold=8)
        text = f"array{text} (shape {value.shape})"
    return text if len(text) <= 120 else text[:117] + "..."


def is_number(value: Any) -> bool:
    """Is ``value`` a real number: a Python or numpy integer or float, never a bool
    (``True`` is not 1 here) nor a string (``"5"`` is not 5)?"""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )


def is_finite_number(value: Any) -> bool:
    """Is ``value`` a number (:func:`is_number`) whose float is finite?  An integer beyond
    the float range (``10**400``) is not."""
    if not is_number(value):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


def check_finite(name: str, value: Any, unit: str = "") -> float:
    """Return ``value`` as a float, or raise if it is not a finite number."""
    return _number(name, value, "a finite number", unit)


def check_int(
    name: str, value: Any, lo: int = 0, hi: int | None = None, what: str = "", unit: str = ""
) -> int:
    """Return ``value`` as an int, or raise unless it is an integer (Python or numpy, not
    a bool, not a float) with ``lo <= value <= hi``.  ``what`` replaces the default
    expectation (``"an integer >= lo"`` or ``"an integer in [lo, hi]"``) in the message."""
    if not what:
        what = f"an integer >= {lo}" if hi is None else f"an integer in [{lo}, {hi}]"
    ok = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if not ok or value < lo or (hi is not None and value > hi):
        raise ParameterError(name, value, f"{what}{_u(unit)}")
    return int(value)


def check_positive(name: str, value: Any, unit: str = "") -> float:
    """Return ``value`` as a float, or raise if it is not finite and > 0."""
    x = _number(name, value, "a positive number", unit)
    if not x > 0.0:
        raise ParameterError(name, value, f"a positive number{_u(unit)}")
    return x


def check_nonnegative(name: str, value: Any, unit: str = "") -> float:
    """Return ``value`` as a float, or raise if it is not finite and >= 0."""
    x = _number(name, value, "a non-negative number", unit)
    if not x >= 0.0:
        raise ParameterError(name, value, f"a non-negative number{_u(unit)}")
    return x


def check_vector(name: str, value: Any, n: int, unit: str = "") -> np.ndarray:
    """Return ``value`` as a float vector of length ``n`` (scalars broadcast)."""
    arr = as_numbers(name, value, f"{n} numbers{_u(unit)}")
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ParameterError(name, value, f"{n} numbers (one per joint){_u(unit)}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(name, value, f"{n} finite numbers{_u(unit)}")
    return arr


def as_numbers(name: str, value: Any, expected: str) -> np.ndarray:
    """``value`` (a number, or a list/tuple/array of numbers, nested) as a float array;
    raise ``ParameterError(name, value, expected)`` if any entry is not a number (a
    string, a bool, None, an object).  Finiteness and shape are the caller's."""
    if is_number(value):
        try:
            return np.asarray(float(value))
        except OverflowError:  # an int beyond the float range
            raise ParameterError(name, value, expected) from None
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "iuf":
            raise ParameterError(name, value, expected)
        return value.astype(float)
    if not isinstance(value, (list, tuple)):
        raise ParameterError(name, value, expected)
    stack: list = [value]
    while stack:  # iterative: a deeply nested list is refused, not a RecursionError
        item = stack.pop()
        for x in item:
            if isinstance(x, (list, tuple)):
                stack.append(x)
            elif isinstance(x, np.ndarray):
                if x.dtype.kind not in "iuf":
                    raise ParameterError(name, value, expected)
            elif not is_number(x):
                raise ParameterError(name, value, expected)
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):  # ragged nesting, an int beyond float
        raise ParameterError(name, value, expected) from None


def parse_coefficients(name: str, text: str | Iterable[str], expected: str) -> list[float]:
    """The coefficients of a polynomial written as text: one string, or several (the
    words of a command line), each holding numbers separated by spaces, commas or
    semicolons (``"1 0 -5.57"``, ``["1,0", "-5.57"]``).  A string holding a word that
    is no plain number (``1_000`` included) is refused as ``name: got <that string>, expected <expected>``, one
    holding an infinity or a NaN as not finite, and no number at all as no
    coefficient.

    >>> parse_coefficients("--den", ["1,", "0;-5.57"], "numbers")
    [1.0, 0.0, -5.57]
    """
    strings = [text] if isinstance(text, str) else list(text)
    words = [(s, w) for s in strings for w in re.split(r"[\s,;]+", str(s)) if w]
    values = []
    for s, w in words:
        try:
            if "_" in w:  # float() reads "1_000" as 1000; a typed coefficient is plain
                raise ValueError(w)
            values.append(float(w))
        except ValueError:
            raise ParameterError(name, s, expected) from None
    for (s, _), x in zip(words, values):
        if not math.isfinite(x):
            raise ParameterError(name, s, "finite numbers")
    if not values:
        raise ParameterError(name, text, "at least one coefficient")
    return values


def did_you_mean(value: Any, choices: Iterable[str]) -> str:
    """``" (did you mean 'x'?)"`` for the choice closest to a mistyped string, or ``""``."""
    import difflib

    if not isinstance(value, str):
        return ""
    by_lower = {str(c).lower(): str(c) for c in choices}
    close = difflib.get_close_matches(value.lower(), list(by_lower), n=1, cutoff=0.6)
    return f" (did you mean {by_lower[close[0]]!r}?)" if close else ""


def check_choice(name: str, value: Any, choices: Iterable[str]) -> str:
    """Return ``value`` if it is one of ``choices``, else raise (suggesting the closest)."""
    options = list(choices)
    if value not in options:
        raise ParameterError(
            name,
            value,
            "one of " + ", ".join(repr(c) for c in options) + did_you_mean(value, options),
        )
    return value


def _number(name: str, value: Any, what: str, unit: str) -> float:
    if not is_number(value):
        raise ParameterError(name, value, f"{what}{_u(unit)}")
    try:
        x = float(value)
    except OverflowError:  # an int beyond the float range
        raise ParameterError(name, value, f"{what}{_u(unit)}") from None
    if not math.isfinite(x):
        raise ParameterError(name, value, f"{what}{_u(unit)}")
    return x


def _u(unit: str) -> str:
    return f" [{unit}]" if unit else ""


def exit_text(exitcode: int | None) -> str:
    """How a child process ended, in words: ``SIGSEGV``, ``exit status 7``
    (``multiprocessing``'s ``exitcode``: negative for a signal)."""
    import signal

    if exitcode is None:
        return "no exit status"
    if exitcode < 0:
        try:
            return signal.Signals(-exitcode).name
        except ValueError:
            return f"signal {-exitcode}"
    return f"exit status {exitcode}"
