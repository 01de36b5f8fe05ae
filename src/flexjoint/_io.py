"""Atomic file writes (internal).

One helper, :func:`atomic_write`, used wherever flexjoint writes a file that a reader
(or a resumed sweep) must find either complete or absent: sweep records, the sweep
table, ``sweep.json`` and simulation time series.
"""

from __future__ import annotations

import os
import re
import secrets
from collections.abc import Callable

__all__ = ["atomic_write", "temp_name_pattern"]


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
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:  # write_fn failed before creating it
            pass
        raise
    if durable:
        _fsync_dir(os.path.dirname(path))
