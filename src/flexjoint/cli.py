"""The ``flexjoint`` command line.

Sub-commands register themselves from their layers (``design``, ``run``, ``reproduce``,
``list``, ``sweep``, ``bench``).  Every user error ends with one line on stderr and exit
status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from flexjoint.errors import FlexjointError

__all__ = ["main", "build_parser", "error_line", "positive_int", "USER_ERRORS"]

# What ends in one line and status 2 instead of a traceback.
USER_ERRORS = (FlexjointError, ValueError, OSError)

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
        msg = f"{exc.filename}: {exc.strerror}"
    else:
        text = str(exc).strip()
        msg = text.splitlines()[0] if text else type(exc).__name__
    return f"{prog}: error: {msg}\n"


def positive_int(text: str) -> int:
    """argparse ``type=`` for an integer >= 1 (a one-line error naming the option)."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"got {text!r}, expected an integer >= 1") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"got {text!r}, expected an integer >= 1")
    return v


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="flexjoint", description=__doc__.splitlines()[0])
    from flexjoint import __version__

    parser.add_argument("--version", action="version", version=f"flexjoint {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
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
    except KeyboardInterrupt:
        sys.stderr.write(f"flexjoint {args.command}: interrupted\n")
        return 130


if __name__ == "__main__":
    sys.exit(main())
