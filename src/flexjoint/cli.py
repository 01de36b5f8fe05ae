"""The ``flexjoint`` command line.

Sub-commands register themselves from their layers (``design``, ``run``, ``reproduce``,
``list``, ``sweep``, ``bench``).  Nothing ends in a traceback: bad input is one line on
stderr and exit status 2 (:data:`USER_ERRORS`), a run that fails for another reason (out
of memory, a crashed worker process, a flexjoint bug) one line and status 1
(:data:`RUN_FAILURES`); ``docs/conventions.md`` has the rule.
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import sys

from flexjoint._util import OneLineParser
from flexjoint.errors import FlexjointError

__all__ = [
    "main",
    "build_parser",
    "error_line",
    "failure_line",
    "user_path",
    "positive_int",
    "USER_ERRORS",
    "RUN_FAILURES",
]

#: What ends in one line and status 2: bad input.  Besides flexjoint's own errors, a
#: ValueError or TypeError is a value of the wrong kind, an OverflowError a number too
#: large, a RecursionError data nested too deep, an OSError a path that cannot be used.
USER_ERRORS = (FlexjointError, ValueError, OSError, TypeError, OverflowError, RecursionError)
#: What ends in one line and status 1: a run that failed although its input was
#: accepted (MemoryError, a worker process that died: BrokenProcessPool, any other error).
RUN_FAILURES = (Exception,)

# (module, function) pairs; each function(subparsers) adds its sub-commands.
_COMMANDS = (
    ("flexjoint.design.cli", "register"),
    ("flexjoint.scenarios.cli", "register"),
    ("flexjoint.sweep.cli", "register"),
    ("flexjoint.bench", "register"),
    ("flexjoint.app.cli", "register"),
    ("flexjoint.export.cli", "register"),
    ("flexjoint.identify.cli", "register"),
)


def error_line(prog: str, exc: BaseException) -> str:
    """One line ``"<prog>: error: <message>\\n"`` describing ``exc``.

    An :class:`OSError` with a file name reads ``<filename>: <strerror>``; anything else
    the first line of ``str(exc)`` (or the exception's type name if that is empty).
    """
    if isinstance(exc, OSError) and exc.filename is not None and exc.strerror:
        msg = f"{user_path(exc.filename)}: {exc.strerror}"
    else:
        try:
            text = str(exc).strip()
        except Exception:  # an exception whose message itself fails
            text = ""
        msg = text.splitlines()[0] if text else type(exc).__name__
    return f"{prog}: error: {msg}\n"


# the temporary names flexjoint writes under before a rename (flexjoint._io.atomic_write:
# ".NAME.PID.HEX.tmp"; flexjoint.report.rundir.atomic_dir: ".NAME.tmp-PID-HEX")
_TEMP_NAMES = (
    re.compile(r"^\.(.+)\.\d+\.[0-9a-f]+\.tmp$"),
    re.compile(r"^\.(.+)\.tmp-\d+-[0-9a-f]+$"),
)


def user_path(path) -> str:
    """``path`` as the user named it: a temporary name flexjoint writes under before the
    final rename replaced by the final name (``out/.run.tmp-12-ab/x`` -> ``out/run/x``)."""
    text = os.fsdecode(path) if isinstance(path, (bytes, os.PathLike)) else str(path)
    parts = text.split(os.sep)
    for i, part in enumerate(parts):
        for pat in _TEMP_NAMES:
            m = pat.match(part)
            if m:
                parts[i] = m.group(1)
                break
    return os.sep.join(parts)


def failure_line(prog: str, exc: BaseException) -> str:
    """One line for a run that failed although its input was accepted (status 1)."""
    if isinstance(exc, MemoryError):
        what = "out of memory"
    elif type(exc).__name__ == "BrokenProcessPool":
        what = "a worker process died (killed, out of memory, or crashed)"
    else:
        what = "internal error, please report it"
    detail = error_line(prog, exc)[len(f"{prog}: error: ") : -1]
    name = type(exc).__name__
    detail = name if detail == name else f"{name}: {detail}"
    return f"{prog}: error: {what} ({detail})\n"


def positive_int(text: str) -> int:
    """argparse ``type=`` for an integer >= 1 (a one-line error naming the option)."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"got {text!r}, expected an integer >= 1") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"got {text!r}, expected an integer >= 1")
    return v


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="flexjoint", description=__doc__.splitlines()[0])
    from flexjoint import __version__

    parser.add_argument("--version", action="version", version=f"flexjoint {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    for mod_name, fn in _COMMANDS:
        try:
            mod = importlib.import_module(mod_name)
        except ModuleNotFoundError as e:
            if e.name and e.name.startswith(mod_name):
                continue  # that layer is not part of this build
            raise
        register = getattr(mod, fn, None)
        if register is not None:
            register(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.func(args) or 0)
    except USER_ERRORS as e:
        sys.stderr.write(error_line(f"flexjoint {args.command}", e))
        return 2
    except RUN_FAILURES as e:
        sys.stderr.write(failure_line(f"flexjoint {args.command}", e))
        return 1
    except KeyboardInterrupt:
        sys.stderr.write(f"flexjoint {args.command}: interrupted\n")
        return 130


if __name__ == "__main__":
    sys.exit(main())
