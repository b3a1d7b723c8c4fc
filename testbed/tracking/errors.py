"""Exceptions raised by the target-tracking library."""

from __future__ import annotations

__all__ = ["TrackingArgumentError"]


class TrackingArgumentError(ValueError):
    """A tracking function got an argument of the wrong shape, sign or kind.

    The message names the function or component, the argument, the bad value and what was
    expected. It subclasses :class:`ValueError`, so callers may catch either.
    """
