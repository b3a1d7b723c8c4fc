"""Ctrl-C and SIGTERM end a run cleanly, with its outputs written."""

from __future__ import annotations

import signal
from contextlib import contextmanager


@contextmanager
def interrupts_as_keyboard_interrupt():
    """Within the block, SIGINT and SIGTERM raise KeyboardInterrupt.

    SIGINT is installed explicitly: a process started in the background by a non-interactive
    shell (`cmd &`) inherits SIGINT as *ignored*, and Python then never raises
    KeyboardInterrupt, so a run started that way could not be interrupted.
    """
    def handler(signum, frame):
        raise KeyboardInterrupt
    try:
        old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    except ValueError:  # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
