"""Codec: round trips of every type and one test per rejection rule (docs/protocol.md §5)."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

from testbed.control.base import Command, Pose
from testbed.protocol import (
    PROTOCOL_VERSION,
    ERROR_KINDS,
    MAX_BEACONS,
    MAX_PLAN_STEPS,
    BeaconsMsg,
    SlamEstimateMsg,
    HEADER_SIZE,
    MAGIC,
    MAX_GYRO_SAMPLES,
    MAX_ROBOTS,
    MESSAGE_CLASSES,
    FaultMsg,
    FaultPart,
    ValueKind,
    ValuesMsg,
    NO_ROBOT,
    ClockMode,
    CommandMsg,
    CountError,
    CoverageMapMsg,
    MAX_MAP_CELLS,
    FieldValueError,
    GoalMsg,
    HaltReason,
    HelloMsg,
    LengthError,
    MagicError,
    MeasurementMsg,
    MocapError,
    ProtocolError,
    Role,
    SensorMsg,
    ShutdownMsg,
    ShutdownReason,
    StartMsg,
    StateMsg,
    TelemetryMsg,
    TickDoneMsg,
    TrackMsg,
    TruthMsg,
    UnknownTypeError,
    VersionError,
    covariance_matrix,
    covariance_upper,
    decode,
    decode_datagram,
    decode_header,
    decode_mocap,
    decode_with_header,
    encode_mocap,
)

COV = (0.01, 0.001, -0.002, 0.02, 0.003, 0.005)

SAMPLES = [
    SensorMsg(0, 0, 0.0, 0, 0),
    SensorMsg(3, 2**64 - 1, 12.345, -(2**63), 2**63 - 1, tuple(np.linspace(-1, 1, MAX_GYRO_SAMPLES))),
    MeasurementMsg(0, 1, 5, 0.5, range_m=2.25, bearing_rad=-0.75),
    MeasurementMsg(2, 1, 5, 0.5, bearing_rad=3.0),
    MeasurementMsg(2, 1, 5, 0.5),
    CommandMsg(4, 17, -0.3, 1.25),
    CommandMsg(4, 18, 0.0, 0.0, HaltReason.SHUTDOWN),
    StateMsg(1, 3.0, -1.0, 2.0, -3.1, COV, calibrating=True, halted=True),
    TelemetryMsg(2, 9, 0.09, 1.0, 1.5, 0.1, COV, 1.01, 1.49, 0.11, 0.2, -0.1, 7, 1, 0, 0),
    TelemetryMsg(2, 9, 0.09, 1.0, 1.5, 0.1, COV, math.nan, math.nan, math.nan, 0.0, 0.0, 0, 0, 4, 2**32 - 1,
                 halt_reason=HaltReason.MOCAP_STALE),
    TruthMsg(5, 0.05, ()),
    TruthMsg(5, 0.05, np.arange(3 * MAX_ROBOTS, dtype=float).reshape(-1, 3)),
    GoalMsg(0, 1.0, -2.0, 3.5),
    CoverageMapMsg(2, 1, 1, 0, 0.0, 1.0, b"\x07"),
    TrackMsg(3, 0, 2**64 - 1, 99.5, -1.0, 2.5, 0.1, -0.2, tuple(np.arange(10) / 10.0), 0.0),
    CoverageMapMsg.from_levels(0, 99, 1.5, 40.0, np.arange(160 * 160).reshape(160, 160) % 256),
    CoverageMapMsg(255, 1, MAX_MAP_CELLS, 1, 1.0, 1e-3, bytes(MAX_MAP_CELLS)),
    HelloMsg(Role.MOCAP, NO_ROBOT, 65535),
    HelloMsg(Role.AGENT, 255, 0),
    StartMsg(2**32 - 1, ClockMode.REALTIME, MAX_ROBOTS, 10, 0.1, 50.0, 500.0, 120.0, 0.25),
    TickDoneMsg(Role.RECORDER, NO_ROBOT, 3),
    ShutdownMsg(ShutdownReason.TIMEOUT, 2**64 - 1),
    BeaconsMsg(0, 0, 0.0),
    BeaconsMsg(255, 2**64 - 1, 52.0, tuple((k, -0.1 * k, 3.0 - 0.2 * k) for k in range(MAX_BEACONS))),
    SlamEstimateMsg(0, 200, 2.0, 0, (), (1.0, 2.0, 0.5), (1e-4, 0.0, 0.0, 1e-4, 0.0, 1e-5)),
    SlamEstimateMsg(3, 5200, 52.0, 50, (6, 0, 2), tuple(np.arange(9.0)), SlamEstimateMsg.upper(np.eye(9) * 0.01),
                    tuple(np.linspace(-0.3, 0.3, MAX_PLAN_STEPS)), 0.002, 0.35, (3.0, 1.0, -3.1)),
    ValuesMsg(0, 7, 0.07),
    ValuesMsg(2, 2**32 - 1, 1.5, ((ValueKind.SCALAR, "a", -1.25), (ValueKind.LINE_STRIP, "path_1", ((0.0, 0.0), (1.0, 2.5))),
                                  (ValueKind.GRID, "G", (2, 3, (0.0, 1.0, -1.0, 1.0), (0.0, 0.5, 1.0, 1.5, 2.0, 2.5))))),
    FaultMsg(1, 3, 0.03, FaultPart.ESTIMATOR, "RuntimeError: \u00fcber (est.py:3)"),
]


def _id(m):
    return type(m).__name__


@pytest.mark.parametrize("msg", SAMPLES, ids=_id)
def test_round_trip(msg):
    data = msg.encode(seq=123456)
    h, back = decode_with_header(data)
    assert back == msg
    assert type(back) is type(msg)
    assert h.seq == 123456 and h.msg_type == msg.TYPE and data[:4] == MAGIC
    assert decode(back.encode(seq=123456)) == msg


def test_every_type_has_a_round_trip_sample():
    assert {type(m) for m in SAMPLES} == set(MESSAGE_CLASSES.values())


def test_values_are_coerced_and_helpers():
    m = SensorMsg(np.int64(1), np.uint64(2), np.float32(0.5), 3, 4, np.array([0.1, 0.2]))
    assert type(m.robot_index) is int and type(m.time_s) is float
    assert m.gyro_radps == (float(np.float32(0.1)), float(np.float32(0.2)))  # float32 on the wire
    c = CommandMsg(0, 1, 0.5, -0.5)
    assert c.command == Command(0.5, -0.5) and not c.halted
    s = StateMsg(0, 0.0, 1.0, 2.0, 3.0, covariance_upper(covariance_matrix(COV)))
    assert s.pose == Pose(1.0, 2.0, 3.0) and s.covariance == COV
    t = TruthMsg(0, 0.0, [Pose(1, 2, 3), (4, 5, 6)])
    np.testing.assert_array_equal(t.as_array(), [[1, 2, 3], [4, 5, 6]])
    assert not SAMPLES[9].has_mocap and SAMPLES[8].has_mocap and SAMPLES[9].halted


def test_error_kinds():
    assert issubclass(ProtocolError, ValueError)
    kinds = {c.kind for c in (LengthError, MagicError, VersionError, UnknownTypeError, CountError,
                              FieldValueError, MocapError)}
    assert kinds == set(ERROR_KINDS)


# ------------------------------------------------------------------ header rejections

GOOD = CommandMsg(1, 2, 0.1, 0.2).encode(seq=5)


def _with(data: bytes, offset: int, fmt: str, value) -> bytes:
    b = bytearray(data)
    struct.pack_into("<" + fmt, b, offset, value)
    return bytes(b)


def test_reject_magic():
    with pytest.raises(MagicError, match=r"magic b'TBEX', expected b'TBED'"):
        decode(b"TBEX" + GOOD[4:])


def test_reject_short_header():
    with pytest.raises(LengthError, match="header: 7 bytes, a project datagram has at least 12"):
        decode(GOOD[:7])
    with pytest.raises(LengthError, match="header: 0 bytes"):
        decode(b"")


def test_reject_version():
    with pytest.raises(VersionError, match=f"protocol version 1, this codec speaks {PROTOCOL_VERSION}") as e:
        decode(_with(GOOD, 4, "H", 1))
    assert e.value.kind == "version" and e.value.version == 1  # what a run's warning names


def test_reject_type():
    with pytest.raises(UnknownTypeError, match="unknown message type 99"):
        decode(_with(GOOD, 6, "B", 99))


def test_reject_reserved_byte():
    with pytest.raises(FieldValueError, match="reserved byte is 1, must be 0"):
        decode(_with(GOOD, 7, "B", 1))


def test_header_alone():
    h = decode_header(GOOD)
    assert (h.version, h.msg_type, h.reserved, h.seq) == (PROTOCOL_VERSION, 3, 0, 5)


# ------------------------------------------------------------------ length and count rejections


@pytest.mark.parametrize("delta", [-1, 1])
def test_reject_fixed_length(delta):
    data = GOOD[:-1] if delta < 0 else GOOD + b"\0"
    with pytest.raises(LengthError, match=rf"CommandMsg: {len(GOOD) + delta} bytes, expected 40"):
        decode(data)


def test_reject_sensor_length_inconsistent_with_count():
    data = SensorMsg(0, 1, 0.0, 0, 0, (0.1, 0.2, 0.3)).encode()
    with pytest.raises(LengthError, match="SensorMsg: 56 bytes, expected 60"):
        decode(data[:-4])
    with pytest.raises(LengthError, match="SensorMsg: 20 bytes, at least 48"):
        decode(data[:20])


def test_reject_gyro_count_over_max():
    data = _with(SensorMsg(0, 1, 0.0, 0, 0).encode(), 46, "H", MAX_GYRO_SAMPLES + 1) + b"\0" * 4 * 65
    with pytest.raises(CountError, match="65 gyro samples, at most 64"):
        decode(data)
    with pytest.raises(CountError, match="65 values, at most 64"):
        SensorMsg(0, 1, 0.0, 0, 0, [0.0] * 65)


def test_reject_truth_count():
    data = _with(TruthMsg(0, 0.0, ()).encode(), 28, "H", MAX_ROBOTS + 1)
    with pytest.raises(CountError, match="257 poses, at most 256"):
        decode(data)
    with pytest.raises(LengthError, match="TruthMsg: 30 bytes, expected 54"):
        decode(_with(data, 28, "H", 1))
    two = TruthMsg(0, 0.0, [(1, 2, 3), (4, 5, 6)]).encode()
    with pytest.raises(CountError, match="2 poses, the run has 3 robots"):
        decode(two, n_robots=3)
    assert len(decode(two, n_robots=2).poses) == 2


# ------------------------------------------------------------------ value rejections

NAN = struct.pack("<d", math.nan)
INF = struct.pack("<d", math.inf)


@pytest.mark.parametrize(("msg", "offset", "field"), [
    (CommandMsg(1, 2, 0.1, 0.2), 22, "v_mps"),
    (CommandMsg(1, 2, 0.1, 0.2), 30, "omega_radps"),
    (SensorMsg(1, 2, 0.1, 0, 0), 22, "time_s"),
    (StateMsg(0, 1.0, 1.0, 2.0, 0.5, COV), 23, "x_m"),
    (StateMsg(0, 1.0, 1.0, 2.0, 0.5, COV), 47, "covariance"),
    (TelemetryMsg(0, 1, 0.0, 1.0, 2.0, 0.5, COV, 1.0, 2.0, 0.5, 0.0, 0.0), 128, "v_mps"),
    (TruthMsg(0, 0.0, [(1, 2, 3)]), 46, "poses"),
    (GoalMsg(0, 1.0, 2.0, 3.0), 22, "goal_x_m"),
    (StartMsg(1, ClockMode.LOCKSTEP, 2, 0, 0.0, 100.0, 1000.0, 100.0, 0.5), 35, "control_hz"),
    (MeasurementMsg(0, 1, 2, 0.0, range_m=1.0), 33, "range_m"),
], ids=lambda v: v if isinstance(v, str) else "")
@pytest.mark.parametrize("bad", [NAN, INF], ids=["nan", "inf"])
def test_reject_non_finite(msg, offset, field, bad):
    data = bytearray(msg.encode())
    data[offset:offset + 8] = bad
    with pytest.raises(FieldValueError, match=rf"{type(msg).__name__}\.{field}: expected"):
        decode(bytes(data))


def test_absent_measurement_fields_may_hold_anything():
    data = bytearray(MeasurementMsg(0, 1, 2, 0.0, range_m=1.0).encode())
    data[41:49] = INF  # bearing absent (flag bit 1 clear): ignored
    assert decode(bytes(data)).bearing_rad is None


@pytest.mark.parametrize(("data", "match"), [
    (_with(SensorMsg(0, 1, 0.0, 0, 0).encode(), 22, "d", -1.0), r"SensorMsg\.time_s: expected a finite number >= 0"),
    (_with(GOOD, 12, "H", 256), r"CommandMsg\.robot_index: expected an integer in \[0, 256\)"),
    (_with(CommandMsg(1, 2, 0.0, 0.0).encode(), 39, "B", 1), "halted flag 0 disagrees with halt_reason 1"),
    (_with(CommandMsg(1, 2, 0.0, 0.0).encode(), 38, "B", 1), "halted flag 1 disagrees with halt_reason 0"),
    (_with(GOOD, 38, "B", 2), "unknown flag bits 0x02"),
    (_with(_with(GOOD, 38, "B", 1), 39, "B", 1), r"v_mps, omega_radps: expected 0, 0 with halt_reason MOCAP_STALE"),
    (_with(GOOD, 39, "B", 77), r"CommandMsg\.halt_reason: expected one of"),
    (_with(HelloMsg(Role.AGENT, 1, 5).encode(), 12, "B", 9), r"HelloMsg\.role: expected one of"),
    (_with(HelloMsg(Role.AGENT, 1, 5).encode(), 13, "H", NO_ROBOT), r"HelloMsg\.robot_index: expected an integer in \[0, 256\)"),
    (_with(HelloMsg(Role.MOCAP).encode(), 13, "H", 0), r"HelloMsg\.robot_index: expected an integer in \[65535, 65536\)"),
    (_with(ShutdownMsg(ShutdownReason.ERROR).encode(), 12, "B", 200), r"ShutdownMsg\.reason"),
    (_with(StartMsg(1, ClockMode.LOCKSTEP, 2, 0, 0.0, 100.0, 1000.0, 100.0, 0.5).encode(), 17, "H", 0),
     r"StartMsg\.n_robots: expected an integer in \[1, 257\)"),
    (_with(StartMsg(1, ClockMode.LOCKSTEP, 2, 0, 0.0, 100.0, 1000.0, 100.0, 0.5).encode(), 59, "d", 0.0),
     r"StartMsg\.tick_timeout_s: expected a finite number > 0"),
    (_with(StateMsg(0, 1.0, 1.0, 2.0, 0.5, COV).encode(), 47, "d", -1.0), "non-negative variances"),
    (_with(MeasurementMsg(0, 1, 2, 0.0, range_m=1.0).encode(), 33, "d", -1.0), r"range_m: expected a finite number >= 0"),
    (_with(TelemetryMsg(0, 1, 0.0, 1.0, 2.0, 0.5, COV, 1.0, 2.0, 0.5, 0.0, 0.0).encode(), 112, "d", math.nan),
     "mocap pose .* is partly NaN"),
], ids=lambda v: "" if isinstance(v, bytes) else v[:40])
def test_reject_values(data, match):
    with pytest.raises(FieldValueError, match=match):
        decode(data)


def test_reject_robot_index_beyond_run():
    data = MeasurementMsg(0, 3, 2, 0.0).encode()
    with pytest.raises(FieldValueError, match=r"robot index 3 not in \[0, 3\)"):
        decode(data, n_robots=3)
    assert decode(data, n_robots=4).target_index == 3
    assert decode(HelloMsg(Role.MOCAP).encode(), n_robots=1).role == Role.MOCAP


def test_constructor_refuses_what_decode_rejects():
    with pytest.raises(FieldValueError, match=r"CommandMsg\.v_mps: expected a finite number"):
        CommandMsg(0, 1, math.nan, 0.0)
    with pytest.raises(FieldValueError, match=r"CommandMsg\.tick: expected an integer"):
        CommandMsg(0, 1.5, 0.0, 0.0)
    with pytest.raises(FieldValueError, match=r"SensorMsg\.tick: expected an integer"):
        SensorMsg(0, -1, 0.0, 0, 0)
    with pytest.raises(FieldValueError, match="float32 range"):
        SensorMsg(0, 1, 0.0, 0, 0, [1e300])
    with pytest.raises(FieldValueError, match=r"StateMsg\.covariance: expected 6 numbers"):
        StateMsg(0, 0.0, 0.0, 0.0, 0.0, (1.0, 2.0))
    with pytest.raises(FieldValueError, match=r"TruthMsg\.poses: expected shape \(N, 3\)"):
        TruthMsg(0, 0.0, [(1.0, 2.0)])
    with pytest.raises(CountError, match="257 poses"):
        TruthMsg(0, 0.0, np.zeros((257, 3)))
    with pytest.raises(FieldValueError, match=r"TelemetryMsg\.mocap_y_m"):
        TelemetryMsg(0, 1, 0.0, 1.0, 2.0, 0.5, COV, 1.0, math.nan, 0.5, 0.0, 0.0)
    with pytest.raises(FieldValueError, match=r"TelemetryMsg\.halts: expected an integer in \[0, 4294967296\)"):
        TelemetryMsg(0, 1, 0.0, 1.0, 2.0, 0.5, COV, 1.0, 2.0, 0.5, 0.0, 0.0, halts=2**32)
    with pytest.raises(FieldValueError, match=r"HelloMsg\.robot_index"):
        HelloMsg(Role.AGENT)
    with pytest.raises(struct.error):
        GOOD_MSG.encode(seq=2**32)


GOOD_MSG = CommandMsg(1, 2, 0.1, 0.2)


# ------------------------------------------------------------------ thesis mocap packet


def test_mocap_through_the_protocol_module():
    data = encode_mocap(np.array([[0.5, 0.25, 0.1], [1.0, -1.0, -0.2]]), frame=12, receiver_id=0)
    pkt = decode_mocap(data, n_trackables=2)
    assert pkt.frame == 12 and pkt.receiver_id == 0
    assert decode_datagram(data, accept_mocap=True).frame == 12
    assert decode_datagram(GOOD, accept_mocap=True) == GOOD_MSG
    with pytest.raises(MagicError):
        decode_datagram(data)  # a port that takes project datagrams only
    with pytest.raises(MocapError, match="3 floats is not 3N \\+ 2") as e:
        decode_mocap(data[:12])
    assert e.value.kind == "mocap" and e.value.__cause__ is not None
    with pytest.raises(MocapError, match="2 trackables, expected 3"):
        decode_mocap(data, n_trackables=3)
    bad = bytearray(data)
    bad[8:12] = struct.pack("<f", 200.0)
    with pytest.raises(MocapError, match="yaw outside"):
        decode_mocap(bytes(bad))


def test_coverage_map_levels_and_limits():
    levels = (np.arange(12).reshape(3, 4) * 20).astype(np.uint8)
    m = decode(CoverageMapMsg.from_levels(1, 5, 0.5, 40.0, levels).encode())
    np.testing.assert_array_equal(m.levels(), levels)
    with pytest.raises(CountError):
        CoverageMapMsg(0, 2, MAX_MAP_CELLS, 0, 0.0, 1.0, bytes(2 * MAX_MAP_CELLS))
    with pytest.raises(FieldValueError):
        CoverageMapMsg(0, 2, 2, 0, 0.0, 1.0, bytes(3))  # cells disagree with rows x cols
    with pytest.raises(FieldValueError):
        CoverageMapMsg(0, 1, 1, 0, 0.0, 0.0, b"\x00")  # full scale must be > 0
    with pytest.raises(FieldValueError, match="float32"):
        CoverageMapMsg(0, 1, 1, 0, 0.0, 1e-50, b"\x00")  # ... also once it is a float32 on the wire
    good = CoverageMapMsg(0, 2, 2, 0, 0.0, 1.0, bytes(4)).encode()
    with pytest.raises(LengthError):
        decode(good[:-1])  # fewer cells than rows x cols
    with pytest.raises(LengthError):
        decode(good + b"\x00")
    huge = bytearray(good)
    huge[14:18] = (300).to_bytes(2, "little") + (300).to_bytes(2, "little")
    with pytest.raises(CountError):
        decode(bytes(huge))
    zero = bytearray(good)
    zero[14:16] = (0).to_bytes(2, "little")
    with pytest.raises(FieldValueError):
        decode(bytes(zero[:-4]))


def test_track_matrix_round_trip():
    A = np.random.default_rng(0).normal(size=(4, 4))
    P = A @ A.T
    m = decode(TrackMsg(0, 1, 1, 0.5, 0.0, 0.0, 0.0, 0.0, TrackMsg.upper(P), 0.1).encode())
    np.testing.assert_array_equal(m.matrix(), P)
    with pytest.raises(FieldValueError):
        TrackMsg(0, 1, 1, 0.5, 0.0, 0.0, 0.0, 0.0, (0.0,) * 7 + (-1.0, 0.0, 0.0), 0.1)


# ------------------------------------------------------------------ the SLAM datagrams


def _slam(m=2, k=1, **kw):
    n = 3 + 2 * m
    P = np.eye(n) * 0.01
    P[0, 3] = P[3, 0] = 0.002
    return SlamEstimateMsg(0, 300, 3.0, 1, tuple(range(m)), tuple(np.arange(n, dtype=float)), SlamEstimateMsg.upper(P),
                           (0.3,) * k, **kw)


def test_slam_estimate_covariance_travels_whole_and_the_objective_is_optional():
    m = _slam(objective=0.0025)
    back = decode(m.encode())
    P = back.matrix()
    assert P.shape == (7, 7) and P[0, 3] == P[3, 0] == 0.002 and np.allclose(P, P.T)
    assert back.objective == 0.0025
    assert decode(_slam().encode()).objective is None
    data = bytearray(_slam().encode())
    data[39:47] = NAN  # objective absent (flag bit 0 clear): ignored
    assert decode(bytes(data)).objective is None


def test_reject_beacons_count_and_length():
    data = BeaconsMsg(0, 1, 0.0, ((0, 1.0, 0.5),)).encode()
    assert len(data) == 32 + 18
    with pytest.raises(LengthError, match="BeaconsMsg: 49 bytes, expected 50"):
        decode(data[:-1])
    with pytest.raises(LengthError, match="BeaconsMsg: 20 bytes, at least 32"):
        decode(data[:20])
    with pytest.raises(CountError, match="33 beacons, at most 32"):
        decode(_with(data, 30, "H", MAX_BEACONS + 1))
    with pytest.raises(CountError, match="33 beacons, at most 32 allowed"):
        BeaconsMsg(0, 1, 0.0, tuple((k, 1.0, 0.0) for k in range(33)))


def test_reject_slam_estimate_count_and_length():
    data = _slam().encode()
    assert len(data) == 79 + 2 * 2 + 8 * (7 + 28 + 1)
    with pytest.raises(LengthError, match=rf"SlamEstimateMsg: {len(data) - 8} bytes, expected {len(data)}"):
        decode(data[:-8])
    with pytest.raises(LengthError, match="SlamEstimateMsg: 50 bytes, at least 79"):
        decode(data[:50])
    with pytest.raises(CountError, match="33 beacons and 1 planned steps"):
        decode(_with(data, 34, "H", MAX_BEACONS + 1))
    with pytest.raises(CountError, match="2 beacons and 257 planned steps"):
        decode(_with(data, 36, "H", MAX_PLAN_STEPS + 1))
    with pytest.raises(CountError, match="257 values, at most 256"):
        _slam(k=257)


@pytest.mark.parametrize(("data", "match"), [
    (BeaconsMsg(0, 1, 0.0, ((2, 1.0, 0.5), (3, 1.0, 0.5))).encode()[:32 + 18] + struct.pack("<Hdd", 2, 1.0, 0.5),
     r"BeaconsMsg\.observations: expected distinct beacon indices"),
    (_with(BeaconsMsg(0, 1, 0.0, ((2, 1.0, 0.5),)).encode(), 34, "d", math.inf), r"BeaconsMsg\.observations\[0\]: expected a finite"),
    (_with(BeaconsMsg(0, 1, 0.0, ((2, 1.0, 0.5),)).encode(), 42, "d", math.nan), r"BeaconsMsg\.observations\[0\]: expected a finite"),
    (_with(_slam().encode(), 79 + 2, "H", 0), r"SlamEstimateMsg\.beacon_ids: expected distinct"),
    (_with(_slam().encode(), 38, "B", 2), r"SlamEstimateMsg: unknown flag bits 0x02"),
    (_with(_with(_slam().encode(), 38, "B", 1), 39, "d", -1.0), r"SlamEstimateMsg\.objective: expected a finite number >= 0"),
    (_with(_slam().encode(), 47, "d", -0.5), r"SlamEstimateMsg\.plan_time_s: expected a finite number >= 0"),
    (_with(_slam().encode(), 55, "d", math.nan), r"SlamEstimateMsg\.dead_reckoning: expected finite numbers"),
    (_with(_slam().encode(), 79 + 4 + 8 * 7, "d", -0.01), r"SlamEstimateMsg\.covariance: expected non-negative variances"),
    (_with(_slam().encode(), 79 + 4 + 8 * 2, "d", math.inf), r"SlamEstimateMsg\.mean: expected finite numbers"),
], ids=["beacon twice", "range inf", "bearing nan", "slam id twice", "slam flags", "objective < 0", "plan time < 0",
        "dead reckoning nan", "variance < 0", "mean inf"])
def test_reject_slam_values(data, match):
    with pytest.raises(FieldValueError, match=match):
        decode(data)


def test_a_beacon_range_may_read_below_zero():
    """Gaussian range noise is not clipped (docs/protocol.md 4.15): the filter sees what it models."""
    assert decode(BeaconsMsg(0, 1, 0.0, ((0, -0.2, 0.1),)).encode()).observations == ((0, -0.2, 0.1),)
