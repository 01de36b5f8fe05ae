"""``flexjoint app [--port P] [--no-browser] [--out DIR] [--data DIR]``: the DOB designer in
the browser."""

from __future__ import annotations

from typing import Any

from flexjoint._io import FORCE_HELP
from flexjoint._util import add_command

__all__ = ["register", "cmd_app"]


def _port(text: str) -> int:
    import argparse

    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"got {text!r}, expected a port 0..65535") from None
    if not 0 <= v <= 65535:
        raise argparse.ArgumentTypeError(f"got {text!r}, expected a port 0..65535")
    return v


_APP = """interactive DOB designer in the browser (local, 127.0.0.1)

Serve the DOB designer on http://127.0.0.1:PORT/ and open it in the browser: plant, Q
family, tau, Ts and the uncertainty interval; live Bode plots and closed-loop runs; save
the design as JSON, scenario TOML or C.
"""


def register(subparsers: Any) -> None:
    """Add ``flexjoint app`` to the CLI."""
    p = add_command(subparsers, "app", cmd_app, _APP)
    p.add_argument(
        "--port", type=_port, default=5006, help="TCP port (default 5006; 0: a free one)"
    )
    p.add_argument("--no-browser", action="store_true", help="do not open a browser")
    p.add_argument(
        "--out",
        metavar="DIR",
        default="flexjoint-app",
        help="folder of the saved files (default ./flexjoint-app)",
    )
    p.add_argument("--force", action="store_true", help=FORCE_HELP)
    p.add_argument(
        "--data",
        metavar="DIR",
        default=None,
        help="folder of identified models (JSON) the page offers; only its regular files "
        "of at most 1 MiB are read (without it: upload through the page only)",
    )


def cmd_app(args: Any) -> int:
    from flexjoint._io import check_output_dir
    from flexjoint.app.server import serve

    check_output_dir(args.out, force=args.force)  # a folder of the user's: refused now
    return serve(
        args.port,
        open_browser=not args.no_browser,
        out_dir=args.out,
        data_dir=args.data,
        force=args.force,
    )
