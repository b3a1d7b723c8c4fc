"""Exceptions raised by the SLAM library."""

from __future__ import annotations

__all__ = ["SlamArgumentError"]


class SlamArgumentError(ValueError):
    """A SLAM function got an argument of the wrong shape, sign or kind.

    The message names the function or component, the argument, the bad value and what was
    expected. It subclasses :class:`ValueError`, so callers may catch either.
    """
