"""Reading a design's JSON (``flexjoint design ... --json``) with stated limits.

A design JSON is a few kilobytes nested four levels deep (``ss`` -> ``q`` -> ``A`` ->
a row).  A file from outside is untrusted: :func:`load_design_json` refuses one larger
than :data:`MAX_JSON_BYTES` or nested deeper than :data:`MAX_JSON_DEPTH` before it is
parsed, so a 10^5-deep file is one line naming the option, not a ``RecursionError``.
"""

from __future__ import annotations

import json
import os
import re
import sys
from typing import Any

import numpy as np

from flexjoint.errors import ParameterError

__all__ = ["MAX_JSON_BYTES", "MAX_JSON_DEPTH", "load_design_json", "json_depth"]

#: largest design JSON read [bytes]
MAX_JSON_BYTES = 4 << 20
#: deepest nesting of arrays and objects in a design JSON
MAX_JSON_DEPTH = 32

_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"', re.DOTALL)


def json_depth(text: str | bytes) -> int:
    """The deepest nesting of ``[`` and ``{`` in a JSON text (strings ignored), without
    parsing it.

    >>> json_depth('{"a": [[1, 2], "[[["]}')
    3
    """
    raw = text.encode("utf-8", "surrogatepass") if isinstance(text, str) else bytes(text)
    raw = _STRING.sub(b"", raw)
    b = np.frombuffer(raw, dtype=np.uint8)
    step = np.isin(b, (ord("["), ord("{"))).astype(np.int64)
    step -= np.isin(b, (ord("]"), ord("}")))
    return int(np.cumsum(step).max(initial=0))


def load_design_json(path: str | os.PathLike, name: str = "design") -> Any:
    """The parsed JSON of ``path`` (``"-"``: standard input), or one
    :class:`~flexjoint.errors.ParameterError` naming ``name`` and the file: not
    readable (an ``OSError`` with the file name), larger than :data:`MAX_JSON_BYTES`,
    nested deeper than :data:`MAX_JSON_DEPTH`, or not JSON.

    >>> import tempfile
    >>> with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
    ...     _ = f.write("[" * 100000 + "]" * 100000)
    >>> try:
    ...     load_design_json(f.name, "--from-json")
    ... except ValueError as e:
    ...     print(str(e).split(", expected ")[1])
    a design JSON nested at most 32 deep (this one: 100000)
    """
    p = os.fspath(path)
    try:
        if p == "-":
            raw = sys.stdin.buffer.read(MAX_JSON_BYTES + 1)
        else:
            with open(p, "rb") as f:
                raw = f.read(MAX_JSON_BYTES + 1)
    except OSError as e:
        raise OSError(e.errno, e.strerror, p) from None
    if len(raw) > MAX_JSON_BYTES:
        raise ParameterError(
            name, p, f"a design JSON of at most {MAX_JSON_BYTES} bytes (this one is larger)"
        )
    depth = json_depth(raw)
    if depth > MAX_JSON_DEPTH:
        raise ParameterError(
            name, p, f"a design JSON nested at most {MAX_JSON_DEPTH} deep (this one: {depth})"
        )
    try:
        return json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise ParameterError(name, p, "a UTF-8 JSON text") from None
    except json.JSONDecodeError as e:
        raise ParameterError(
            name,
            p,
            f"the JSON of 'flexjoint design ... --json' ({e.msg} at line {e.lineno})",
        ) from None
    except RecursionError:  # not reached below MAX_JSON_DEPTH; kept as a guard
        raise ParameterError(
            name, p, f"a design JSON nested at most {MAX_JSON_DEPTH} deep"
        ) from None
