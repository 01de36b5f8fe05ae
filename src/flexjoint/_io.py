"""File helpers (internal): atomic writes and the reading of TOML input files.

:func:`atomic_write` is used wherever flexjoint writes a file that a reader (or a resumed
sweep) must find either complete or absent: sweep records, the sweep table,
``sweep.json`` and simulation time series.  :func:`read_toml` reads a scenario or sweep
file, refusing what Python's TOML parser would turn into a traceback (bytes that are
not UTF-8, nesting deeper than :data:`MAX_TOML_DEPTH`).
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import json
import os
import re
import secrets
import shutil
import stat
import sys
from collections.abc import Callable, Iterator, Sequence
from typing import Any

__all__ = [
    "atomic_write",
    "temp_name_pattern",
    "output_dir",
    "check_output_dir",
    "check_output_file",
    "read_marker",
    "write_marker",
    "recover",
    "MARKER",
    "FORCE_HELP",
    "read_toml",
    "TomlInputError",
    "MAX_TOML_DEPTH",
    "add_marker_entry",
    "toml_value",
    "toml_key",
]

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
    stack: list[tuple[Any, int]] = [(table, 1)]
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


# ---------------------------------------------------------------------------------------
# Output folders: the rule of every command that writes a folder the user names (--out)
# ---------------------------------------------------------------------------------------
#: the file that marks a folder as flexjoint's own (JSON: command, version, entries)
MARKER = ".flexjoint"
#: the help of every command's --force
FORCE_HELP = "write into a --out folder flexjoint did not make (only its own entries change)"
_JOURNAL = ".flexjoint-journal"
_INNER = re.compile(r"^\.flexjoint-(new|old)-(\d+)-[0-9a-f]+$")
_RENAME_EXCHANGE = 2
_AT_FDCWD = -100
_renameat2: Any = None  # None: not looked up yet; False: not available


def _sibling_pattern(name: str) -> re.Pattern:
    return re.compile(rf"^\.{re.escape(name)}\.flexjoint-(new|old)-(\d+)-[0-9a-f]+$")


def _legacy_pattern(name: str) -> re.Pattern:
    # what flexjoint 0.1's atomic_dir left beside an interrupted run (tmp: its partial
    # output; old: the previous content of the folder, possibly the user's)
    return re.compile(rf"^\.{re.escape(name)}\.(tmp|old)-(\d+)-[0-9a-f]+$")


def _exchange(a: str, b: str) -> bool:
    """Swap the names ``a`` and ``b`` atomically (Linux renameat2 RENAME_EXCHANGE);
    False when this system or file system cannot (the caller falls back to renames)."""
    global _renameat2
    if _renameat2 is None:
        _renameat2 = False
        if sys.platform.startswith("linux"):
            try:
                libc = ctypes.CDLL(None, use_errno=True)
                fn = libc.renameat2
                fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p]
                fn.argtypes += [ctypes.c_uint]
                fn.restype = ctypes.c_int
                _renameat2 = fn
            except (OSError, AttributeError):
                pass
    if not _renameat2:
        return False
    if _renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), b)


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True
    return True


def _plain_name(x: object) -> bool:
    return isinstance(x, str) and x not in ("", ".", "..") and "/" not in x and "\0" not in x


def read_marker(folder: str | os.PathLike) -> dict | None:
    """The marker of a folder flexjoint wrote (``{"command", "version", "entries"}``), or
    None when ``folder`` has no valid one (a file from outside is never trusted)."""
    path = os.path.join(os.fspath(folder), MARKER)
    try:
        st = os.lstat(path)
        if not stat.S_ISREG(st.st_mode) or st.st_size > 1 << 20:
            return None
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or not isinstance(data.get("command"), str):
        return None
    entries = data.get("entries")
    if not isinstance(entries, list) or not all(_plain_name(e) for e in entries):
        return None
    return data


def _own_names(folder: str) -> set[str]:
    """Names inside ``folder`` that flexjoint's swap machinery uses."""
    tmp = temp_name_pattern(_JOURNAL)
    return {n for n in os.listdir(folder) if n == _JOURNAL or _INNER.match(n) or tmp.match(n)}


def _state(out: str) -> tuple[str, dict | None]:
    """``("absent" | "empty" | "own" | "mixed" | "foreign", marker)``: ``own`` holds only
    the entries its marker lists, ``mixed`` those and other (the user's) files, or (no
    marker) only folders flexjoint wrote; ``foreign`` anything else."""
    if not os.path.lexists(out):
        return "absent", None
    names = set(os.listdir(out)) - _own_names(out)
    if not names:
        return "empty", None
    marker = read_marker(out)
    if marker is None:
        # only folders flexjoint wrote (results/<name> of several `flexjoint run`s)
        if all(read_marker(os.path.join(out, n)) is not None for n in names):
            return "mixed", None
        return "foreign", None
    if names - {MARKER} <= set(marker["entries"]):
        return "own", marker
    return "mixed", marker


def _target(out: str | os.PathLike, option: str) -> str:
    """The absolute folder ``out`` names (a symbolic link: the folder it points to)."""
    from flexjoint.errors import ParameterError

    text = os.fspath(out)
    if text == "":
        raise ParameterError(option, text, "a folder name")
    path = os.path.abspath(text)
    if os.path.islink(path):
        path = os.path.realpath(path)
    if os.path.lexists(path) and not os.path.isdir(path):
        raise ParameterError(option, text, "a folder (it is a file: name another --out)")
    if os.path.dirname(path) == path:
        raise ParameterError(option, text, "a folder that is not the root of the file system")
    return path


def check_output_dir(out: str | os.PathLike, *, force: bool = False, option: str = "--out") -> str:
    """Refuse, before any work, an ``out`` that :func:`output_dir` would refuse: a file,
    or a non-empty folder flexjoint did not write (unless ``force``).  Returns the
    absolute folder.  Raises :class:`~flexjoint.errors.ParameterError`."""
    from flexjoint.errors import ParameterError

    path = _target(out, option)
    if os.path.isdir(path):
        state, _ = _state(path)
        if state == "foreign" and not force:
            raise ParameterError(
                option,
                os.fspath(out),
                "an empty folder or one flexjoint wrote (this one holds other files: name "
                "another folder, or add --force to replace only flexjoint's entries in it)",
            )
    return path


def check_output_file(
    path: str | os.PathLike,
    *,
    mark: str | None = None,
    force: bool = False,
    option: str = "--report",
    suffixes: Sequence[str] | None = None,
) -> str:
    """Check, before any work, a single output file ``path`` of ``option``: a file name
    (not a folder) in an existing, writable folder, ending in one of ``suffixes``
    (without the dot) when given; and, with ``mark`` (the signature flexjoint writes
    into that kind of file), refuse to replace an existing file whose first and last
    64 KiB do not hold it, unless ``force``.  Returns the path.

    Examples
    --------
    >>> try:
    ...     check_output_file("/no/such/folder/q.png", option="--plot")
    ... except ValueError as e:
    ...     print(e)
    --plot: got '/no/such/folder/q.png', expected a file in an existing folder (/no/such/folder is not one)
    """
    from flexjoint.errors import ParameterError

    text = os.fspath(path) if isinstance(path, (str, os.PathLike)) else path
    if not isinstance(text, str) or not text or "\0" in text:
        raise ParameterError(option, path, "a file name")
    if os.path.isdir(text):
        raise ParameterError(option, text, "a file name (it is a folder)")
    folder = os.path.dirname(os.path.abspath(text))
    if not os.path.isdir(folder):
        raise ParameterError(option, text, f"a file in an existing folder ({folder} is not one)")
    if not os.access(folder, os.W_OK | os.X_OK) or (
        os.path.exists(text) and not os.access(text, os.W_OK)
    ):
        raise ParameterError(option, text, f"a file flexjoint may write ({folder} is read-only)")
    if suffixes is not None:
        ext = os.path.splitext(text)[1].lower().lstrip(".")
        if ext not in suffixes:
            raise ParameterError(
                option, text, "a file name ending in " + ", ".join("." + x for x in suffixes)
            )
    if mark is not None and os.path.lexists(text) and not force:
        try:  # the first and the last 64 KiB (a PDF's metadata is at its end)
            with open(text, "rb") as fh:
                head = fh.read(1 << 16)
                fh.seek(max(0, os.fstat(fh.fileno()).st_size - (1 << 16)))
                head += fh.read(1 << 16)
        except OSError:
            head = b""
        if mark.encode() not in head:
            raise ParameterError(
                option,
                text,
                "a new file or one flexjoint wrote (this file is not: name another, or add "
                "--force to replace it)",
            )
    return text


@contextlib.contextmanager
def _locked(directory: str):
    """Hold an exclusive lock on ``directory`` (flock; no lock file is left behind)."""
    try:
        import fcntl
    except ImportError:  # Windows: no flock; the swap itself stays crash-safe
        yield
        return
    fd = os.open(directory, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock


def _rmtree(path: str) -> None:
    if os.path.isdir(path) and not os.path.islink(path):
        shutil.rmtree(path, ignore_errors=True)
    elif os.path.lexists(path):
        os.unlink(path)


def _same(path: str, ident: list) -> bool:
    try:
        st = os.lstat(path)
    except OSError:
        return False
    return [st.st_dev, st.st_ino] == list(ident)


def _read_journal(out: str) -> dict | None:
    try:
        with open(os.path.join(out, _JOURNAL), encoding="utf-8") as fh:
            j = json.load(fh)
    except (OSError, ValueError):
        return None
    sib = _sibling_pattern(os.path.basename(out))
    ok = (
        isinstance(j, dict)
        and isinstance(j.get("stage"), str)
        and (
            bool(_INNER.match(j["stage"]))
            or (j["stage"].startswith("../") and bool(sib.match(j["stage"][3:])))
        )
        and isinstance(j.get("hold"), str)
        and bool(_INNER.match(j["hold"]))
        and isinstance(j.get("entries"), dict)
        and all(_plain_name(e) for e in j["entries"])
        and all(isinstance(v, list) and len(v) == 2 for v in j["entries"].values())
        and isinstance(j.get("remove"), dict)
        and all(_plain_name(e) for e in j["remove"])
        and all(isinstance(v, list) and len(v) == 2 for v in j["remove"].values())
    )
    if not ok:
        return None
    # a real interrupted swap still has its staging and holding folders
    for key in ("stage", "hold"):
        if not os.path.isdir(os.path.normpath(os.path.join(out, j[key]))):
            return None
    return j


def _roll_forward(out: str, j: dict) -> None:
    """Complete the swap the journal ``j`` of ``out`` describes (idempotent: a run killed
    at any point of it is completed by the next one)."""
    stage = os.path.normpath(os.path.join(out, j["stage"]))
    hold = os.path.join(out, j["hold"])
    os.makedirs(hold, exist_ok=True)
    for name, ident in j["entries"].items():
        src, dst, old = os.path.join(stage, name), os.path.join(out, name), os.path.join(hold, name)
        if _same(dst, ident):  # in place already; src, if any, is the old entry
            if os.path.lexists(src):
                os.rename(src, old)
            continue
        if not _same(src, ident):
            continue  # neither copy is ours any more: leave both alone
        if os.path.lexists(dst):
            if _exchange(src, dst):
                os.rename(src, old)
                continue
            os.rename(dst, old)
        os.rename(src, dst)
    for name, ident in j["remove"].items():  # only the very entry the journal names
        if _same(os.path.join(out, name), ident):
            os.rename(os.path.join(out, name), os.path.join(hold, name))
    os.unlink(os.path.join(out, _JOURNAL))
    _rmtree(hold)
    _rmtree(stage)


def recover(out: str | os.PathLike) -> None:
    """Complete or roll back what an interrupted flexjoint left at ``out``: a swap half
    done is completed (or the previous result put back), temporary copies of dead
    processes are removed.  A copy is removed only once ``out`` holds a complete result,
    and nothing flexjoint did not write is touched.  Call with ``out``'s parent locked."""
    out = os.path.abspath(os.fspath(out))
    parent, name = os.path.split(out)
    sib, legacy = _sibling_pattern(name), _legacy_pattern(name)
    stale: dict[str, list[str]] = {"new": [], "old": [], "tmp": [], "legacy-old": []}
    for n in sorted(os.listdir(parent)):
        m = sib.match(n) or legacy.match(n)
        if m and not _pid_alive(int(m.group(2))):
            kind = m.group(1) if m.re is sib else {"tmp": "tmp", "old": "legacy-old"}[m.group(1)]
            stale[kind].append(os.path.join(parent, n))
    if not os.path.lexists(out):
        # killed between "out -> old" and "new -> out": the new result if it is complete
        # (its marker is written last), else the previous one goes back under the name
        done = [p for p in stale["new"] if read_marker(p) is not None]
        back = done or stale["old"] or stale["legacy-old"]
        if back:
            newest = max(back, key=lambda p: os.lstat(p).st_mtime)
            os.rename(newest, out)
            for v in stale.values():
                if newest in v:
                    v.remove(newest)
    if os.path.isdir(out):
        j = _read_journal(out)
        if j is not None:  # killed while moving entries into place: complete it
            _roll_forward(out, j)
    for p in stale["new"]:
        _rmtree(p)  # a staging folder: never the only copy of a result
    if os.path.isdir(out):
        for p in stale["old"] + stale["tmp"]:
            _rmtree(p)  # out holds a complete result: these are flexjoint's old copies
        # stale["legacy-old"] is left alone: flexjoint 0.1 moved user files there
        if not os.path.lexists(os.path.join(out, _JOURNAL)):
            journal_tmp = temp_name_pattern(_JOURNAL)  # killed while writing the journal
            for n in os.listdir(out):
                m = _INNER.match(n)
                pid = int(m.group(2)) if m else None
                if m is None and (m := journal_tmp.match(n)):
                    pid = int(m.group(1))
                if pid is not None and not _pid_alive(pid):
                    _rmtree(os.path.join(out, n))


def _holds_cwd(path: str) -> bool:
    try:
        cwd = os.getcwd()
    except OSError:
        return False
    return cwd == path or cwd.startswith(path.rstrip(os.sep) + os.sep)


def write_marker(folder: str | os.PathLike, command: str) -> None:
    """Mark ``folder`` (being written, not yet in place) as ``command``'s: its
    :data:`MARKER` lists every entry in it.  :func:`output_dir` marks the folder it
    yields; a command marks a sub-folder that is a result of its own (the scenario
    folders of ``reproduce``) so that a later command may replace it."""
    from flexjoint import __version__

    stage = os.fspath(folder)
    entries = sorted(n for n in os.listdir(stage) if n != MARKER)
    data = {"command": command, "version": __version__, "entries": entries}
    with open(os.path.join(stage, MARKER), "w", encoding="utf-8") as fh:
        fh.write(json.dumps(data, indent=1) + "\n")


def add_marker_entry(folder: str | os.PathLike, name: str, command: str) -> None:
    """Add ``name`` (an entry flexjoint has just written into ``folder``) to the folder's
    marker, atomically and under the folder's lock; the marker is made when missing.
    For commands that add new files to a folder without replacing any (the app's
    numbered saves)."""
    from flexjoint import __version__

    root = os.fspath(folder)
    if not _plain_name(name):
        raise ValueError(f"marker entry: got {name!r}, expected a plain file name")
    with _locked(root):
        old = read_marker(root)
        entries = set(old["entries"]) if old else set()
        entries.add(name)
        data = {"command": command, "version": __version__, "entries": sorted(entries)}
        text = json.dumps(data, indent=1) + "\n"

        def write(tmp: str) -> None:
            with open(tmp, "w", encoding="utf-8") as fh:
                fh.write(text)

        atomic_write(os.path.join(root, MARKER), write)


def _commit_entries(out: str, stage: str, marker: dict | None, add: bool = False) -> None:
    """Move every entry of ``stage`` into the existing folder ``out`` as one set: a
    journal names them first, so a kill at any point is completed by :func:`recover`.
    ``add``: the entries an earlier result listed stay (and stay listed)."""
    tag = f"{os.getpid()}-{secrets.token_hex(4)}"
    if add and marker:
        kept = [e for e in marker["entries"] if os.path.lexists(os.path.join(out, e))]
        with open(os.path.join(stage, MARKER), encoding="utf-8") as fh:
            data = json.load(fh)
        data["entries"] = sorted(set(data["entries"]) | set(kept))
        with open(os.path.join(stage, MARKER), "w", encoding="utf-8") as fh:
            fh.write(json.dumps(data, indent=1) + "\n")
        marker = None  # nothing to remove
    names = os.listdir(stage)
    names.sort(key=lambda n: n == MARKER)  # the marker last
    entries = {}
    for n in names:
        st = os.lstat(os.path.join(stage, n))
        entries[n] = [st.st_dev, st.st_ino]
    previous = set(marker["entries"]) if marker else set()
    remove = {}
    for n in sorted(previous - set(entries)):
        if os.path.lexists(os.path.join(out, n)):
            st = os.lstat(os.path.join(out, n))
            remove[n] = [st.st_dev, st.st_ino]
    hold = f".flexjoint-old-{tag}"
    os.mkdir(os.path.join(out, hold))
    j = {
        "pid": os.getpid(),
        "stage": os.path.relpath(stage, out),
        "hold": hold,
        "entries": entries,
        "remove": remove,
    }
    text = json.dumps(j) + "\n"
    atomic_write(os.path.join(out, _JOURNAL), lambda tmp: open(tmp, "w").write(text))
    _roll_forward(out, j)


def _commit(out: str, stage: str, add: bool = False) -> None:
    state, marker = _state(out)
    if state == "absent":
        try:
            os.rename(stage, out)
            return
        except OSError as e:  # the folder was created meanwhile
            if e.errno not in (errno.EEXIST, errno.ENOTEMPTY):
                raise
        state, marker = _state(out)
    whole = state == "own" and not add and not _holds_cwd(out)
    if whole and os.path.dirname(stage) == os.path.dirname(out):
        if _exchange(stage, out):  # the whole folder at once; stage now holds the old one
            _rmtree(stage)
            return
        old = stage.replace(".flexjoint-new-", ".flexjoint-old-")
        os.rename(out, old)  # killed here: recover() puts the complete new one in place
        os.rename(stage, out)
        _rmtree(old)
        return
    _commit_entries(out, stage, marker, add)


@contextlib.contextmanager
def output_dir(
    out: str | os.PathLike,
    *,
    command: str,
    force: bool = False,
    option: str = "--out",
    add: bool = False,
) -> Iterator[str]:
    """The one way flexjoint writes a folder the user names.

    Yields a new, empty staging folder; once the body has written the result into it
    (and not raised), the result takes the place of ``out`` and ``out`` carries the
    marker :data:`MARKER` naming ``command``, the version and the entries written.

    - ``out`` missing, or a folder flexjoint wrote holding nothing else: the whole
      folder is swapped (``renameat2(RENAME_EXCHANGE)`` on Linux; elsewhere two
      renames that :func:`recover` completes when killed between them).
    - an empty folder, one flexjoint wrote into which the user put other files, or with
      ``force`` a folder flexjoint did not write: only the entries written (and those an
      earlier flexjoint result listed) are replaced, as one set through a journal; every
      other file stays.
    - ``add`` (a command whose results sit side by side, as exports of several
      prefixes): the entries written replace only their namesakes, as one set; the
      other entries of earlier results stay, and the marker lists them all.
    - a file, or a non-empty folder without the marker and without ``force``: refused
      (:class:`~flexjoint.errors.ParameterError` naming ``option``) before anything is
      written.

    The next call on the same ``out`` completes or rolls back an interrupted one
    (:func:`recover`); on an error in the body the staging folder is removed and ``out``
    is left as it was.
    """
    path = check_output_dir(out, force=force, option=option)
    parent = os.path.dirname(path)
    os.makedirs(parent, exist_ok=True)
    tag = f"{os.getpid()}-{secrets.token_hex(4)}"
    with _locked(parent):
        recover(path)
        check_output_dir(out, force=force, option=option)
        state, _ = _state(path)
        inside = os.path.join(path, f".flexjoint-new-{tag}")
        if (state == "absent" or (state == "own" and not add)) and not _holds_cwd(path):
            stage = os.path.join(parent, f".{os.path.basename(path)}.flexjoint-new-{tag}")
            try:
                os.mkdir(stage)
            except PermissionError:  # a parent we may not write: entry by entry inside
                if state == "absent":
                    raise
                stage = inside
                os.mkdir(stage)
        else:
            stage = inside
            os.mkdir(stage)
    try:
        yield stage
        write_marker(stage, command)
    except BaseException:
        _rmtree(stage)
        raise
    with _locked(parent):
        try:
            _commit(path, stage, add)
        except BaseException:
            if os.path.isdir(stage) and not os.path.lexists(os.path.join(path, _JOURNAL)):
                _rmtree(stage)
            raise


# --------------------------------------------------------------------------- TOML out
_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def toml_key(key: str) -> str:
    """A TOML key: bare when it may be, else a quoted string (tomli-w's escaping)."""
    return key if _BARE_KEY.match(key) else toml_value(str(key))


def toml_value(value: Any, number: Callable[[float], str] | None = None) -> str:
    """One TOML value, written by tomli-w for strings, booleans and numbers (so every
    writer of flexjoint escapes alike: quotes, backslashes, control characters), arrays
    and inline tables composed on one line.  ``number`` formats floats instead (e.g.
    six significant digits in an identification fragment)."""
    import tomli_w

    if isinstance(value, dict):
        inner = ", ".join(f"{toml_key(str(k))} = {toml_value(v, number)}" for k, v in value.items())
        return "{ " + inner + " }" if inner else "{}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v, number) for v in value) + "]"
    if number is not None and isinstance(value, float) and not isinstance(value, bool):
        return number(value)
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):  # numpy scalars
        value = value.item()
    if not isinstance(value, (str, bool, int, float)):
        raise ValueError(f"TOML value: got {value!r}, expected a string, number or boolean")
    return tomli_w.dumps({"v": value}).split("=", 1)[1].strip()
