"""File helpers (internal): atomic writes and the reading of TOML input files.

:func:`atomic_write` is used wherever flexjoint writes a file that a reader (or a resumed
sweep) must find either complete or absent: sweep records, the sweep table,
``sweep.json`` and simulation time series.  :func:`read_toml` reads a scenario or sweep
file, refusing what Python's TOML parser would turn into a traceback (bytes that are
not UTF-8, nesting deeper than :data:`MAX_TOML_DEPTH`).
"""

from __future__ import annotations

import os
import re
import secrets
from collections.abc import Callable

__all__ = ["atomic_write", "temp_name_pattern", "read_toml", "TomlInputError", "MAX_TOML_DEPTH"]

#: the deepest nesting of tables and arrays a scenario or sweep file may have
MAX_TOML_DEPTH = 32


class TomlInputError(ValueError):
    """A TOML input file cannot be read as data: ``where`` is ``"(encoding)"``,
    ``"(syntax)"`` or ``"(nesting)"``; ``got`` and ``expected`` say why (one line:
    :attr:`detail` is ``"<got>, expected <expected>"``)."""

    def __init__(self, where: str, got: str, expected: str):
        self.where = where
        self.got = got
        self.expected = expected
        self.detail = f"{got}, expected {expected}"
        super().__init__(f"{where}: {self.detail}")

    def __reduce__(self):
        return (type(self), (self.where, self.got, self.expected))


def read_toml(path: str | os.PathLike) -> dict:
    """The table of the TOML file ``path``.

    Raises :class:`OSError` when it cannot be read and :class:`TomlInputError` when its
    bytes are not UTF-8, it is not valid TOML, or its tables and arrays nest deeper than
    :data:`MAX_TOML_DEPTH` (checked before anything recurses over the data; a parser
    recursion on deeper text is caught and reported the same way).
    """
    import tomllib

    with open(path, "rb") as f:
        data = f.read()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise TomlInputError(
            "(encoding)",
            f"byte 0x{data[e.start]:02x} at offset {e.start}, not UTF-8",
            "a UTF-8 text file",
        ) from None
    deep = (
        f"tables/arrays nested deeper than {MAX_TOML_DEPTH}",
        f"at most {MAX_TOML_DEPTH} levels",
    )
    try:
        table = tomllib.loads(text)
    except RecursionError:
        raise TomlInputError("(nesting)", *deep) from None
    except ValueError as e:  # TOMLDecodeError, or an integer of more than 4300 digits
        first = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise TomlInputError("(syntax)", f"invalid TOML ({first})", "valid TOML") from None
    stack = [(table, 1)]
    while stack:  # iterative: the check itself never recurses
        node, depth = stack.pop()
        if depth > MAX_TOML_DEPTH:
            raise TomlInputError("(nesting)", *deep)
        children = node.values() if isinstance(node, dict) else node
        stack.extend((c, depth + 1) for c in children if isinstance(c, (dict, list)))
    return table


def _temp_path(path: str) -> str:
    d, name = os.path.split(path)
    return os.path.join(d, f".{name}.{os.getpid()}.{secrets.token_hex(6)}.tmp")


def temp_name_pattern(name: str) -> re.Pattern:
    """Regular expression matching the temporary file names :func:`atomic_write` uses
    for a target called ``name`` (``.{name}.{pid}.{token}.tmp``; group 1 is the pid)."""
    return re.compile(rf"^\.{re.escape(name)}\.(\d+)\.[0-9a-f]+\.tmp$")


def _fsync_path(path: str) -> None:
    # POSIX allows fsync on a read-only descriptor; Windows needs write access.
    fd = os.open(path, os.O_RDONLY if os.name == "posix" else os.O_RDWR)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(directory: str) -> None:
    flag = getattr(os, "O_DIRECTORY", None)
    if flag is None:  # Windows: directories cannot be opened/fsynced; rename is journaled
        return
    fd = os.open(directory or ".", os.O_RDONLY | flag)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def atomic_write(
    path: str | os.PathLike, write_fn: Callable[[str], object], durable: bool = False
) -> None:
    """Write ``path`` atomically: readers see the old file or the whole new one.

    ``write_fn(tmp_path)`` writes the content to a temporary file in the same directory
    (``.{name}.{pid}.{token}.tmp``, unique per call, so concurrent threads and processes
    never share one); it is then moved over ``path`` with :func:`os.replace`, which is
    atomic on POSIX (same file system).  If anything raises (including
    ``KeyboardInterrupt``) the temporary file is removed and the exception re-raised;
    ``path`` is left untouched.

    Parameters
    ----------
    path : str or os.PathLike
        The target file.
    write_fn : callable
        ``write_fn(tmp_path: str)``; must create and write ``tmp_path``.
    durable : bool
        Also survive an OS crash or power loss: ``fsync`` the temporary file before the
        rename and the directory after it (without the directory fsync the rename itself
        may be lost).
    """
    path = os.fspath(path)
    tmp = _temp_path(path)
    try:
        write_fn(tmp)
        if durable:
            _fsync_path(tmp)
        os.replace(tmp, path)
    except BaseException as e:
        try:
            os.unlink(tmp)
        except OSError:  # write_fn failed before creating it
            pass
        if isinstance(e, OSError) and e.filename == tmp and e.strerror:
            # name the file the caller asked for, not our temporary one
            raise OSError(e.errno, e.strerror, path) from None
        raise
    if durable:
        _fsync_dir(os.path.dirname(path))
