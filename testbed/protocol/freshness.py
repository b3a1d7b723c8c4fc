"""The receiver's freshness rules (docs/protocol.md 5.2): each source's sequence numbers, and a
thesis mocap source's frame numbers, must move forward.

Pure bookkeeping, no sockets: the UDP layer, the in-process transport and the agent SDK apply
the same rules through these classes.

Why the rule keeps one step of hindsight: "newer than the last one taken" alone lets a single
datagram with a far-future number (a forgery, where the run does not sign) lock the real sender
out for the rest of the run, every one of its later datagrams being "older". Here the number
before the newest is kept too: a datagram between the two was never taken (nothing between two
consecutive takes was), so taking it accepts no duplicate; it means the newest was not the
sender's own continuation, and the count goes back to the sender's track. One stray datagram
then costs the real sender nothing; a forger must send a consistent run of numbers, which is
what signing is for.
"""

from __future__ import annotations

from collections.abc import Hashable

SEQ_MODULUS = 2**32
#: A forward step of at least this many sequence numbers is refused: no sender of a run reaches
#: it between two datagrams to one receiver (16.7 million; a simulator sends about 100 a tick).
SEQ_WINDOW = 2**24
#: Numbers stepped back from, remembered per source (a forger's own replays; more are forgeries anyway).
MAX_AHEAD = 64


class SequenceRule:
    """Per source: a seq is fresh when it is in (last, last + SEQ_WINDOW) modulo 2**32, or
    between the last two taken (the newest was not the sender's own: the count goes back to the
    sender's track, and that newest number is remembered as taken until the track passes it). A
    HELLO of a session not seen from that source before starts the count afresh (a restarted
    sender, whose seq starts again at 0); a HELLO of a known session is judged like any other
    datagram, so a replayed HELLO reopens nothing.

    ``judge`` says whether a datagram is fresh without changing anything; ``take`` records the
    verdict once the datagram passed the receiver's later rules too, so that a datagram dropped
    for another reason moves no count.
    """

    __slots__ = ("_last", "_prev", "_ahead", "_sessions")

    def __init__(self) -> None:
        self._last: dict[Hashable, int] = {}
        self._prev: dict[Hashable, int | None] = {}
        self._ahead: dict[Hashable, frozenset[int]] = {}  # taken, then stepped back from
        self._sessions: dict[Hashable, set[int]] = {}

    def judge(self, source: Hashable, seq: int, hello_session: int | None = None) -> tuple | None:
        """None when ``seq`` from ``source`` is not fresh, else the verdict for ``take``.
        ``hello_session``: the session of a HELLO, None for any other message."""
        if hello_session is not None and hello_session not in self._sessions.get(source, ()):
            return (source, seq, None, frozenset(), hello_session)
        last = self._last.get(source)
        if last is None:
            return (source, seq, None, frozenset(), hello_session)
        ahead = self._ahead.get(source, frozenset())
        if seq in ahead:
            return None
        if 0 < (seq - last) % SEQ_MODULUS < SEQ_WINDOW:
            # Only what is behind `last` is behind for good: this step may itself be undone.
            still = frozenset(a for a in ahead if 0 < (a - last) % SEQ_MODULUS < SEQ_WINDOW)
            return (source, seq, last, still, hello_session)
        prev = self._prev.get(source)
        if prev is not None and 0 < (seq - prev) % SEQ_MODULUS < (last - prev) % SEQ_MODULUS:
            # back on the sender's track; no second step back in a row
            return (source, seq, None, (ahead | {last}) if len(ahead) < MAX_AHEAD else ahead, hello_session)
        return None

    def take(self, verdict: tuple) -> None:
        source, seq, prev, ahead, session = verdict
        self._last[source] = seq
        self._prev[source] = prev
        self._ahead[source] = ahead
        if session is not None:
            self._sessions.setdefault(source, set()).add(session)


class FrameRule:
    """Per mocap source: a frame is fresh when its number is above the last one taken, or
    between the last two taken (as for seq, with the number stepped back from remembered). A
    source's frame numbers never go back within a run (the bridge keeps its output increasing
    when Motive restarts behind it)."""

    __slots__ = ("_last", "_prev", "_ahead")

    def __init__(self) -> None:
        self._last: dict[Hashable, int] = {}
        self._prev: dict[Hashable, int | None] = {}
        self._ahead: dict[Hashable, frozenset[int]] = {}

    def judge(self, source: Hashable, frame: int) -> tuple | None:
        last = self._last.get(source)
        ahead = self._ahead.get(source, frozenset())
        if frame in ahead:
            return None
        if last is None or frame > last:
            return (source, frame, last, frozenset(a for a in ahead if last is None or a > last))
        prev = self._prev.get(source)
        if prev is not None and prev < frame < last:
            return (source, frame, None, (ahead | {last}) if len(ahead) < MAX_AHEAD else ahead)
        return None

    def take(self, verdict: tuple) -> None:
        source, frame, prev, ahead = verdict
        self._last[source] = frame
        self._prev[source] = prev
        self._ahead[source] = ahead


__all__ = ["FrameRule", "SEQ_WINDOW", "SequenceRule"]
