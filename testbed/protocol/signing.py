"""Message authentication for the run's datagrams, modelled on MAVLink 2 signing.

A signed datagram is the unsigned one with a 31-byte trailer appended (layout in
``docs/protocol.md`` section 3.1)::

    offset size type    field
    0      1    uint8   sender role (``Role``)
    1      2    uint16  sender robot index (``NO_ROBOT`` for a process that is not an agent)
    3      4    uint32  run id (endpoints.json ``run_id``; START carries the same)
    7      8    uint64  timestamp, microseconds since the Unix epoch, strictly increasing per sender
    15     16   bytes   tag = HMAC-SHA256(key, every byte before the tag)[:16]

A project datagram also sets bit 0 of its header's flags byte (offset 7), as MAVLink 2 sets an
incompatibility flag, so a receiver that cannot verify rejects it instead of misreading it. A
thesis mocap packet has no header: its trailer is recognised by the length (4 (3N + 2) + 31).

What differs from MAVLink 2, and why: the tag is a real HMAC (MAVLink hashes key || message,
which SHA-256's length extension makes weaker) and 128 bits long (MAVLink's 48 bits are a
radio-bandwidth compromise a UDP datagram does not need); the timestamp is 64-bit microseconds
since 1970 instead of 48-bit 10 µs units since 2015, so no epoch arithmetic is needed; the
stream a timestamp belongs to is the sender's (role, robot index), the run id binds a datagram
to its run, so one from an earlier run with the same key is refused.

Receiver rules (``Verifier.check``), each failure with its own counter kind:
    unsigned   the trailer is missing (or the datagram is too short to hold one)
    signature  the tag does not match (wrong key, or any byte changed)
    replay     another run's id; a timestamp not newer than the last one taken from that
               sender; or, for a sender not heard before, older than ``window_s``
The tag is checked before anything in the trailer is believed, and the replay state is only
updated by a datagram that passed every check.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import secrets
import struct
import time
from collections.abc import Callable
from dataclasses import dataclass

from testbed.protocol.errors import ProtocolError

TRAILER = struct.Struct("<BHIQ16s")
TRAILER_SIZE = TRAILER.size  # 31
TAG_SIZE = 16
FLAG_SIGNED = 0x01  #: bit of the header's flags byte (offset 7) marking a signed project datagram
FLAGS_OFFSET = 7
MIN_KEY_BYTES = 16
KEY_BYTES = 32  #: the size of a generated key
DEFAULT_WINDOW_S = 60.0  #: MAVLink's one minute for a new stream


class UnsignedError(ProtocolError):
    """Signing is required and the datagram carries no signature trailer."""

    kind = "unsigned"


class SignatureError(ProtocolError):
    """The signature trailer's tag does not match the datagram (wrong key or altered bytes)."""

    kind = "signature"


class ReplayError(ProtocolError):
    """A correctly signed datagram that is not new: another run's, or an old timestamp."""

    kind = "replay"


SIGNING_ERROR_KINDS: tuple[str, ...] = ("unsigned", "signature", "replay")


def new_key() -> bytes:
    """A fresh random key (32 bytes) for one run."""
    return secrets.token_bytes(KEY_BYTES)


def parse_key(text: str, source: str) -> bytes:
    """A key written as hexadecimal (64 digits for 32 bytes; at least 32 digits); ValueError
    naming ``source`` otherwise."""
    try:
        key = bytes.fromhex(text.strip())
    except ValueError:
        raise ValueError(f"{source}: the signing key must be hexadecimal digits, got {len(text.strip())} "
                         f"characters that are not") from None
    if len(key) < MIN_KEY_BYTES:
        raise ValueError(f"{source}: the signing key must be at least {MIN_KEY_BYTES} bytes "
                         f"({2 * MIN_KEY_BYTES} hex digits), got {len(key)}")
    return key


def key_from_env(name: str) -> bytes:
    """The key in environment variable ``name``; ValueError naming it when unset or malformed."""
    text = os.environ.get(name)
    if not text:
        raise ValueError(f"signing key: environment variable {name} is not set")
    return parse_key(text, f"environment variable {name}")


def _wall_us() -> int:
    return time.time_ns() // 1000


def tag(key: bytes, signed_part: bytes) -> bytes:
    """The truncated HMAC-SHA256 over every byte of a signed datagram before its tag."""
    return hmac.new(key, signed_part, hashlib.sha256).digest()[:TAG_SIZE]


@dataclass(frozen=True, slots=True)
class Signing:
    """What every endpoint of a signing run shares: the key, the run id, the replay window [s]."""

    key: bytes
    run_id: int
    window_s: float = DEFAULT_WINDOW_S

    def __post_init__(self) -> None:
        if len(self.key) < MIN_KEY_BYTES:
            raise ValueError(f"Signing: key of {len(self.key)} bytes, at least {MIN_KEY_BYTES} expected")
        if not 0 <= int(self.run_id) < 2**32:
            raise ValueError(f"Signing: run_id must be a uint32, got {self.run_id!r}")
        if not self.window_s > 0:
            raise ValueError(f"Signing: window_s must be > 0, got {self.window_s!r}")

    def __repr__(self) -> str:  # never print the key
        return f"Signing(key=<{len(self.key)} bytes>, run_id={self.run_id}, window_s={self.window_s})"


@dataclass(frozen=True, slots=True)
class SignedBy:
    """Who signed a datagram that passed ``Verifier.check``: the authenticated stream."""

    role: int
    robot_index: int
    timestamp_us: int


class Signer:
    """Signs what one sender (one socket) sends: its identity, the run id, a timestamp that
    never repeats or goes back (the wall clock, or the last one + 1 µs when the clock has not
    moved or was set back)."""

    def __init__(self, key: bytes, role: int, robot_index: int, run_id: int,
                 clock_us: Callable[[], int] = _wall_us) -> None:
        if len(key) < MIN_KEY_BYTES:
            raise ValueError(f"Signer: key of {len(key)} bytes, at least {MIN_KEY_BYTES} expected")
        self._key = key
        self._ident = (int(role), int(robot_index), int(run_id) & 0xFFFFFFFF)
        self._clock = clock_us
        self._last_us = 0

    def sign(self, data: bytes, *, project: bool) -> bytes:
        """``data`` with the flag set (project datagrams) and the trailer appended."""
        ts = max(self._clock(), self._last_us + 1)
        self._last_us = ts
        if project:
            buf = bytearray(data)
            buf[FLAGS_OFFSET] |= FLAG_SIGNED
            data = bytes(buf)
        body = data + TRAILER.pack(*self._ident, ts, b"")[:-TAG_SIZE]
        return body + tag(self._key, body)


class Verifier:
    """Checks signed datagrams for one receiver (see the module docstring for the rules).

    window_s: how old the first timestamp of a sender not heard before may be (the senders'
    clocks must agree to within it). clock_us: the receiver's clock, for tests.
    """

    def __init__(self, key: bytes, run_id: int, window_s: float = DEFAULT_WINDOW_S,
                 clock_us: Callable[[], int] = _wall_us) -> None:
        if len(key) < MIN_KEY_BYTES:
            raise ValueError(f"Verifier: key of {len(key)} bytes, at least {MIN_KEY_BYTES} expected")
        self._key = key
        self._run_id = int(run_id) & 0xFFFFFFFF
        self._window_us = int(window_s * 1e6)
        self._clock = clock_us
        self._last: dict[tuple[int, int], int] = {}

    def check(self, data: bytes, *, project: bool) -> tuple[bytes, SignedBy]:
        """The datagram as it was before signing (flag cleared, trailer removed) and its signer;
        raises UnsignedError / SignatureError / ReplayError."""
        if project and (len(data) <= FLAGS_OFFSET or not data[FLAGS_OFFSET] & FLAG_SIGNED):
            raise UnsignedError("datagram is not signed (header flags bit 0 clear)")
        if not project and len(data) % 4 == 0:  # a plain thesis packet: 4 (3N + 2) bytes
            raise UnsignedError("thesis mocap packet without a signature trailer")
        if len(data) < TRAILER_SIZE + (FLAGS_OFFSET + 1 if project else 4):
            raise UnsignedError(f"datagram of {len(data)} bytes is too short to carry a {TRAILER_SIZE}-byte signature")
        body, got = data[:-TAG_SIZE], data[-TAG_SIZE:]
        if not hmac.compare_digest(tag(self._key, body), got):
            raise SignatureError("signature tag does not match")
        role, robot, run_id, ts, _ = TRAILER.unpack_from(data, len(data) - TRAILER_SIZE)
        if run_id != self._run_id:
            raise ReplayError(f"signed for run {run_id}, this run is {self._run_id}")
        stream = (role, robot)
        last = self._last.get(stream)
        if last is None:
            if ts < self._clock() - self._window_us:
                raise ReplayError(f"first timestamp of sender {stream} is more than "
                                  f"{self._window_us / 1e6:g} s old")
        elif ts <= last:
            raise ReplayError(f"timestamp {ts} of sender {stream} is not newer than {last}")
        self._last[stream] = ts
        plain = data[:-TRAILER_SIZE]
        if project:
            buf = bytearray(plain)
            buf[FLAGS_OFFSET] &= ~FLAG_SIGNED & 0xFF
            plain = bytes(buf)
        return plain, SignedBy(role, robot, ts)
