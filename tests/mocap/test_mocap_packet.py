"""Thesis packet codec: bytes, round trip, malformed datagrams, the receiver's non-zero rule."""

import math
import struct

import numpy as np
import pytest

from testbed.mocap.packet import MAX_FRAME, PacketError, decode, encode, packet_size_bytes, usable_entries

# 2 trackables, frame 7, addressed to robot 1. Trackable 0 at (1.0 m, -0.5 m, 90 deg), trackable 1
# untracked. Eight little-endian float32: 1.0, -0.5, 90.0, NaN, NaN, NaN, 7.0, 1.0.
EXAMPLE_HEX = (
    "0000803f" "000000bf" "0000b442"
    "0000c07f" "0000c07f" "0000c07f"
    "0000e040" "0000803f"
)


def test_byte_level_example():
    poses = np.array([[1.0, -0.5, math.pi / 2], [np.nan, np.nan, np.nan]])
    data = encode(poses, frame=7, receiver_id=1)
    assert data == bytes.fromhex(EXAMPLE_HEX)
    assert len(data) == packet_size_bytes(2) == 32
    p = decode(bytes.fromhex(EXAMPLE_HEX))
    assert (p.frame, p.receiver_id, p.n_trackables) == (7, 1, 2)
    np.testing.assert_allclose(p.poses[0], [1.0, -0.5, math.pi / 2])
    assert np.isnan(p.poses[1]).all()


def test_layout_matches_struct():
    poses = np.array([[0.25, 1.5, -0.4], [-2.0, 0.125, 3.0], [0.5, 0.5, 0.5]])
    data = encode(poses, frame=123, receiver_id=2)
    vals = struct.unpack("<11f", data)
    assert vals[9:] == (123.0, 2.0)
    for k in range(3):
        assert vals[3 * k] == pytest.approx(poses[k, 0], abs=1e-6)
        assert vals[3 * k + 1] == pytest.approx(poses[k, 1], abs=1e-6)
        assert vals[3 * k + 2] == pytest.approx(math.degrees(poses[k, 2]), abs=1e-4)


def test_round_trip_random():
    rng = np.random.default_rng(8)
    for n in (1, 3, 10):
        poses = np.column_stack([rng.uniform(-3, 3, n), rng.uniform(-3, 3, n), rng.uniform(-10, 10, n)])
        poses[rng.random(n) < 0.3] = np.nan
        frame = int(rng.integers(0, MAX_FRAME))
        rid = int(rng.integers(0, n))
        p = decode(encode(poses, frame, rid), n_trackables=n)
        assert (p.frame, p.receiver_id) == (frame, rid)
        tracked = ~np.isnan(poses[:, 0])
        assert np.array_equal(~np.isnan(p.poses[:, 0]), tracked)
        np.testing.assert_allclose(p.poses[tracked, :2], poses[tracked, :2], atol=1e-6)
        dyaw = np.angle(np.exp(1j * (p.poses[tracked, 2] - poses[tracked, 2])))
        np.testing.assert_allclose(dyaw, 0.0, atol=1e-6)
        assert np.all(p.yaw_deg[tracked] > -180.0) and np.all(p.yaw_deg[tracked] <= 180.0)


@pytest.mark.parametrize("yaw", [math.pi, -math.pi, -math.pi + 1e-9, 3 * math.pi])
def test_yaw_half_open_range(yaw):
    p = decode(encode(np.array([[0.1, 0.2, yaw]]), 0, 0))
    assert p.yaw_deg[0] == pytest.approx(180.0, abs=1e-4)


def test_any_nan_makes_canonical_untracked():
    data = encode(np.array([[0.1, -np.nan, 0.3], [0.1, 0.2, 0.3]]), 0, 0)
    assert data[:12] == bytes.fromhex("0000c07f" * 3)


def _floats(*vals):
    return struct.pack(f"<{len(vals)}f", *vals)


NAN = float("nan")
INF = float("inf")


@pytest.mark.parametrize(
    "data, match",
    [
        (b"\x00" * 31, "multiple of 4"),
        (b"", "3N \\+ 2"),
        (_floats(1, 2, 3, 4), "3N \\+ 2"),
        (_floats(1, 2, 3, 4, 5, 6), "3N \\+ 2"),
        (_floats(1, 2, 3, NAN, 0), "frame number"),
        (_floats(1, 2, 3, -1, 0), "frame number"),
        (_floats(1, 2, 3, 2.5, 0), "frame number"),
        (_floats(1, 2, 3, 7, INF), "receiver id"),
        (_floats(1, 2, 3, 7, 1), "receiver id"),
        (_floats(1, 2, 3, 7, 0.5), "receiver id"),
        (_floats(1, NAN, 3, 7, 0), "partly NaN"),
        (_floats(1, INF, 3, 7, 0), "infinite"),
        (_floats(1, 2, 181, 7, 0), "yaw outside"),
    ],
)
def test_malformed_rejected(data, match):
    with pytest.raises(PacketError, match=match):
        decode(data)


def test_packet_error_is_value_error_and_length_checked():
    assert issubclass(PacketError, ValueError)
    with pytest.raises(PacketError, match="expected 3"):
        decode(encode(np.zeros((2, 3)) + 0.1, 0, 0), n_trackables=3)


def test_encode_rejects_bad_arguments():
    good = np.full((2, 3), 0.5)
    with pytest.raises(ValueError, match="receiver_id"):
        encode(good, 0, 2)
    with pytest.raises(ValueError, match="frame"):
        encode(good, MAX_FRAME + 1, 0)
    with pytest.raises(ValueError, match="frame"):
        encode(good, 1.5, 0)
    with pytest.raises(ValueError, match="inf"):
        encode(np.array([[0.1, np.inf, 0.0]]), 0, 0)
    with pytest.raises(ValueError, match="shape"):
        encode(np.zeros((2, 2)), 0, 0)


def test_thesis_nonzero_rule():
    poses = np.array([
        [0.5, 0.5, 0.5],       # kept
        [0.0, 0.5, 0.5],       # x exactly zero: discarded
        [0.5, 0.0, 0.5],       # y exactly zero: discarded
        [0.5, 0.5, 0.0],       # yaw exactly zero: discarded
        [np.nan, np.nan, np.nan],  # untracked: discarded
    ])
    p = decode(encode(poses, 3, 0))
    assert usable_entries(p).tolist() == [True, False, False, False, False]
    np.testing.assert_allclose(p.own_pose(), [0.5, 0.5, 0.5], atol=1e-6)
    assert decode(encode(poses, 3, 3)).own_pose() is None


def test_decoded_arrays_are_read_only():
    p = decode(bytes.fromhex(EXAMPLE_HEX))
    with pytest.raises(ValueError):
        p.poses[0, 0] = 2.0
