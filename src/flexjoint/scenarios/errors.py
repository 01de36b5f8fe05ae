"""The scenario layer's error: one line naming the file, the field and what was expected."""

from __future__ import annotations

from typing import Any

from flexjoint.errors import FlexjointError, ParameterError

__all__ = ["ScenarioError", "from_parameter_error", "short"]


def short(v: Any) -> str:
    """``repr(v)``, cut to 80 characters for a one-line message."""
    try:
        t = repr(v)
    except (RecursionError, ValueError):  # nested thousands deep; an int of 5000 digits
        t = f"<{type(v).__name__} too large to print>"
    return t if len(t) <= 80 else t[:77] + "..."


class ScenarioError(FlexjointError, ValueError):
    """A scenario file is malformed: names the file, the field and what was expected.

    The field is the dotted path into the TOML structure (list items by index, e.g.
    ``variants.1.controllers.0.tau``).
    """

    def __init__(self, file: str, field: str, message: str):
        self.file = file
        self.field = field
        self.detail = message
        super().__init__(f"{file}: {field}: {message}")

    def __reduce__(self):  # picklable across process pools
        return (type(self), (self.file, self.field, self.detail))


def from_parameter_error(
    file: str, prefix: str, err: ParameterError, keep_path: bool = False
) -> ScenarioError:
    """Re-home a constructor's :class:`ParameterError` under the TOML path ``prefix``:
    ``<prefix>.<leaf of err.name>``, or ``err.name`` itself with ``keep_path`` (an error
    already named by its TOML path)."""
    if keep_path:
        field = err.name
    else:
        leaf = err.name.split(".")[-1].split("[")[0]
        field = f"{prefix}.{leaf}" if prefix else err.name
    return ScenarioError(file, field, f"got {short(err.value)}, expected {err.expected}")
