"""Error types and small validation helpers shared by every layer.

Every check raises :class:`ParameterError` (a :class:`ValueError`) whose
message names the parameter, the value received and what was expected, in one
line, e.g. ``drive.B: got -1.0, expected a positive number [kg m^2]``.
"""

from __future__ import annotations

import math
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
    "check_vector",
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
    text = repr(value)
    if isinstance(value, np.ndarray):
        text = np.array2string(value, precision=6, threshold=8)
        text = f"array{text} (shape {value.shape})"
    return text if len(text) <= 120 else text[:117] + "..."


def check_finite(name: str, value: Any, unit: str = "") -> float:
    """Return ``value`` as a float, or raise if it is not a finite number."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, f"a finite number{_u(unit)}") from None
    if not math.isfinite(x):
        raise ParameterError(name, value, f"a finite number{_u(unit)}")
    return x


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
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(name, value, f"{n} numbers{_u(unit)}") from None
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ParameterError(name, value, f"{n} numbers (one per joint){_u(unit)}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(name, value, f"{n} finite numbers{_u(unit)}")
    return arr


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
    if isinstance(value, bool):
        raise ParameterError(name, value, f"{what}{_u(unit)}")
    try:
        x = float(value)
    except (TypeError, ValueError):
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
