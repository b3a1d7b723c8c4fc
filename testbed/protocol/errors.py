"""Protocol errors: one class per way a datagram can be wrong, each with a ``kind`` to count by.

Every decoder failure is a ``ProtocolError`` (a ``ValueError``); a receiver that counts drops per
``err.kind`` needs no ``isinstance`` ladder. The same classes are raised when a sender builds a
message with a bad field, so a message that exists is a message that decodes.
"""

from __future__ import annotations


class ProtocolError(ValueError):
    """A datagram (or message field) that does not follow ``docs/protocol.md``."""

    kind: str = "protocol"


class LengthError(ProtocolError):
    """Datagram length wrong for its type, or inconsistent with its own count field."""

    kind = "length"


class MagicError(ProtocolError):
    """The first four bytes are not the project magic ``b"TBED"``."""

    kind = "magic"


class VersionError(ProtocolError):
    """A project datagram of another protocol version (its own kind: a peer from another build).
    ``version``: the one the sender speaks, so that a run can say which."""

    kind = "version"

    def __init__(self, message: str, version: int | None = None) -> None:
        super().__init__(message)
        self.version = version


class UnknownTypeError(ProtocolError):
    """A message type byte that this version does not define."""

    kind = "type"


class CountError(ProtocolError):
    """A variable-length part whose count exceeds its hard maximum."""

    kind = "count"


class FieldValueError(ProtocolError):
    """A field out of its range: NaN/inf where not allowed, unknown enum code, bad flags, index."""

    kind = "value"


class MocapError(ProtocolError):
    """A malformed thesis mocap packet (wraps ``testbed.mocap.packet.PacketError``)."""

    kind = "mocap"


class RoleError(ProtocolError):
    """A message its sender may not send to this receiver (``testbed.protocol.acceptance``)."""

    kind = "role"


class SeqReplayError(ProtocolError):
    """A seq not newer than the last one from the same address (a replayed or late datagram)."""

    kind = "replay"


#: every kind a receiver may count, in a fixed order (``Endpoint.counters`` has one key each)
ERROR_KINDS: tuple[str, ...] = ("length", "magic", "version", "type", "count", "value", "mocap")
