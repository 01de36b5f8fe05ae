"""Fields of the frozen parameter objects declared with their rule: :func:`checked`
declares a dataclass field with its check (:mod:`flexjoint.errors`) and unit, and
:func:`check_fields` runs the checks of an object's fields in their order, naming each
``<prefix>.<field>`` in its message and keeping the checked value (a float)."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

__all__ = ["checked", "check_fields"]

#: a check of :mod:`flexjoint.errors`: (name, value, unit) -> the value as a float
Check = Callable[[str, Any, str], float]


def checked(check: Check | None, unit: str = "", **kw: Any) -> Any:
    """A dataclass field checked by ``check`` in ``unit`` (None: the class checks it
    itself); ``kw``: ``default``, and more metadata (e.g. a signal term's name of the
    field in the core)."""
    default = kw.pop("default", dataclasses.MISSING)
    return dataclasses.field(default=default, metadata={"check": check, "unit": unit, **kw})


def check_fields(obj: Any, prefix: str) -> None:
    """Run the checks of ``obj``'s :func:`checked` fields in their order; a refused
    value raises :class:`~flexjoint.errors.ParameterError` naming ``prefix.field``."""
    for f in dataclasses.fields(obj):
        check = f.metadata.get("check")
        if check is not None:
            value = check(f"{prefix}.{f.name}", getattr(obj, f.name), f.metadata["unit"])
            object.__setattr__(obj, f.name, value)
