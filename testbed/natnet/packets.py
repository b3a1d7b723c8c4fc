"""NatNet packets, byte for byte (docs/protocol.md section 8): no sockets here.

Every NatNet datagram starts with a 4-byte header, ``uint16 message id, uint16 payload bytes``
(little-endian), then the payload. The layouts follow OptiTrack's NatNet SDK documentation for
the bitstream versions in ``SUPPORTED_VERSIONS``; where they differ, each function takes the
version. Only what the testbed streams is encoded (rigid bodies: marker sets, skeletons,
assets, labeled markers, force plates and devices are sent with a count of 0), but the frame
decoder walks every section, so a real Motive frame that carries them decodes too.

A malformed datagram raises ``NatNetError`` (receivers count and drop it).
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

NAT_CONNECT = 0
NAT_SERVERINFO = 1
NAT_REQUEST = 2
NAT_RESPONSE = 3
NAT_REQUEST_MODELDEF = 4
NAT_MODELDEF = 5
NAT_REQUEST_FRAMEOFDATA = 6
NAT_FRAMEOFDATA = 7
NAT_MESSAGESTRING = 8
NAT_DISCONNECT = 9
NAT_KEEPALIVE = 10
NAT_UNRECOGNIZED_REQUEST = 100

SUPPORTED_VERSIONS: tuple[tuple[int, int], ...] = ((3, 0), (3, 1), (4, 0), (4, 1))
DATASET_RIGID_BODY = 1
MAX_NAME_BYTES = 256  # sSender's name field, and the longest name a description may carry here
MAX_PAYLOAD_BYTES = 65535  # the header's size field is a uint16
TRACKING_VALID = 0x01  # rigid body params bit 0
MODELS_CHANGED = 0x02  # frame params bit 1: the tracked models (and their descriptions) changed

_HEADER = struct.Struct("<HH")
_SERVER_INFO = struct.Struct("<256s4B4BQHB4B")
_BODY = struct.Struct("<i3f4ffh")  # id, position, quaternion (qx, qy, qz, qw), mean marker error, params
_SUFFIX_3 = struct.Struct("<iidQQQ")  # timecode, subframe, timestamp, mid-exposure, received, transmit
_PRECISION = struct.Struct("<II")  # 4.0 and later: precision timestamp seconds, fraction
_I32 = struct.Struct("<i")
_I16 = struct.Struct("<h")
_F32X3 = struct.Struct("<3f")


class NatNetError(ValueError):
    """A datagram that is not a well-formed NatNet packet of the expected kind and version."""


def parse_version(text: str) -> tuple[int, int]:
    """'3.1' -> (3, 1); raises NatNetError for anything else or an unsupported version."""
    parts = text.strip().split(".")
    try:
        version = (int(parts[0]), int(parts[1]) if len(parts) > 1 else 0)
    except (ValueError, IndexError):
        raise NatNetError(f"NatNet version: expected 'major.minor', got {text!r}") from None
    if version not in SUPPORTED_VERSIONS:
        raise NatNetError(f"NatNet version: {text!r} is not one of the supported "
                          f"{', '.join(f'{a}.{b}' for a, b in SUPPORTED_VERSIONS)}")
    return version


def _sized(version: tuple[int, int]) -> bool:
    """4.1 and later put each section's size in bytes after its count."""
    return version >= (4, 1)


# ---------------------------------------------------------------------------- header

def pack(message_id: int, payload: bytes = b"") -> bytes:
    """One datagram: header and payload."""
    if len(payload) > MAX_PAYLOAD_BYTES:
        raise ValueError(f"NatNet pack: payload of {len(payload)} bytes exceeds {MAX_PAYLOAD_BYTES}")
    return _HEADER.pack(message_id, len(payload)) + payload


def unpack(data: bytes) -> tuple[int, bytes]:
    """(message id, payload). Bytes after the declared size are ignored: OptiTrack's own sample
    client sends a NUL past the size of its empty requests."""
    if len(data) < _HEADER.size:
        raise NatNetError(f"NatNet header: datagram of {len(data)} bytes is shorter than the 4-byte header")
    message_id, size = _HEADER.unpack_from(data)
    if len(data) < _HEADER.size + size:
        raise NatNetError(f"NatNet header: declares {size} payload bytes, the datagram has {len(data) - 4}")
    return message_id, bytes(data[4:4 + size])


# ---------------------------------------------------------------------------- commands

def encode_connect(version: tuple[int, int] = (3, 1), name: str = "testbed") -> bytes:
    """NAT_CONNECT: sSender (name char[256], app version uint8[4], NatNet version uint8[4])."""
    return pack(NAT_CONNECT, _name256(name) + bytes([0, 0, 0, 0]) + bytes([version[0], version[1], 0, 0]))


def encode_request(command: str) -> bytes:
    """NAT_REQUEST: a NUL-terminated ASCII command such as 'Bitstream,3.1'."""
    return pack(NAT_REQUEST, command.encode("ascii") + b"\0")


def decode_command(payload: bytes) -> str:
    """The command of a NAT_REQUEST payload (up to its first NUL)."""
    text = payload.split(b"\0", 1)[0]
    try:
        return text.decode("ascii")
    except UnicodeDecodeError:
        raise NatNetError("NatNet request: command is not ASCII") from None


def encode_response_code(code: int) -> bytes:
    """NAT_RESPONSE with a 4-byte result: 0 done, -1 refused or not supported."""
    return pack(NAT_RESPONSE, _I32.pack(code))


def encode_response_text(text: str) -> bytes:
    """NAT_RESPONSE with a string, without a NUL: Motive's answer to 'Bitstream' is read that way
    by OptiTrack's sample client (it converts the digits after the last '.', NUL included)."""
    return pack(NAT_RESPONSE, text.encode("ascii"))


def decode_response(payload: bytes) -> int | str:
    """A NAT_RESPONSE payload: its int32 result when it is 4 bytes, else its text."""
    if len(payload) == 4:
        return _I32.unpack(payload)[0]
    return payload.split(b"\0", 1)[0].decode("ascii", errors="replace")


# ---------------------------------------------------------------------------- server info

@dataclass(frozen=True)
class ServerInfo:
    """NAT_SERVERINFO: application name and version, the NatNet version the server streams,
    its high-resolution clock (ticks per second, the unit of the frame's uint64 stamps), data
    port and multicast group (None when unicast only)."""

    app_name: str
    app_version: tuple[int, int, int, int]
    natnet_version: tuple[int, int]
    clock_hz: int
    data_port: int
    multicast_group: str | None


def encode_server_info(info: ServerInfo) -> bytes:
    group = [int(x) for x in (info.multicast_group or "0.0.0.0").split(".")]
    return pack(NAT_SERVERINFO, _SERVER_INFO.pack(
        _name256(info.app_name), *info.app_version, info.natnet_version[0], info.natnet_version[1], 0, 0,
        info.clock_hz, info.data_port, 1 if info.multicast_group else 0, *group))


def decode_server_info(payload: bytes) -> ServerInfo:
    if len(payload) < _SERVER_INFO.size:
        raise NatNetError(f"NatNet server info: {len(payload)} bytes, expected {_SERVER_INFO.size}")
    f = _SERVER_INFO.unpack_from(payload)
    name = f[0].split(b"\0", 1)[0].decode("utf-8", errors="replace")
    group = ".".join(str(b) for b in f[12:16])
    return ServerInfo(name, tuple(f[1:5]), (f[5], f[6]), f[9], f[10], group if f[11] else None)


# ---------------------------------------------------------------------------- model definitions

@dataclass(frozen=True)
class RigidBodyDef:
    """A rigid body's description: streaming id and name (parent -1, no offset, no markers)."""

    id: int
    name: str


def encode_model_def(bodies: list[RigidBodyDef], version: tuple[int, int]) -> bytes:
    """NAT_MODELDEF: int32 dataset count, then per rigid body: int32 type 1, [4.1+: int32 size of
    what follows], name NUL-terminated, int32 id, int32 parent id, float32[3] offset, int32
    marker count (0 here, so no marker positions, labels or, 4.0+, names follow)."""
    out = [_I32.pack(len(bodies))]
    for b in bodies:
        name = b.name.encode("utf-8")
        if b"\0" in name or len(name) >= MAX_NAME_BYTES:
            raise ValueError(f"NatNet model def: rigid body name {b.name!r} must be under {MAX_NAME_BYTES} bytes, no NUL")
        body = name + b"\0" + struct.pack("<ii3fi", b.id, -1, 0.0, 0.0, 0.0, 0)
        out.append(_I32.pack(DATASET_RIGID_BODY))
        if _sized(version):
            out.append(_I32.pack(len(body)))
        out.append(body)
    return pack(NAT_MODELDEF, b"".join(out))


def decode_model_def(payload: bytes, version: tuple[int, int]) -> list[RigidBodyDef]:
    """The rigid bodies of a NAT_MODELDEF; other dataset types are skipped when the version
    gives their size (4.1+), otherwise refused (their layouts are not walked here)."""
    r = _Reader(payload, "model def")
    out = []
    for _ in range(r.count()):
        kind = r.i32()
        size = r.i32() if _sized(version) else None
        start = r.pos
        if kind != DATASET_RIGID_BODY:
            if size is None:
                raise NatNetError(f"NatNet model def: dataset type {kind} without a size (version {version})")
            r.skip(size)
            continue
        name = r.string()
        body_id, _parent = r.i32(), r.i32()
        r.skip(12)
        markers = r.count()
        r.skip(16 * markers)
        if version >= (4, 0):
            for _ in range(markers):
                r.string()
        if size is not None and r.pos - start != size:
            raise NatNetError(f"NatNet model def: rigid body {name!r} is {r.pos - start} bytes, its size says {size}")
        out.append(RigidBodyDef(body_id, name))
    return out


# ---------------------------------------------------------------------------- frames

@dataclass(frozen=True)
class RigidBodyPose:
    """One rigid body in a frame: position (metres or the server's units), orientation
    quaternion (qx, qy, qz, qw), mean marker error (m), tracking valid."""

    id: int
    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]
    mean_error_m: float
    valid: bool


@dataclass(frozen=True)
class Frame:
    """NAT_FRAMEOFDATA, the parts the testbed uses: frame number, rigid bodies, timestamp (s),
    the uint64 stamps (server clock ticks: mid-exposure, data received, transmit) and params."""

    frame: int
    bodies: tuple[RigidBodyPose, ...]
    timestamp_s: float
    stamps: tuple[int, int, int] = (0, 0, 0)
    params: int = 0


def encode_frame(frame: Frame, version: tuple[int, int]) -> bytes:
    """NAT_FRAMEOFDATA (docs/protocol.md 8.5 has the table). The section counts other than the
    rigid bodies' are 0; 4.1+ follows each count with the section's size in bytes."""
    sized = _sized(version)

    def section(count: int, body: bytes = b"") -> bytes:
        return _I32.pack(count) + (_I32.pack(len(body)) if sized else b"") + body

    bodies = b"".join(_BODY.pack(b.id, *b.position, *b.quaternion, b.mean_error_m, TRACKING_VALID if b.valid else 0)
                      for b in frame.bodies)
    parts = [_I32.pack(frame.frame), section(0), section(0), section(len(frame.bodies), bodies), section(0)]
    if version >= (4, 1):
        parts.append(section(0))  # assets
    parts += [section(0), section(0), section(0)]  # labeled markers, force plates, devices
    parts.append(_SUFFIX_3.pack(0, 0, frame.timestamp_s, *frame.stamps))
    if version >= (4, 0):
        parts.append(_PRECISION.pack(0, 0))  # precision timestamp: not available (0, as the SDK reads it)
    parts.append(_I16.pack(frame.params))
    parts.append(_I32.pack(0))  # end-of-data tag
    return pack(NAT_FRAMEOFDATA, b"".join(parts))


def decode_frame(payload: bytes, version: tuple[int, int]) -> Frame:
    """Decode a NAT_FRAMEOFDATA payload of the given version, every section walked and checked
    against the payload's length (and, 4.1+, each section's declared size)."""
    if version not in SUPPORTED_VERSIONS:
        raise NatNetError(f"NatNet frame: version {version} is not supported")
    r = _Reader(payload, "frame")
    number = r.i32()

    def sized_section(walk) -> None:
        n = r.count()
        size = r.i32() if _sized(version) else None
        start = r.pos
        walk(n)
        if size is not None and r.pos - start != size:
            raise NatNetError(f"NatNet frame: a section is {r.pos - start} bytes, its size says {size}")

    def marker_sets(n):
        for _ in range(n):
            r.string()
            r.skip(12 * r.count())

    bodies: list[RigidBodyPose] = []

    def rigid_bodies(n, into=bodies):
        for _ in range(n):
            f = r.unpack(_BODY)
            into.append(RigidBodyPose(f[0], f[1:4], f[4:8], f[8], bool(f[9] & TRACKING_VALID)))

    def skeletons(n):
        for _ in range(n):
            r.i32()
            rigid_bodies(r.count(), into=[])

    def assets(n):
        for _ in range(n):
            r.i32()
            r.skip(_BODY.size * r.count())
            r.skip(26 * r.count())  # asset markers: id, position, size, params, residual

    def channels(n):
        for _ in range(n):
            r.i32()
            for _ in range(r.count()):
                r.skip(4 * r.count())

    sized_section(marker_sets)
    sized_section(lambda n: r.skip(12 * n))  # legacy unlabeled markers
    sized_section(rigid_bodies)
    sized_section(skeletons)
    if version >= (4, 1):
        sized_section(assets)
    sized_section(lambda n: r.skip(26 * n))  # labeled markers: id, position, size, params, residual
    sized_section(channels)  # force plates
    sized_section(channels)  # devices
    _tc, _sub, timestamp, *stamps = r.unpack(_SUFFIX_3)
    if version >= (4, 0):
        r.skip(_PRECISION.size)
    params = r.unpack(_I16)[0]
    # The end-of-data tag is not required: some servers end the payload at the params.
    if not math.isfinite(timestamp):
        raise NatNetError(f"NatNet frame: timestamp {timestamp!r} is not finite")
    return Frame(number, tuple(bodies), timestamp, tuple(stamps), params)


# ---------------------------------------------------------------------------- helpers

def _name256(name: str) -> bytes:
    raw = name.encode("utf-8")[: MAX_NAME_BYTES - 1]
    return raw + b"\0" * (MAX_NAME_BYTES - len(raw))


class _Reader:
    """Bounds-checked reads from a payload; every overrun is a NatNetError naming the packet."""

    MAX_COUNT = 100_000  # a count beyond this cannot fit a datagram: refuse it before looping

    def __init__(self, data: bytes, what: str):
        self.data, self.pos, self.what = memoryview(data), 0, what

    def need(self, n: int) -> None:
        if n < 0 or self.pos + n > len(self.data):
            raise NatNetError(f"NatNet {self.what}: needs {n} bytes at offset {self.pos}, "
                              f"the payload has {len(self.data)}")

    def unpack(self, s: struct.Struct) -> tuple:
        self.need(s.size)
        out = s.unpack_from(self.data, self.pos)
        self.pos += s.size
        return out

    def i32(self) -> int:
        return self.unpack(_I32)[0]

    def count(self) -> int:
        n = self.i32()
        if not 0 <= n <= self.MAX_COUNT:
            raise NatNetError(f"NatNet {self.what}: count {n} at offset {self.pos - 4} is out of range")
        return n

    def skip(self, n: int) -> None:
        self.need(n)
        self.pos += n

    def string(self) -> str:
        end = bytes(self.data[self.pos:self.pos + MAX_NAME_BYTES]).find(b"\0")
        if end < 0:
            raise NatNetError(f"NatNet {self.what}: no NUL-terminated name at offset {self.pos}")
        raw = bytes(self.data[self.pos:self.pos + end])
        self.pos += end + 1
        return raw.decode("utf-8", errors="replace")
