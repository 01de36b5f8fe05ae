"""Small helpers every layer shares (bottom layer: imports nothing of flexjoint, and
nothing heavy at import, so that ``import flexjoint`` stays light).

* :func:`jsonable`: a JSON-ready copy of results (numpy to Python, non-finite floats
  to null);
* :func:`lazy_attributes`: a package's public names imported on first use;
* :func:`one_line_error` and :class:`OneLineParser`: the command line's one-line
  argparse errors (status 2);
* :func:`add_command`: a sub-command from its handler and its text, written once;
* :class:`ContentCache`: a bounded, thread-safe memo keyed by the content of its inputs
  (the gain designs, the parsed URDF models).
"""

from __future__ import annotations

import argparse
import importlib
import math
import sys
import threading
from collections import OrderedDict
from collections.abc import Callable, Mapping
from typing import Any, NoReturn

__all__ = [
    "jsonable",
    "lazy_attributes",
    "one_line_error",
    "OneLineParser",
    "add_command",
    "ContentCache",
]


def jsonable(x: Any, *, other: Callable[[Any], Any] | None = None, finite: bool = True) -> Any:
    """A JSON-ready copy of ``x``, recursively: mapping keys as strings, tuples, lists
    and numpy arrays as lists, numpy scalars as Python ones, and (``finite``) NaN and
    infinities as None, since strict JSON has no such numbers.  Any other object is
    ``other(obj)`` when given, else left as it is (``json.dumps`` then refuses it).

    >>> import numpy as np
    >>> jsonable({"a": np.array([1.0, np.nan]), 2: (np.int64(3), True)})
    {'a': [1.0, None], '2': [3, True]}
    """
    if x is None or isinstance(x, (str, bool)):
        return x
    if isinstance(x, int):
        return int(x)
    if isinstance(x, float):
        return float(x) if not finite or math.isfinite(x) else None
    if isinstance(x, Mapping):
        return {str(k): jsonable(v, other=other, finite=finite) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v, other=other, finite=finite) for v in x]
    module = type(x).__module__
    if module == "numpy" and hasattr(x, "tolist"):  # arrays and numpy scalars
        return jsonable(x.tolist(), other=other, finite=finite)
    return other(x) if other is not None else x


def lazy_attributes(
    package: str, where: Mapping[str, str], namespace: dict[str, Any]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for a package whose public names live in its modules
    and are imported on first use (so importing the package imports none of them).

    ``where`` maps a name to the module it comes from, relative to ``package``
    (``{"simulate": "sim"}``); the value found is kept in ``namespace`` (the package's
    ``globals()``), so the module is looked up once.  ``__dir__`` lists the lazy names
    too (tab completion).
    """

    def __getattr__(name: str) -> Any:
        mod = where.get(name)
        if mod is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f"{package}.{mod}"), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(where) | set(namespace.get("__all__", ())))

    return __getattr__, __dir__


def one_line_error(prog: str, message: str) -> NoReturn:
    """The command line's answer to bad arguments: ``<prog>: error: <message>`` as one
    line on stderr, exit status 2."""
    sys.stderr.write(f"{prog}: error: {message}\n")
    raise SystemExit(2)


class OneLineParser(argparse.ArgumentParser):
    """An argparse parser whose errors are :func:`one_line_error` (no usage block); its
    sub-command parsers are of this class too."""

    def error(self, message: str) -> NoReturn:
        one_line_error(self.prog, message)


def add_command(
    subparsers: Any, name: str, func: Callable[[Any], Any] | None, doc: str, **kwargs: Any
) -> argparse.ArgumentParser:
    """Add the sub-command ``name`` to ``subparsers`` (an ``add_subparsers()`` result).

    ``doc`` is the command's text, laid out as a docstring: its first paragraph is the
    one-line help in the parent's list of commands, the paragraphs after it (if any) the
    description its own ``--help`` shows (argparse re-flows both).  ``func`` (called as
    ``args.func(args)``, it returns the exit status) is set as the default of ``func``
    when given; ``kwargs`` go to ``add_parser`` (``usage``, ``add_help``...).

    >>> top = argparse.ArgumentParser(prog="tool")
    >>> p = add_command(top.add_subparsers(), "hi", len, "say hi\\n\\nPrint a greeting.")
    >>> p.description, top.parse_args(["hi"]).func is len
    ('Print a greeting.', True)
    """
    summary, _, body = doc.strip().partition("\n\n")
    description = " ".join(body.split()) or None
    p = subparsers.add_parser(
        name, help=" ".join(summary.split()), description=description, **kwargs
    )
    if func is not None:
        p.set_defaults(func=func)
    return p


class ContentCache:
    """A bounded, thread-safe memo of a pure function, keyed by the *content* of its
    inputs (numbers, file bytes, not object identity): what is the same across many
    scenario objects, validations, builds and sweep runs (a robot's gain design, a parsed
    URDF model) is computed once.  Only successful results are kept; the least recently
    used entry goes first beyond ``maxsize``.

    >>> cache = ContentCache(2)
    >>> cache.get(("a", 1), lambda: 41 + 1), cache.get(("a", 1), lambda: 0)
    (42, 42)
    >>> cache.hits, cache.misses
    (1, 1)
    """

    def __init__(self, maxsize: int = 512):
        self.maxsize = maxsize
        self._data: OrderedDict = OrderedDict()
        self._lock = threading.Lock()
        self.hits = 0
        self.misses = 0

    def get(self, key: Any, compute: Callable[[], Any]) -> Any:
        """The value of ``key``, computed by ``compute()`` (outside the lock: a slow
        computation does not block other threads) the first time."""
        with self._lock:
            if key in self._data:
                self._data.move_to_end(key)
                self.hits += 1
                return self._data[key]
            self.misses += 1
        value = compute()
        with self._lock:
            self._data[key] = value
            while len(self._data) > self.maxsize:
                self._data.popitem(last=False)
        return value

    def clear(self) -> None:
        with self._lock:
            self._data.clear()
            self.hits = self.misses = 0
