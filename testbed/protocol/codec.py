"""The one codec of the testbed's UDP protocol (``docs/protocol.md`` is the byte-level spec).

Every project-defined datagram is a fixed 12-byte header followed by a type-specific payload, all
little-endian, laid out with precompiled ``struct.Struct`` objects::

    offset size type   field
    0      4    bytes  magic = b"TBED"
    4      2    uint16 version = PROTOCOL_VERSION
    6      1    uint8  message type (MsgType)
    7      1    uint8  reserved, 0
    8      4    uint32 seq: the sending socket's datagram counter, modulo 2**32

Messages are frozen dataclasses with units in their field names; building one validates every
field (so a message that exists encodes, and a decoded message passed the same checks), and
``decode`` checks the header, the exact length, counts against their maxima, then the fields.
Every failure is a ``ProtocolError`` with a ``kind`` (see ``errors.py``).

The thesis mocap packet (SPEC §4: no header, 3N + 2 float32) is part of the protocol too:
``encode_mocap`` / ``decode_mocap`` wrap ``testbed.mocap.packet``, mapping ``PacketError`` to
``MocapError`` (kind ``"mocap"``). ``decode_datagram`` tells the two apart by the magic.
"""

from __future__ import annotations

import math
import operator
import struct
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum
from typing import ClassVar, NamedTuple

import numpy as np

from testbed.control.base import Command, Pose
from testbed.mocap import packet as _mocap
from testbed.mocap.packet import MocapPacket
from testbed.protocol.errors import (
    CountError,
    FieldValueError,
    LengthError,
    MagicError,
    MocapError,
    ProtocolError,
    UnknownTypeError,
    VersionError,
)

MAGIC = b"TBED"
PROTOCOL_VERSION = 2  #: every change of a datagram's layout bumps it (docs/protocol.md, "Versions")
MAX_ROBOTS = 256  #: robot indices are 0 … MAX_ROBOTS − 1; TRUTH carries at most this many poses
MAX_GYRO_SAMPLES = 64  #: gyro samples in one SENSOR datagram
MAX_MAP_CELLS = 65507 - 38  #: cells of one COVERAGE_MAP: the largest IPv4 UDP payload less the fixed part
NO_ROBOT = 0xFFFF  #: robot index of a process that is not a robot's (HELLO, TICK_DONE)
MAX_BEACONS = 32  #: beacons in one BEACONS or SLAM_ESTIMATE (a SLAM_ESTIMATE of 32 is 18 523 bytes)
MAX_PLAN_STEPS = 256  #: planned turn rates in one SLAM_ESTIMATE

_HDR = "4sHBBI"
HEADER = struct.Struct("<" + _HDR)
HEADER_SIZE = HEADER.size  # 12
_U64 = 2**64
_U32 = 2**32
_F32_MAX = float(np.finfo(np.float32).max)

# Flag bits shared by COMMAND, STATE and TELEMETRY.
FLAG_HALTED = 0x01
FLAG_CALIBRATING = 0x02
# Flag bits of MEASUREMENT.
FLAG_HAS_RANGE = 0x01
FLAG_HAS_BEARING = 0x02
# Flag bits of SLAM_ESTIMATE.
FLAG_HAS_OBJECTIVE = 0x01


class MsgType(IntEnum):
    """The message type byte (header offset 6)."""

    SENSOR = 1
    MEASUREMENT = 2
    COMMAND = 3
    STATE = 4
    TELEMETRY = 5
    TRUTH = 6
    GOAL = 7
    COVERAGE_MAP = 8
    TRACK = 9
    BEACONS = 10
    SLAM_ESTIMATE = 11
    VALUES = 12
    FAULT = 13
    HELLO = 16
    START = 17
    TICK_DONE = 18
    SHUTDOWN = 19


class Role(IntEnum):
    """Which process a HELLO / TICK_DONE comes from."""

    SIM = 0
    MOCAP = 1
    AGENT = 2
    RECORDER = 3
    FUSION = 4


class HaltReason(IntEnum):
    """Why an agent holds its robot still (COMMAND, TELEMETRY)."""

    NONE = 0
    MOCAP_STALE = 1  # no usable mocap for halt_after_s (thesis: 500 ms)
    CALIBRATING = 2  # standing still for the gyro zero at start
    CONTROLLER = 3  # the controller asked to stop (goal reached, nothing to do)
    SHUTDOWN = 4  # the run is ending
    ERROR = 5  # the agent hit an internal error
    MOCAP_LOST = 6  # a run of rejected mocap poses: lock lost until consistent poses relock it
    USER_CODE = 7  # the robot's controller or estimator plug-in failed: stopped for the rest of the run (FAULT)


class ValueKind(IntEnum):
    """What one item of a VALUES datagram is."""

    SCALAR = 1
    POINTS = 2
    LINE_STRIP = 3
    GRID = 4


class FaultPart(IntEnum):
    """Which part of an agent failed (FAULT)."""

    CONTROLLER = 0
    ESTIMATOR = 1
    AGENT = 2  # the agent program itself


class ShutdownReason(IntEnum):
    """Why a run ends (SHUTDOWN)."""

    END_OF_RUN = 0
    INTERRUPTED = 1  # Ctrl-C / SIGTERM
    ERROR = 2  # a process failed
    TIMEOUT = 3  # a bounded wait (handshake) ran out


class ClockMode(IntEnum):
    """START's clock mode."""

    LOCKSTEP = 0
    REALTIME = 1


class Header(NamedTuple):
    """The decoded common header (the magic is implied)."""

    version: int
    msg_type: int
    reserved: int
    seq: int


# --------------------------------------------------------------------------- field checks


def _bad(cls: type, name: str, value: object, expected: str) -> FieldValueError:
    return FieldValueError(f"{cls.__name__}.{name}: expected {expected}, got {value!r}")


def _float(obj: object, name: str, *, nonneg: bool = False, positive: bool = False) -> float:
    v = getattr(obj, name)
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise _bad(type(obj), name, v, "a number") from None
    if not math.isfinite(f) or (nonneg and f < 0.0) or (positive and f <= 0.0):
        what = "a finite number" + (" >= 0" if nonneg else "") + (" > 0" if positive else "")
        raise _bad(type(obj), name, v, what)
    object.__setattr__(obj, name, f)
    return f


def _int(obj: object, name: str, lo: int, hi: int) -> int:
    """Whole number in [lo, hi)."""
    v = getattr(obj, name)
    if isinstance(v, bool):
        raise _bad(type(obj), name, v, f"an integer in [{lo}, {hi})")
    try:
        i = operator.index(v)
    except TypeError:
        raise _bad(type(obj), name, v, f"an integer in [{lo}, {hi})") from None
    if not lo <= i < hi:
        raise _bad(type(obj), name, v, f"an integer in [{lo}, {hi})")
    object.__setattr__(obj, name, i)
    return i


def _robot(obj: object, name: str) -> int:
    return _int(obj, name, 0, MAX_ROBOTS)


def _enum(obj: object, name: str, enum: type[IntEnum]) -> IntEnum:
    v = getattr(obj, name)
    try:
        e = enum(v)
    except ValueError:
        raise _bad(type(obj), name, v, f"one of {[m.value for m in enum]} ({enum.__name__})") from None
    object.__setattr__(obj, name, e)
    return e


def _bool(obj: object, name: str) -> None:
    object.__setattr__(obj, name, bool(getattr(obj, name)))


def _floats(obj: object, name: str, n: int | None, max_n: int | None = None) -> tuple[float, ...]:
    v = getattr(obj, name)
    if type(v) is tuple and all(type(x) is float for x in v):
        t = v
    else:
        try:
            t = tuple(float(x) for x in np.asarray(v, dtype=float).ravel())
        except (TypeError, ValueError):
            raise _bad(type(obj), name, v, "a sequence of numbers") from None
    if n is not None and len(t) != n:
        raise _bad(type(obj), name, v, f"{n} numbers")
    if max_n is not None and len(t) > max_n:
        raise CountError(f"{type(obj).__name__}.{name}: {len(t)} values, at most {max_n} allowed")
    if not all(math.isfinite(x) for x in t):
        raise _bad(type(obj), name, v, "finite numbers")
    object.__setattr__(obj, name, t)
    return t


def _covariance(obj: object, name: str = "covariance") -> None:
    c = _floats(obj, name, 6)
    if c[0] < 0.0 or c[3] < 0.0 or c[5] < 0.0:
        raise _bad(type(obj), name, c, "non-negative variances (entries 0, 3, 5)")


def covariance_upper(matrix: np.ndarray | Sequence[Sequence[float]]) -> tuple[float, ...]:
    """The 6 unique entries of a symmetric 3×3 covariance, as sent:
    (xx [m²], xy [m²], x·yaw [m·rad], yy [m²], y·yaw [m·rad], yaw·yaw [rad²])."""
    p = np.asarray(matrix, dtype=float)
    if p.shape != (3, 3):
        raise ValueError(f"covariance_upper: expected a 3x3 matrix, got shape {p.shape}")
    return (p[0, 0], p[0, 1], p[0, 2], p[1, 1], p[1, 2], p[2, 2])


def covariance_matrix(upper: Sequence[float]) -> np.ndarray:
    """The symmetric 3×3 matrix from the 6 entries ``covariance_upper`` makes."""
    xx, xy, xt, yy, yt, tt = upper
    return np.array([[xx, xy, xt], [xy, yy, yt], [xt, yt, tt]], dtype=float)


# --------------------------------------------------------------------------- messages


class Message:
    """Base of the project messages: ``TYPE`` is the header's type byte."""

    __slots__ = ()
    TYPE: ClassVar[MsgType]
    _S: ClassVar[struct.Struct]  # header + fixed part

    def encode(self, seq: int = 0) -> bytes:
        """The datagram bytes; ``seq`` is the header's uint32 datagram counter."""
        return self._S.pack(MAGIC, PROTOCOL_VERSION, self.TYPE, 0, seq, *self._fixed()) + self._tail()

    def _fixed(self) -> tuple:
        raise NotImplementedError

    def _tail(self) -> bytes:
        return b""

    def robot_indices(self) -> tuple[int, ...]:
        """Robot indices this message names (checked against ``n_robots`` by ``decode``)."""
        return ()


@dataclass(frozen=True, slots=True)
class SensorMsg(Message):
    """SENSOR, simulator → agent once per control tick: the robot's odometry for the tick.

    robot_index: 0 … MAX_ROBOTS − 1. tick: the control tick this SENSOR opens (uint64). time_s:
    sim time of that tick (s, finite, >= 0). left_counts, right_counts: cumulative encoder counts
    (int64). gyro_radps: z-gyro samples since the previous SENSOR, oldest first, evenly spaced
    at the physics rate (rad/s, CCW +, finite, float32 on the wire; 0 … MAX_GYRO_SAMPLES).
    """

    TYPE: ClassVar[MsgType] = MsgType.SENSOR
    _S: ClassVar[struct.Struct] = struct.Struct("<" + _HDR + "HQdqqH")

    robot_index: int
    tick: int
    time_s: float
    left_counts: int
    right_counts: int
    gyro_radps: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        _robot(self, "robot_index")
        _int(self, "tick", 0, _U64)
        _float(self, "time_s", nonneg=True)
        _int(self, "left_counts", -(2**63), 2**63)
        _int(self, "right_counts", -(2**63), 2**63)
        g = _floats(self, "gyro_radps", None, MAX_GYRO_SAMPLES)
        if any(abs(x) > _F32_MAX for x in g):
            raise _bad(type(self), "gyro_radps", g, f"values within float32 range (|x| <= {_F32_MAX:.4g})")
        # float32 on the wire: round here so that decode(encode(m)) == m.
        if g:
            # (struct's float32 is numpy's: the same C cast; a tenth of the cost for ten samples)
            object.__setattr__(self, "gyro_radps", struct.unpack(f"<{len(g)}f", struct.pack(f"<{len(g)}f", *g)))

    def _fixed(self) -> tuple:
        return (self.robot_index, self.tick, self.time_s, self.left_counts, self.right_counts, len(self.gyro_radps))

    def _tail(self) -> bytes:
        return struct.pack(f"<{len(self.gyro_radps)}f", *self.gyro_radps)

    def robot_indices(self) -> tuple[int, ...]:
        return (self.robot_index,)


@dataclass(frozen=True, slots=True)
class MeasurementMsg(Message):
    """MEASUREMENT, simulator → sensor robot's agent / fusion centre: a range/bearing of a target.

    sensor_index, target_index: robot indices. tick, time_s: when it was taken.
    range_m: distance to the target (m, finite, >= 0) or None when not measured.
    bearing_rad: target bearing in the sensor's body frame (rad, finite) or None.
    Both None: the sensor did not detect the target this tick.
    """

    TYPE: ClassVar[MsgType] = MsgType.MEASUREMENT
    _S: ClassVar[struct.Struct] = struct.Struct("<" + _HDR + "HHQdBdd")

    sensor_index: int
    target_index: int
    tick: int
    time_s: float
    range_m: float | None = None
    bearing_rad: float | None = None

    def __post_init__(self) -> None:
        _robot(self, "sensor_index")
        _robot(self, "target_index")
        _int(self, "tick", 0, _U64)
        _float(self, "time_s", nonneg=True)
        if self.range_m is not None:
            _float(self, "range_m", nonneg=True)
        if self.bearing_rad is not None:
            _float(self, "bearing_rad")

    def _fixed(self) -> tuple:
        flags = (FLAG_HAS_RANGE if self.range_m is not None else 0) | (
            FLAG_HAS_BEARING if self.bearing_rad is not None else 0)
        return (self.sensor_index, self.target_index, self.tick, self.time_s, flags,
                math.nan if self.range_m is None else self.range_m,
                math.nan if self.bearing_rad is None else self.bearing_rad)

    def robot_indices(self) -> tuple[int, ...]:
        return (self.sensor_index, self.target_index)


@dataclass(frozen=True, slots=True)
class CommandMsg(Message):
    """COMMAND, agent → simulator: the unicycle command answering SENSOR of ``tick``.

    v_mps (m/s), omega_radps (rad/s, CCW +): finite. halt_reason: HaltReason.NONE for a normal
    command; anything else means "hold the robot still" and then v_mps = omega_radps = 0.
    """

    TYPE: ClassVar[MsgType] = MsgType.COMMAND
    _S: ClassVar[struct.Struct] = struct.Struct("<" + _HDR + "HQddBB")

    robot_index: int
    tick: int
    v_mps: float
    omega_radps: float
    halt_reason: HaltReason = HaltReason.NONE

    def __post_init__(self) -> None:
        _robot(self, "robot_index")
        _int(self, "tick", 0, _U64)
        _float(self, "v_mps")
        _float(self, "omega_radps")
        r = _enum(self, "halt_reason", HaltReason)
        if r != HaltReason.NONE and (self.v_mps != 0.0 or self.omega_radps != 0.0):
            raise _bad(type(self), "v_mps, omega_radps", (self.v_mps, self.omega_radps),
                       f"0, 0 with halt_reason {r.name}")

    @property
    def halted(self) -> bool:
        return self.halt_reason != HaltReason.NONE

    @property
    def command(self) -> Command:
        return Command(self.v_mps, self.omega_radps)

    def _fixed(self) -> tuple:
        return (self.robot_index, self.tick, self.v_mps, self.omega_radps,
                FLAG_HALTED if self.halted else 0, self.halt_reason)

    def robot_indices(self) -> tuple[int, ...]:
        return (self.robot_index,)


@dataclass(frozen=True, slots=True)
class StateMsg(Message):
    """STATE, agent ↔ agent: a robot's current estimate for its peers.

    time_s: sim time of the estimate. x_m, y_m, yaw_rad: arena frame. covariance: the 6 unique
    entries (see ``covariance_upper``), finite, variances >= 0. calibrating, halted: its status.
    """

    TYPE: ClassVar[MsgType] = MsgType.STATE
    _S: ClassVar[struct.Struct] = struct.Struct("<" + _HDR + "HBdddd6d")

    robot_index: int
    time_s: float
    x_m: float
    y_m: float
    yaw_rad: float
    covariance: tuple[float, ...]
    calibrating: bool = False
    halted: bool = False

    def __post_init__(self) -> None:
        _robot(self, "robot_index")
        _float(self, "time_s", nonneg=True)
        for name in ("x_m", "y_m", "yaw_rad"):
            _float(self, name)
        _covariance(self)
        _bool(self, "calibrating")
        _bool(self, "halted")

    @property
    def pose(self) -> Pose:
        return Pose(self.x_m, self.y_m, self.yaw_rad)

    def _fixed(self) -> tuple:
        flags = (FLAG_HALTED if self.halted else 0) | (FLAG_CALIBRATING if self.calibrating else 0)
        return (self.robot_index, flags, self.time_s, self.x_m, self.y_m, self.yaw_rad, *self.covariance)

    def robot_indices(self) -> tuple[int, ...]:
        return (self.robot_index,)


@dataclass(frozen=True, slots=True)
class TelemetryMsg(Message):
    """TELEMETRY, agent → recorder once per control tick.

    Estimate x_m, y_m, yaw_rad + covariance (as STATE); mocap_x_m, mocap_y_m, mocap_yaw_rad: the
    last mocap pose the agent accepted (arena frame), all NaN when none yet (all three finite or
    all three NaN); v_mps, omega_radps: the command sent this tick; counters since start (uint32):
    mocap_received, yaw_rejections, deadline_misses, halts, gate_rejections (poses rejected by the
    innovation gate), relocks (re-initialisations after a lost lock), mocap_unusable (packets whose
    own entry was untracked or dropped by the thesis receiver rule); halt_reason: NONE unless
    halted now.
    """

    TYPE: ClassVar[MsgType] = MsgType.TELEMETRY
    _S: ClassVar[struct.Struct] = struct.Struct("<" + _HDR + "HBBQdddd6ddddddIIIIIII")

    robot_index: int
    tick: int
    time_s: float
    x_m: float
    y_m: float
    yaw_rad: float
    covariance: tuple[float, ...]
    mocap_x_m: float
    mocap_y_m: float
    mocap_yaw_rad: float
    v_mps: float
    omega_radps: float
    mocap_received: int = 0
    yaw_rejections: int = 0
    deadline_misses: int = 0
    halts: int = 0
    gate_rejections: int = 0
    relocks: int = 0
    mocap_unusable: int = 0
    halt_reason: HaltReason = HaltReason.NONE
    calibrating: bool = False

    def __post_init__(self) -> None:
        _robot(self, "robot_index")
        _int(self, "tick", 0, _U64)
        _float(self, "time_s", nonneg=True)
        for name in ("x_m", "y_m", "yaw_rad", "v_mps", "omega_radps"):
            _float(self, name)
        _covariance(self)
        if not all(_is_nan(getattr(self, n)) for n in ("mocap_x_m", "mocap_y_m", "mocap_yaw_rad")):
            for name in ("mocap_x_m", "mocap_y_m", "mocap_yaw_rad"):
                _float(self, name)
        else:
            for name in ("mocap_x_m", "mocap_y_m", "mocap_yaw_rad"):
                object.__setattr__(self, name, math.nan)
        for name in ("mocap_received", "yaw_rejections", "deadline_misses", "halts", "gate_rejections", "relocks",
                     "mocap_unusable"):
            _int(self, name, 0, _U32)
        _enum(self, "halt_reason", HaltReason)
        _bool(self, "calibrating")

    def __eq__(self, other: object) -> bool:  # NaN mocap fields compare equal
        if type(other) is not TelemetryMsg:
            return NotImplemented
        return _nan_equal(self._fixed(), other._fixed())

    @property
    def halted(self) -> bool:
        return self.halt_reason != HaltReason.NONE

    @property
    def has_mocap(self) -> bool:
        return not math.isnan(self.mocap_x_m)

    def _fixed(self) -> tuple:
        flags = (FLAG_HALTED if self.halted else 0) | (FLAG_CALIBRATING if self.calibrating else 0)
        return (self.robot_index, flags, self.halt_reason, self.tick, self.time_s,
                self.x_m, self.y_m, self.yaw_rad, *self.covariance,
                self.mocap_x_m, self.mocap_y_m, self.mocap_yaw_rad, self.v_mps, self.omega_radps,
                self.mocap_received, self.yaw_rejections, self.deadline_misses, self.halts,
                self.gate_rejections, self.relocks, self.mocap_unusable)

    def robot_indices(self) -> tuple[int, ...]:
        return (self.robot_index,)


def _is_nan(v: object) -> bool:
    try:
        return math.isnan(v)  # type: ignore[arg-type]
    except TypeError:
        return False


def _nan_equal(a: tuple, b: tuple) -> bool:
    return len(a) == len(b) and all(x == y or (x != x and y != y) for x, y in zip(a, b))


@dataclass(frozen=True, slots=True)
class TruthMsg(Message):
    """TRUTH, simulator → mocap once per control tick: every robot's true pose (arena frame).

    poses: robot index order, 0 … MAX_ROBOTS of them, each finite (x_m, y_m, yaw_rad).
    Accepts any (N, 3) array-like; stored as a tuple of ``Pose``.
    """

    TYPE: ClassVar[MsgType] = MsgType.TRUTH
    _S: ClassVar[struct.Struct] = struct.Struct("<" + _HDR + "QdH")

    tick: int
    time_s: float
    poses: tuple[Pose, ...]

    def __post_init__(self) -> None:
        _int(self, "tick", 0, _U64)
        _float(self, "time_s", nonneg=True)
        p = self.poses
        if not (isinstance(p, tuple) and all(type(q) is Pose for q in p)):
            try:
                arr = np.asarray([(q.x_m, q.y_m, q.yaw_rad) if isinstance(q, Pose) else q for q in p], dtype=float)
            except (TypeError, ValueError):
                raise _bad(type(self), "poses", p, "a sequence of Pose or (x_m, y_m, yaw_rad)") from None
            if arr.size == 0:
                arr = arr.reshape(0, 3)
            if arr.ndim != 2 or arr.shape[1] != 3:
                raise _bad(type(self), "poses", p, "shape (N, 3)")
            p = tuple(Pose(float(a), float(b), float(c)) for a, b, c in arr)
            object.__setattr__(self, "poses", p)
        if len(p) > MAX_ROBOTS:
            raise CountError(f"TruthMsg.poses: {len(p)} poses, at most {MAX_ROBOTS} allowed")
        for q in p:
            if not (math.isfinite(q.x_m) and math.isfinite(q.y_m) and math.isfinite(q.yaw_rad)):
                raise _bad(type(self), "poses", q, "finite poses")

    def as_array(self) -> np.ndarray:
        """(N, 3) [x_m, y_m, yaw_rad]."""
        return np.array([(q.x_m, q.y_m, q.yaw_rad) for q in self.poses], dtype=float).reshape(-1, 3)

    def _fixed(self) -> tuple:
        return (self.tick, self.time_s, len(self.poses))

    def _tail(self) -> bytes:
        flat = [v for q in self.poses for v in (q.x_m, q.y_m, q.yaw_rad)]
        return struct.pack(f"<{len(flat)}d", *flat)


@dataclass(frozen=True, slots=True)
class GoalMsg(Message):
    """GOAL, fusion centre → sensor robot's agent: drive to (goal_x_m, goal_y_m), arena frame."""

    TYPE: ClassVar[MsgType] = MsgType.GOAL
    _S: ClassVar[struct.Struct] = struct.Struct("<" + _HDR + "Hddd")

    robot_index: int
    time_s: float
    goal_x_m: float
    goal_y_m: float

    def __post_init__(self) -> None:
        _robot(self, "robot_index")
        _float(self, "time_s", nonneg=True)
        _float(self, "goal_x_m")
        _float(self, "goal_y_m")

    def _fixed(self) -> tuple:
        return (self.robot_index, self.time_s, self.goal_x_m, self.goal_y_m)

    def robot_indices(self) -> tuple[int, ...]:
        return (self.robot_index,)


@dataclass(frozen=True, slots=True)
class CoverageMapMsg(Message):
    """COVERAGE_MAP, agent → recorder every few seconds: the robot's own cumulative coverage map.

    rows, cols: grid size (rows along y, row 0 at y = 0; rows * cols <= MAX_MAP_CELLS). tick,
    time_s: when it was taken. full_scale: the coverage value that level 255 stands for (C*,
    finite, > 0, float32 on the wire). cells: rows * cols uint8 levels, row-major.
    """

    TYPE: ClassVar[MsgType] = MsgType.COVERAGE_MAP
    _S: ClassVar[struct.Struct] = struct.Struct("<" + _HDR + "HHHQdf")

    robot_index: int
    rows: int
    cols: int
    tick: int
    time_s: float
    full_scale: float
    cells: bytes

    def __post_init__(self) -> None:
        _robot(self, "robot_index")
        _int(self, "rows", 1, 2**16)
        _int(self, "cols", 1, 2**16)
        _int(self, "tick", 0, _U64)
        _float(self, "time_s", nonneg=True)
        _float(self, "full_scale", positive=True)
        if self.full_scale > _F32_MAX:
            raise _bad(type(self), "full_scale", self.full_scale, "a value within float32 range")
        f32 = float(np.float32(self.full_scale))
        if f32 <= 0.0:  # checked after the cast: what is sent must decode
            raise _bad(type(self), "full_scale", self.full_scale, "a value > 0 in float32")
        object.__setattr__(self, "full_scale", f32)
        if self.rows * self.cols > MAX_MAP_CELLS:
            raise CountError(f"CoverageMapMsg: {self.rows} x {self.cols} cells, at most {MAX_MAP_CELLS}")
        if not isinstance(self.cells, (bytes, bytearray, memoryview)) or len(self.cells) != self.rows * self.cols:
            raise _bad(type(self), "cells", type(self.cells).__name__, f"{self.rows * self.cols} bytes")
        object.__setattr__(self, "cells", bytes(self.cells))

    @classmethod
    def from_levels(cls, robot_index: int, tick: int, time_s: float, full_scale: float,
                    levels: np.ndarray) -> "CoverageMapMsg":
        """From a (rows, cols) uint8 array of levels."""
        a = np.ascontiguousarray(levels, dtype=np.uint8)
        return cls(robot_index, a.shape[0], a.shape[1], tick, time_s, full_scale, a.tobytes())

    def levels(self) -> np.ndarray:
        """The cells as a (rows, cols) uint8 array."""
        return np.frombuffer(self.cells, dtype=np.uint8).reshape(self.rows, self.cols)

    def _fixed(self) -> tuple:
        return (self.robot_index, self.rows, self.cols, self.tick, self.time_s, self.full_scale)

    def _tail(self) -> bytes:
        return self.cells

    def robot_indices(self) -> tuple[int, ...]:
        return (self.robot_index,)


_UPPER4 = [(i, j) for i in range(4) for j in range(i, 4)]


@dataclass(frozen=True, slots=True)
class TrackMsg(Message):
    """TRACK, fusion centre → recorder once per tracking period: the target estimate.

    target_index: the tracked robot. observations: measurements fused this period (uint16).
    tick, time_s: the measurement time t_k. x_m, y_m, vx_mps, vy_mps: x̂(k|k), arena frame.
    covariance: its 4 × 4 covariance as the 10 upper-triangle entries row by row (xx, xy, xvx,
    xvy, yy, yvx, yvy, vxvx, vxvy, vyvy; variances >= 0). objective_m2: the plan's predicted
    tr(P_pp(k+1|k+1)) (>= 0).
    """

    TYPE: ClassVar[MsgType] = MsgType.TRACK
    _S: ClassVar[struct.Struct] = struct.Struct("<" + _HDR + "HHQddddd10dd")

    target_index: int
    observations: int
    tick: int
    time_s: float
    x_m: float
    y_m: float
    vx_mps: float
    vy_mps: float
    covariance: tuple[float, ...]
    objective_m2: float

    def __post_init__(self) -> None:
        _robot(self, "target_index")
        _int(self, "observations", 0, 2**16)
        _int(self, "tick", 0, _U64)
        _float(self, "time_s", nonneg=True)
        for name in ("x_m", "y_m", "vx_mps", "vy_mps"):
            _float(self, name)
        c = _floats(self, "covariance", 10)
        if min(c[0], c[4], c[7], c[9]) < 0.0:
            raise _bad(type(self), "covariance", c, "non-negative variances (entries 0, 4, 7, 9)")
        _float(self, "objective_m2", nonneg=True)

    @staticmethod
    def upper(P) -> tuple[float, ...]:
        """The 10 entries sent for a symmetric 4 × 4 matrix."""
        P = np.asarray(P, dtype=float)
        return tuple(float(P[i, j]) for i, j in _UPPER4)

    def matrix(self) -> np.ndarray:
        """The symmetric 4 × 4 covariance."""
        P = np.zeros((4, 4))
        for (i, j), v in zip(_UPPER4, self.covariance):
            P[i, j] = P[j, i] = v
        return P

    def _fixed(self) -> tuple:
        return (self.target_index, self.observations, self.tick, self.time_s, self.x_m, self.y_m, self.vx_mps,
                self.vy_mps, *self.covariance, self.objective_m2)

    def robot_indices(self) -> tuple[int, ...]:
        return (self.target_index,)


_BEACON_ITEM = struct.Struct("<Hdd")


@dataclass(frozen=True, slots=True)
class BeaconsMsg(Message):
    """BEACONS, simulator → the SLAM robot's agent once per SLAM period: the beacons it observed.

    robot_index: the observing robot. tick, time_s: when they were taken (from the true pose at
    the start of that tick). observations: 0 … MAX_BEACONS ``(beacon_index, range_m,
    bearing_rad)``, one per beacon observed, distinct indices (uint16: the beacon's position in
    the scenario's ``slam.beacons``); range_m: measured range (m, finite; the Gaussian noise is
    not clipped, so a beacon near the robot may read < 0); bearing_rad: relative to the robot's
    heading (rad, finite, float64). A beacon outside the sensor's range or field of view is not
    listed.
    """

    TYPE: ClassVar[MsgType] = MsgType.BEACONS
    _S: ClassVar[struct.Struct] = struct.Struct("<" + _HDR + "HQdH")

    robot_index: int
    tick: int
    time_s: float
    observations: tuple[tuple[int, float, float], ...] = ()

    def __post_init__(self) -> None:
        _robot(self, "robot_index")
        _int(self, "tick", 0, _U64)
        _float(self, "time_s", nonneg=True)
        obs = self.observations
        try:
            items = [tuple(o) for o in obs]
        except TypeError:
            raise _bad(type(self), "observations", obs, "a sequence of (beacon_index, range_m, bearing_rad)") from None
        if len(items) > MAX_BEACONS:
            raise CountError(f"BeaconsMsg.observations: {len(items)} beacons, at most {MAX_BEACONS} allowed")
        out = []
        for k, o in enumerate(items):
            if len(o) != 3:
                raise _bad(type(self), f"observations[{k}]", o, "(beacon_index, range_m, bearing_rad)")
            b, r, th = o
            if isinstance(b, bool):
                raise _bad(type(self), f"observations[{k}].beacon_index", b, "an integer in [0, 65536)")
            try:
                b = operator.index(b)
                r, th = float(r), float(th)
            except (TypeError, ValueError):
                raise _bad(type(self), f"observations[{k}]", o, "(integer, number, number)") from None
            if not 0 <= b < 2**16:
                raise _bad(type(self), f"observations[{k}].beacon_index", b, "an integer in [0, 65536)")
            if not (math.isfinite(r) and math.isfinite(th)):
                raise _bad(type(self), f"observations[{k}]", o, "a finite range_m and bearing_rad")
            out.append((b, r, th))
        ids = [o[0] for o in out]
        if len(set(ids)) != len(ids):
            raise _bad(type(self), "observations", ids, "distinct beacon indices")
        object.__setattr__(self, "observations", tuple(out))

    def _fixed(self) -> tuple:
        return (self.robot_index, self.tick, self.time_s, len(self.observations))

    def _tail(self) -> bytes:
        return b"".join(_BEACON_ITEM.pack(*o) for o in self.observations)

    def robot_indices(self) -> tuple[int, ...]:
        return (self.robot_index,)


def _upper_size(n: int) -> int:
    return n * (n + 1) // 2


@dataclass(frozen=True, slots=True)
class SlamEstimateMsg(Message):
    """SLAM_ESTIMATE, the SLAM robot's agent → recorder once per SLAM period: the EKF-SLAM
    estimate after the period's update, and the plan made from it.

    robot_index, tick, time_s: the BEACONS it answers. step: the mission step (0: the first
    update, before the robot moves; uint32). beacon_ids: the m mapped beacons in state order
    (0 … MAX_BEACONS, distinct). mean: the 3 + 2m states ``[x_m, y_m, yaw_rad, x_1, y_1, …]``
    (arena frame). covariance: the upper triangle of the joint (3 + 2m)² covariance, row by row,
    finite, variances >= 0. planned_turn_rates_radps: the planned sequence γ (0 … MAX_PLAN_STEPS;
    the first is applied now; empty when the mission is over). objective: the plan's predicted
    tr(P_N)/M (>= 0), or None for a planner that predicts nothing (the circle). plan_time_s:
    the planner's wall time for this decision (s, >= 0). dead_reckoning: the pose ``(x_m, y_m,
    yaw_rad)`` from the same odometry without any beacon (for comparison).
    """

    TYPE: ClassVar[MsgType] = MsgType.SLAM_ESTIMATE
    _S: ClassVar[struct.Struct] = struct.Struct("<" + _HDR + "HQdIHHBdd3d")

    robot_index: int
    tick: int
    time_s: float
    step: int
    beacon_ids: tuple[int, ...]
    mean: tuple[float, ...]
    covariance: tuple[float, ...]
    planned_turn_rates_radps: tuple[float, ...] = ()
    objective: float | None = None
    plan_time_s: float = 0.0
    dead_reckoning: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        _robot(self, "robot_index")
        _int(self, "tick", 0, _U64)
        _float(self, "time_s", nonneg=True)
        _int(self, "step", 0, _U32)
        try:
            if any(isinstance(b, bool) for b in self.beacon_ids):
                raise TypeError
            ids = tuple(operator.index(b) for b in self.beacon_ids)
        except TypeError:
            raise _bad(type(self), "beacon_ids", self.beacon_ids, "a sequence of integers") from None
        if len(ids) > MAX_BEACONS:
            raise CountError(f"SlamEstimateMsg.beacon_ids: {len(ids)} beacons, at most {MAX_BEACONS} allowed")
        if len(set(ids)) != len(ids) or any(not 0 <= b < 2**16 for b in ids):
            raise _bad(type(self), "beacon_ids", ids, "distinct integers in [0, 65536)")
        object.__setattr__(self, "beacon_ids", ids)
        n = 3 + 2 * len(ids)
        _floats(self, "mean", n)
        c = _floats(self, "covariance", _upper_size(n))
        diag = [c[i * n - i * (i - 1) // 2] for i in range(n)]
        if min(diag) < 0.0:
            raise _bad(type(self), "covariance", c, "non-negative variances on the diagonal")
        _floats(self, "planned_turn_rates_radps", None, MAX_PLAN_STEPS)
        if self.objective is not None:
            _float(self, "objective", nonneg=True)
        _float(self, "plan_time_s", nonneg=True)
        _floats(self, "dead_reckoning", 3)

    @property
    def n_states(self) -> int:
        return 3 + 2 * len(self.beacon_ids)

    @staticmethod
    def upper(P) -> tuple[float, ...]:
        """The upper-triangle entries sent for a symmetric n × n matrix, row by row."""
        P = np.asarray(P, dtype=float)
        return tuple(P[np.triu_indices(P.shape[0])].tolist())

    def matrix(self) -> np.ndarray:
        """The symmetric (3 + 2m)² covariance."""
        n = self.n_states
        P = np.zeros((n, n))
        P[np.triu_indices(n)] = self.covariance
        return P + np.triu(P, 1).T

    def _fixed(self) -> tuple:
        flags = FLAG_HAS_OBJECTIVE if self.objective is not None else 0
        return (self.robot_index, self.tick, self.time_s, self.step, len(self.beacon_ids),
                len(self.planned_turn_rates_radps), flags, 0.0 if self.objective is None else self.objective,
                self.plan_time_s, *self.dead_reckoning)

    def _tail(self) -> bytes:
        m, n, k = len(self.beacon_ids), self.n_states, len(self.planned_turn_rates_radps)
        return struct.pack(f"<{m}H{n}d{_upper_size(n)}d{k}d", *self.beacon_ids, *self.mean, *self.covariance,
                           *self.planned_turn_rates_radps)

    def robot_indices(self) -> tuple[int, ...]:
        return (self.robot_index,)


MAX_VALUES_BYTES = 60000  #: payload of one VALUES after the header, leaving room for a signing trailer
MAX_VALUE_NAME = 32
MAX_VALUE_POINTS = 3700  #: points in one POINTS / LINE_STRIP item (16 bytes each)
MAX_VALUE_CELLS = 14900  #: cells in one GRID item (float32 each)
MAX_FAULT_TEXT = 1024    #: bytes of a FAULT's UTF-8 text
_VALUE_NAME_CHARS = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_")
_ITEM_HEAD = struct.Struct("<BB")
_GRID_HEAD = struct.Struct("<HHdddd")
_U16 = struct.Struct("<H")
_F64 = struct.Struct("<d")


def _value_name(cls: type, k: int, name: object) -> str:
    if (not isinstance(name, str) or not 1 <= len(name) <= MAX_VALUE_NAME or not name[0].isalpha()
            or not set(name) <= _VALUE_NAME_CHARS):
        raise _bad(cls, f"items[{k}].name", name, f"1-{MAX_VALUE_NAME} ASCII letters, digits or '_', a letter first")
    return name


def _value_item(cls: type, k: int, item: object) -> tuple:
    """One VALUES item, checked: (SCALAR, name, value), (POINTS | LINE_STRIP, name, ((x, y), ...)),
    (GRID, name, (rows, cols, (x_min, x_max, y_min, y_max), (v, ...)))."""
    try:
        kind, name, payload = item
        kind = ValueKind(kind)
    except (TypeError, ValueError):
        raise _bad(cls, f"items[{k}]", item, "(kind, name, payload) with a ValueKind") from None
    name = _value_name(cls, k, name)
    where = f"items[{k}] ({name})"
    try:
        if kind == ValueKind.SCALAR:
            v = float(payload)
            if not math.isfinite(v):
                raise ValueError
            return (kind, name, v)
        if kind in (ValueKind.POINTS, ValueKind.LINE_STRIP):
            pts = tuple((float(x), float(y)) for x, y in payload)
            if len(pts) > MAX_VALUE_POINTS:
                raise CountError(f"{cls.__name__}.{where}: {len(pts)} points, at most {MAX_VALUE_POINTS}")
            if not all(math.isfinite(x) and math.isfinite(y) for x, y in pts):
                raise ValueError
            return (kind, name, pts)
        rows, cols, extent, values = payload
        rows, cols = operator.index(rows), operator.index(cols)
        extent = tuple(float(v) for v in extent)
        values = tuple(float(v) for v in values)
        if not (rows >= 1 and cols >= 1 and len(extent) == 4):
            raise ValueError
        if rows * cols > MAX_VALUE_CELLS:
            raise CountError(f"{cls.__name__}.{where}: {rows} x {cols} cells, at most {MAX_VALUE_CELLS}")
        if (len(values) != rows * cols or not all(math.isfinite(v) for v in extent)
                or not (extent[0] < extent[1] and extent[2] < extent[3])):
            raise ValueError
        f32 = struct.unpack(f"<{len(values)}f", struct.pack(f"<{len(values)}f", *values))  # what the wire carries
        if not all(math.isfinite(v) for v in f32):
            raise ValueError
        return (kind, name, (rows, cols, extent, f32))
    except CountError:
        raise
    except (TypeError, ValueError, OverflowError, struct.error):
        raise _bad(cls, where, payload, f"a finite {kind.name.lower()} payload") from None


def _item_bytes(item: tuple) -> bytes:
    kind, name, payload = item
    head = _ITEM_HEAD.pack(kind, len(name)) + name.encode("ascii")
    if kind == ValueKind.SCALAR:
        return head + _F64.pack(payload)
    if kind in (ValueKind.POINTS, ValueKind.LINE_STRIP):
        return head + _U16.pack(len(payload)) + struct.pack(f"<{2 * len(payload)}d", *(c for p in payload for c in p))
    rows, cols, extent, values = payload
    return head + _GRID_HEAD.pack(rows, cols, *extent) + struct.pack(f"<{len(values)}f", *values)


@dataclass(frozen=True, slots=True)
class ValuesMsg(Message):
    """VALUES, agent → recorder: what the robot's controller recorded at one tick (plug-in API
    ``Outputs``): named scalars, points, line strips and grids. A tick's items that do not fit
    one datagram come in several VALUES of the same tick. items: see ``_value_item``."""

    TYPE: ClassVar[MsgType] = MsgType.VALUES
    _S: ClassVar[struct.Struct] = struct.Struct("<" + _HDR + "HIdH")

    robot_index: int
    tick: int
    time_s: float
    items: tuple = ()

    def __post_init__(self) -> None:
        _robot(self, "robot_index")
        _int(self, "tick", 0, 2**32)
        _float(self, "time_s", nonneg=True)
        try:
            items = tuple(self.items)
        except TypeError:
            raise _bad(type(self), "items", self.items, "a sequence of (kind, name, payload)") from None
        items = tuple(_value_item(type(self), k, it) for k, it in enumerate(items))
        size = self._S.size - HEADER_SIZE + sum(len(_item_bytes(it)) for it in items)
        if size > MAX_VALUES_BYTES:
            raise CountError(f"ValuesMsg: {size} bytes of payload, at most {MAX_VALUES_BYTES}")
        object.__setattr__(self, "items", items)

    def _fixed(self) -> tuple:
        return (self.robot_index, self.tick, self.time_s, len(self.items))

    def _tail(self) -> bytes:
        return b"".join(_item_bytes(it) for it in self.items)

    def robot_indices(self) -> tuple[int, ...]:
        return (self.robot_index,)


def _decode_values(data: bytes) -> ValuesMsg:
    s = ValuesMsg._S
    if len(data) < s.size:
        raise LengthError(f"ValuesMsg: {len(data)} bytes, at least {s.size}")
    if len(data) - HEADER_SIZE > MAX_VALUES_BYTES:
        raise LengthError(f"ValuesMsg: {len(data) - HEADER_SIZE} bytes of payload, at most {MAX_VALUES_BYTES}")
    robot, tick, time_s, n = s.unpack_from(data)[5:]
    pos, items = s.size, []

    def need(k: int) -> None:
        if pos + k > len(data):
            raise LengthError(f"ValuesMsg: item {len(items)} runs past the end ({len(data)} bytes)")

    for _ in range(n):
        need(_ITEM_HEAD.size)
        kind, m = _ITEM_HEAD.unpack_from(data, pos)
        pos += _ITEM_HEAD.size
        need(m)
        try:
            name = data[pos:pos + m].decode("ascii")
        except UnicodeDecodeError:
            raise FieldValueError(f"ValuesMsg: item {len(items)} name is not ASCII") from None
        pos += m
        if kind == ValueKind.SCALAR:
            need(8)
            payload = _F64.unpack_from(data, pos)[0]
            pos += 8
        elif kind in (ValueKind.POINTS, ValueKind.LINE_STRIP):
            need(2)
            count = _U16.unpack_from(data, pos)[0]
            pos += 2
            if count > MAX_VALUE_POINTS:
                raise CountError(f"ValuesMsg: {count} points, at most {MAX_VALUE_POINTS}")
            need(16 * count)
            flat = struct.unpack_from(f"<{2 * count}d", data, pos)
            pos += 16 * count
            payload = tuple(zip(flat[0::2], flat[1::2]))
        elif kind == ValueKind.GRID:
            need(_GRID_HEAD.size)
            rows, cols, *extent = _GRID_HEAD.unpack_from(data, pos)
            pos += _GRID_HEAD.size
            if rows * cols > MAX_VALUE_CELLS:
                raise CountError(f"ValuesMsg: {rows} x {cols} cells, at most {MAX_VALUE_CELLS}")
            need(4 * rows * cols)
            payload = (rows, cols, tuple(extent), struct.unpack_from(f"<{rows * cols}f", data, pos))
            pos += 4 * rows * cols
        else:
            raise FieldValueError(f"ValuesMsg: item {len(items)} has unknown kind {kind}")
        items.append((kind, name, payload))
    if pos != len(data):
        raise LengthError(f"ValuesMsg: {len(data)} bytes, its {n} items end at {pos}")
    return ValuesMsg(robot, tick, time_s, tuple(items))


@dataclass(frozen=True, slots=True)
class FaultMsg(Message):
    """FAULT, agent → simulator, once: the robot's controller or estimator failed at ``tick``
    (``text``: what raised, where, in UTF-8); from then on the agent commands a stop (halt
    reason USER_CODE) and the run reports it."""

    TYPE: ClassVar[MsgType] = MsgType.FAULT
    _S: ClassVar[struct.Struct] = struct.Struct("<" + _HDR + "HIdBH")

    robot_index: int
    tick: int
    time_s: float
    part: FaultPart
    text: str

    def __post_init__(self) -> None:
        _robot(self, "robot_index")
        _int(self, "tick", 0, 2**32)
        _float(self, "time_s", nonneg=True)
        _enum(self, "part", FaultPart)
        if not isinstance(self.text, str) or not self.text:
            raise _bad(type(self), "text", self.text, "a non-empty string")
        raw = self.text.encode("utf-8", errors="replace")
        if len(raw) > MAX_FAULT_TEXT:  # cut on a character boundary
            raw = raw[:MAX_FAULT_TEXT].decode("utf-8", errors="ignore").encode("utf-8")
        object.__setattr__(self, "text", raw.decode("utf-8"))

    def _fixed(self) -> tuple:
        return (self.robot_index, self.tick, self.time_s, self.part, len(self.text.encode("utf-8")))

    def _tail(self) -> bytes:
        return self.text.encode("utf-8")

    def robot_indices(self) -> tuple[int, ...]:
        return (self.robot_index,)


def _decode_fault(data: bytes) -> FaultMsg:
    s = FaultMsg._S
    if len(data) < s.size:
        raise LengthError(f"FaultMsg: {len(data)} bytes, at least {s.size}")
    robot, tick, time_s, part, n = s.unpack_from(data)[5:]
    if not 1 <= n <= MAX_FAULT_TEXT:
        raise CountError(f"FaultMsg: text of {n} bytes, 1 to {MAX_FAULT_TEXT}")
    _exact(FaultMsg, data, s.size + n)
    try:
        text = data[s.size:].decode("utf-8")
    except UnicodeDecodeError:
        raise FieldValueError("FaultMsg: text is not UTF-8") from None
    return FaultMsg(robot, tick, time_s, part, text)


def _role_robot(obj: object) -> None:
    role = _enum(obj, "role", Role)
    if role == Role.AGENT:
        _robot(obj, "robot_index")
    else:
        _int(obj, "robot_index", NO_ROBOT, NO_ROBOT + 1)


@dataclass(frozen=True, slots=True)
class HelloMsg(Message):
    """HELLO, any process → simulator (lockstep handshake): "I am up and listen on this port".

    role: Role. robot_index: the robot for Role.AGENT, NO_ROBOT (0xFFFF) for every other role.
    listen_port: the UDP port it receives on, 1 … 65535, or 0 for "the source port of this HELLO".
    session: uint32 the process draws at random when it starts and keeps: a HELLO of a session
    the simulator has not seen from that address is a (re)start, whose seq begins afresh.
    """

    TYPE: ClassVar[MsgType] = MsgType.HELLO
    _S: ClassVar[struct.Struct] = struct.Struct("<" + _HDR + "BHHI")

    role: Role
    robot_index: int = NO_ROBOT
    listen_port: int = 0
    session: int = 0

    def __post_init__(self) -> None:
        _role_robot(self)
        _int(self, "listen_port", 0, 65536)
        _int(self, "session", 0, 2**32)

    def _fixed(self) -> tuple:
        return (self.role, self.robot_index, self.listen_port, self.session)

    def robot_indices(self) -> tuple[int, ...]:
        return (self.robot_index,) if self.role == Role.AGENT else ()


@dataclass(frozen=True, slots=True)
class StartMsg(Message):
    """START, simulator → every process: the run parameters; the first tick follows.

    run_id: uint32 chosen by the simulator for this run. mode: ClockMode. n_robots: 1 … MAX_ROBOTS.
    first_tick (uint64) and t0_s (sim time of that tick, s >= 0). control_hz, physics_hz, mocap_hz:
    rates (Hz, > 0). tick_timeout_s: how long the simulator waits each tick for the answers (s, > 0).
    """

    TYPE: ClassVar[MsgType] = MsgType.START
    _S: ClassVar[struct.Struct] = struct.Struct("<" + _HDR + "IBHQddddd")

    run_id: int
    mode: ClockMode
    n_robots: int
    first_tick: int
    t0_s: float
    control_hz: float
    physics_hz: float
    mocap_hz: float
    tick_timeout_s: float

    def __post_init__(self) -> None:
        _int(self, "run_id", 0, _U32)
        _enum(self, "mode", ClockMode)
        _int(self, "n_robots", 1, MAX_ROBOTS + 1)
        _int(self, "first_tick", 0, _U64)
        _float(self, "t0_s", nonneg=True)
        for name in ("control_hz", "physics_hz", "mocap_hz", "tick_timeout_s"):
            _float(self, name, positive=True)

    def _fixed(self) -> tuple:
        return (self.run_id, self.mode, self.n_robots, self.first_tick, self.t0_s,
                self.control_hz, self.physics_hz, self.mocap_hz, self.tick_timeout_s)


@dataclass(frozen=True, slots=True)
class TickDoneMsg(Message):
    """TICK_DONE, a non-agent process (mocap, recorder, fusion) → simulator: "tick handled".

    role, robot_index: as HELLO. tick: the tick it finished (uint64).
    """

    TYPE: ClassVar[MsgType] = MsgType.TICK_DONE
    _S: ClassVar[struct.Struct] = struct.Struct("<" + _HDR + "BHQ")

    role: Role
    robot_index: int
    tick: int

    def __post_init__(self) -> None:
        _role_robot(self)
        _int(self, "tick", 0, _U64)

    def _fixed(self) -> tuple:
        return (self.role, self.robot_index, self.tick)

    def robot_indices(self) -> tuple[int, ...]:
        return (self.robot_index,) if self.role == Role.AGENT else ()


@dataclass(frozen=True, slots=True)
class ShutdownMsg(Message):
    """SHUTDOWN, simulator → every process (or any process → simulator): end the run.

    reason: ShutdownReason. tick: the last tick simulated (uint64).
    """

    TYPE: ClassVar[MsgType] = MsgType.SHUTDOWN
    _S: ClassVar[struct.Struct] = struct.Struct("<" + _HDR + "BQ")

    reason: ShutdownReason
    tick: int = 0

    def __post_init__(self) -> None:
        _enum(self, "reason", ShutdownReason)
        _int(self, "tick", 0, _U64)

    def _fixed(self) -> tuple:
        return (self.reason, self.tick)


MESSAGE_CLASSES: dict[int, type[Message]] = {
    c.TYPE: c for c in (SensorMsg, MeasurementMsg, CommandMsg, StateMsg, TelemetryMsg, TruthMsg,
                        GoalMsg, CoverageMapMsg, TrackMsg, BeaconsMsg, SlamEstimateMsg, ValuesMsg, FaultMsg, HelloMsg,
                        StartMsg, TickDoneMsg, ShutdownMsg)
}


# --------------------------------------------------------------------------- decoding


def decode_header(data: bytes) -> Header:
    """Check magic, version, type and the reserved byte; raises ``ProtocolError``."""
    n = len(data)
    if n >= 4 and data[:4] != MAGIC:
        raise MagicError(f"header: magic {bytes(data[:4])!r}, expected {MAGIC!r}")
    if n < HEADER_SIZE:
        raise LengthError(f"header: {n} bytes, a project datagram has at least {HEADER_SIZE}")
    _, version, msg_type, reserved, seq = HEADER.unpack_from(data)
    if version != PROTOCOL_VERSION:
        raise VersionError(f"header: protocol version {version}, this codec speaks {PROTOCOL_VERSION}", version)
    if msg_type not in MESSAGE_CLASSES:
        raise UnknownTypeError(f"header: unknown message type {msg_type}")
    if reserved != 0:
        raise FieldValueError(f"header: reserved byte is {reserved}, must be 0")
    return Header(version, msg_type, reserved, seq)


def _flags(cls: type, flags: int, allowed: int) -> None:
    if flags & ~allowed:
        raise FieldValueError(f"{cls.__name__}: unknown flag bits 0x{flags & ~allowed:02x} in 0x{flags:02x}")


def _exact(cls: type, data: bytes, size: int) -> None:
    if len(data) != size:
        raise LengthError(f"{cls.__name__}: {len(data)} bytes, expected {size}")


def _decode_body(h: Header, data: bytes) -> Message:  # noqa: C901 - one branch per type
    t = h.msg_type
    cls = MESSAGE_CLASSES[t]
    s = cls._S
    if t == MsgType.SENSOR:
        if len(data) < s.size:
            raise LengthError(f"SensorMsg: {len(data)} bytes, at least {s.size}")
        f = s.unpack_from(data)[5:]
        n = f[5]
        if n > MAX_GYRO_SAMPLES:
            raise CountError(f"SensorMsg: {n} gyro samples, at most {MAX_GYRO_SAMPLES}")
        _exact(cls, data, s.size + 4 * n)
        gyro = struct.unpack_from(f"<{n}f", data, s.size)
        return SensorMsg(f[0], f[1], f[2], f[3], f[4], gyro)
    if t == MsgType.TRUTH:
        if len(data) < s.size:
            raise LengthError(f"TruthMsg: {len(data)} bytes, at least {s.size}")
        tick, time_s, n = s.unpack_from(data)[5:]
        if n > MAX_ROBOTS:
            raise CountError(f"TruthMsg: {n} poses, at most {MAX_ROBOTS}")
        _exact(cls, data, s.size + 24 * n)
        flat = struct.unpack_from(f"<{3 * n}d", data, s.size)
        poses = tuple(Pose(flat[i], flat[i + 1], flat[i + 2]) for i in range(0, 3 * n, 3))
        return TruthMsg(tick, time_s, poses)
    if t == MsgType.COVERAGE_MAP:
        if len(data) < s.size:
            raise LengthError(f"CoverageMapMsg: {len(data)} bytes, at least {s.size}")
        f = s.unpack_from(data)[5:]
        n = f[1] * f[2]
        if n > MAX_MAP_CELLS:
            raise CountError(f"CoverageMapMsg: {f[1]} x {f[2]} cells, at most {MAX_MAP_CELLS}")
        _exact(cls, data, s.size + n)
        return CoverageMapMsg(*f, data[s.size:])
    if t == MsgType.BEACONS:
        if len(data) < s.size:
            raise LengthError(f"BeaconsMsg: {len(data)} bytes, at least {s.size}")
        f = s.unpack_from(data)[5:]
        n = f[3]
        if n > MAX_BEACONS:
            raise CountError(f"BeaconsMsg: {n} beacons, at most {MAX_BEACONS}")
        _exact(cls, data, s.size + _BEACON_ITEM.size * n)
        obs = tuple(_BEACON_ITEM.unpack_from(data, s.size + _BEACON_ITEM.size * k) for k in range(n))
        return BeaconsMsg(f[0], f[1], f[2], obs)
    if t == MsgType.VALUES:
        return _decode_values(data)
    if t == MsgType.FAULT:
        return _decode_fault(data)
    if t == MsgType.SLAM_ESTIMATE:
        if len(data) < s.size:
            raise LengthError(f"SlamEstimateMsg: {len(data)} bytes, at least {s.size}")
        f = s.unpack_from(data)[5:]
        m, k = f[4], f[5]
        if m > MAX_BEACONS or k > MAX_PLAN_STEPS:
            raise CountError(f"SlamEstimateMsg: {m} beacons and {k} planned steps, at most {MAX_BEACONS} and {MAX_PLAN_STEPS}")
        n = 3 + 2 * m
        _exact(cls, data, s.size + 2 * m + 8 * (n + _upper_size(n) + k))
        _flags(cls, f[6], FLAG_HAS_OBJECTIVE)
        tail = struct.unpack_from(f"<{m}H{n + _upper_size(n) + k}d", data, s.size)
        ids, vals = tail[:m], tail[m:]
        return SlamEstimateMsg(f[0], f[1], f[2], f[3], ids, vals[:n], vals[n:n + _upper_size(n)], vals[n + _upper_size(n):],
                               f[7] if f[6] & FLAG_HAS_OBJECTIVE else None, f[8], f[9:12])
    _exact(cls, data, s.size)
    f = s.unpack(data)[5:]
    if t == MsgType.MEASUREMENT:
        _flags(cls, f[4], FLAG_HAS_RANGE | FLAG_HAS_BEARING)
        return MeasurementMsg(f[0], f[1], f[2], f[3],
                              f[5] if f[4] & FLAG_HAS_RANGE else None,
                              f[6] if f[4] & FLAG_HAS_BEARING else None)
    if t == MsgType.TRACK:
        return TrackMsg(*f[:8], f[8:18], f[18])
    if t == MsgType.COMMAND:
        _flags(cls, f[4], FLAG_HALTED)
        msg = CommandMsg(f[0], f[1], f[2], f[3], f[5])
        if bool(f[4] & FLAG_HALTED) != msg.halted:
            raise FieldValueError(f"CommandMsg: halted flag {f[4] & FLAG_HALTED} disagrees with halt_reason {f[5]}")
        return msg
    if t == MsgType.STATE:
        _flags(cls, f[1], FLAG_HALTED | FLAG_CALIBRATING)
        return StateMsg(f[0], f[2], f[3], f[4], f[5], f[6:12],
                        calibrating=bool(f[1] & FLAG_CALIBRATING), halted=bool(f[1] & FLAG_HALTED))
    if t == MsgType.TELEMETRY:
        _flags(cls, f[1], FLAG_HALTED | FLAG_CALIBRATING)
        if any(math.isnan(v) for v in f[14:17]) and not all(math.isnan(v) for v in f[14:17]):
            raise FieldValueError(f"TelemetryMsg: mocap pose {f[14:17]} is partly NaN")
        msg = TelemetryMsg(f[0], f[3], f[4], f[5], f[6], f[7], f[8:14], f[14], f[15], f[16], f[17], f[18],
                           f[19], f[20], f[21], f[22], f[23], f[24], f[25], halt_reason=f[2],
                           calibrating=bool(f[1] & FLAG_CALIBRATING))
        if bool(f[1] & FLAG_HALTED) != msg.halted:
            raise FieldValueError(f"TelemetryMsg: halted flag disagrees with halt_reason {f[2]}")
        return msg
    return cls(*f)


def decode_with_header(data: bytes, *, n_robots: int | None = None) -> tuple[Header, Message]:
    """Decode a project datagram, returning its header too (the ``seq``)."""
    h = decode_header(data)
    msg = _decode_body(h, data)
    if n_robots is not None:
        for i in msg.robot_indices():
            if i >= n_robots:
                raise FieldValueError(f"{type(msg).__name__}: robot index {i} not in [0, {n_robots})")
        if type(msg) is TruthMsg and len(msg.poses) != n_robots:
            raise CountError(f"TruthMsg: {len(msg.poses)} poses, the run has {n_robots} robots")
    return h, msg


def decode(data: bytes, *, n_robots: int | None = None) -> Message:
    """Decode one project datagram; raises a ``ProtocolError`` subclass for anything malformed.

    n_robots: when given, every robot index must be below it and TRUTH must carry exactly that
    many poses.
    """
    return decode_with_header(data, n_robots=n_robots)[1]


# --------------------------------------------------------------------------- thesis mocap packet


def encode_mocap(poses: np.ndarray, frame: int, receiver_id: int) -> bytes:
    """The thesis mocap packet (no header): see ``testbed.mocap.packet.encode``."""
    return _mocap.encode(poses, frame, receiver_id)


def decode_mocap(data: bytes, n_trackables: int | None = None) -> MocapPacket:
    """Decode a thesis mocap packet; raises ``MocapError`` (kind ``"mocap"``)."""
    try:
        with np.errstate(invalid="ignore"):  # a signalling-NaN payload warns in the float32 cast
            return _mocap.decode(data, n_trackables)
    except _mocap.PacketError as e:
        raise MocapError(str(e)) from e


def is_project_datagram(data: bytes) -> bool:
    """True when ``data`` starts with the magic (a thesis packet whose first float32, x_0, is
    exactly 789.036 m would look the same: the mocap never sends one, see docs/protocol.md)."""
    return data[:4] == MAGIC


def decode_datagram(data: bytes, *, accept_mocap: bool = False, n_robots: int | None = None,
                    n_trackables: int | None = None) -> Message | MocapPacket:
    """Decode any datagram of the protocol: a project message, or (when ``accept_mocap``) a thesis
    mocap packet, told apart by the magic."""
    if accept_mocap and data[:4] != MAGIC:
        return decode_mocap(data, n_trackables)
    return decode(data, n_robots=n_robots)


__all__ = [
    "MAGIC", "PROTOCOL_VERSION", "MAX_ROBOTS", "MAX_GYRO_SAMPLES", "NO_ROBOT", "HEADER", "HEADER_SIZE",
    "MsgType", "Role", "HaltReason", "ShutdownReason", "ClockMode", "Header", "Message",
    "SensorMsg", "MeasurementMsg", "CommandMsg", "StateMsg", "TelemetryMsg", "TruthMsg", "GoalMsg",
    "CoverageMapMsg", "MAX_MAP_CELLS", "TrackMsg", "BeaconsMsg", "SlamEstimateMsg", "MAX_BEACONS", "MAX_PLAN_STEPS",
    "HelloMsg", "StartMsg", "TickDoneMsg", "ShutdownMsg", "MESSAGE_CLASSES", "MocapPacket",
    "ValuesMsg", "ValueKind", "FaultMsg", "FaultPart", "MAX_VALUES_BYTES", "MAX_VALUE_POINTS", "MAX_VALUE_CELLS",
    "MAX_FAULT_TEXT",
    "covariance_upper", "covariance_matrix", "decode", "decode_with_header", "decode_header",
    "decode_datagram", "decode_mocap", "encode_mocap", "is_project_datagram", "ProtocolError",
]
