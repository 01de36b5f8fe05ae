"""Ctrl-C and SIGTERM during a sweep: stop at once, but never between a record file and
the bookkeeping that puts it in the table.

While :func:`signals` is active (in the main thread), SIGINT and SIGTERM raise
:class:`Interrupted` (a :class:`KeyboardInterrupt`) where the driver is, as Ctrl-C
normally does, except inside a :func:`critical` section: there the signal is remembered
and raised when the section ends.  The driver makes critical what must not be cut in
two: persisting a record together with its table row, stopping the worker processes,
writing the table.  A signal that arrives while the first one is being handled (a second
Ctrl-C during the clean-up) is not raised again.

A handler is only installed over the default one (``default_int_handler`` for SIGINT,
``SIG_DFL`` for SIGTERM): a program that handles these signals itself, or a shell that
ignores SIGINT in background jobs, keeps its choice.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["Interrupted", "signals", "critical"]


class Interrupted(KeyboardInterrupt):
    """A sweep stopped by a signal; ``signum`` is the signal (SIGINT or SIGTERM)."""

    def __init__(self, signum: int):
        self.signum = int(signum)
        super().__init__(signal.Signals(signum).name)


class _State:
    active = False  # a handler of ours is installed
    depth = 0  # nesting of critical sections
    pending: int | None = None  # a signal received inside a critical section
    raised = False  # Interrupted was raised once already


_S = _State()


def _handler(signum, frame) -> None:
    if _S.raised:
        return
    if _S.depth:
        if _S.pending is None:
            _S.pending = signum
        return
    _S.raised = True
    raise Interrupted(signum)


@contextmanager
def signals() -> Iterator[None]:
    """Route SIGINT and SIGTERM through :func:`critical` sections while active."""
    if threading.current_thread() is not threading.main_thread() or _S.active:
        yield  # (signal handlers can only be set from the main thread)
        return
    saved = {}
    for sig, default in (
        (signal.SIGINT, signal.default_int_handler),
        (signal.SIGTERM, signal.SIG_DFL),
    ):
        if signal.getsignal(sig) == default:
            saved[sig] = signal.signal(sig, _handler)
    _S.active, _S.depth, _S.pending, _S.raised = True, 0, None, False
    try:
        yield
    finally:
        for sig, old in saved.items():
            signal.signal(sig, old)
        _S.active = False


@contextmanager
def critical() -> Iterator[None]:
    """A section that a signal does not interrupt: it is raised at the end instead."""
    _S.depth += 1
    try:
        yield
    finally:
        _S.depth -= 1
    if _S.depth == 0 and _S.pending is not None and not _S.raised and _S.active:
        _S.raised = True
        raise Interrupted(_S.pending)
