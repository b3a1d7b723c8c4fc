"""The thesis mocap packet (SPEC §4): one datagram per robot per camera frame.

Layout: a little-endian float32 array of length 3N + 2, N = number of trackables::

    [x_0, y_0, yaw_0, x_1, y_1, yaw_1, …, x_{N-1}, y_{N-1}, yaw_{N-1}, frame, receiver_id]

x, y in metres and yaw in degrees in (−180, 180], all in the mocap frame; an untracked trackable
is NaN in all three fields (the canonical quiet NaN, bytes ``00 00 c0 7f``). ``frame`` counts
camera frames; ``receiver_id`` is the trackable id of the robot the datagram is addressed to
(the thesis robots learn their own id from the first packet).

float32 holds integers exactly up to 2**24, so the frame number is exact for 16 777 216 frames
(46.6 hours at 100 Hz); ``encode`` refuses larger numbers rather than round them.

Example (2 trackables, frame 7, addressed to robot 1; trackable 0 at (1.0 m, −0.5 m, 90°),
trackable 1 untracked): the test ``test_mocap_packet.py::test_byte_level_example`` pins it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

_DTYPE = np.dtype("<f4")
MAX_FRAME = 2**24  # largest integer float32 represents with all its neighbours


class PacketError(ValueError):
    """A datagram that is not a well-formed thesis mocap packet (receivers count and drop it)."""


@dataclass(frozen=True)
class MocapPacket:
    """A decoded packet.

    poses: (N, 3) read-only float64 [x_m, y_m, yaw_rad] in the mocap frame; NaN rows untracked.
    yaw_deg: (N,) read-only, the yaw as sent (degrees), for the thesis's non-zero rule.
    frame: camera frame number.
    receiver_id: trackable id of the robot this datagram is addressed to.
    """

    poses: np.ndarray
    yaw_deg: np.ndarray
    frame: int
    receiver_id: int

    @property
    def n_trackables(self) -> int:
        return int(self.poses.shape[0])

    def usable(self) -> np.ndarray:
        """(N,) bool: the thesis receiver's rule, see ``usable_entries``."""
        return usable_entries(self)

    def own_pose(self) -> np.ndarray | None:
        """The receiver's own entry (3,) [x_m, y_m, yaw_rad], or None when it is not usable."""
        if not self.usable()[self.receiver_id]:
            return None
        return self.poses[self.receiver_id].copy()


def packet_size_bytes(n_trackables: int) -> int:
    """Datagram size for N trackables: 4 · (3N + 2) bytes."""
    return 4 * (3 * n_trackables + 2)


def encode(poses: np.ndarray, frame: int, receiver_id: int) -> bytes:
    """Encode one frame for one receiver.

    poses: (N, 3) [x_m, y_m, yaw_rad] in the mocap frame; a row with any NaN is sent untracked.
    frame: camera frame number, 0 <= frame <= 2**24.
    receiver_id: 0 <= receiver_id < N.
    """
    p = np.asarray(poses, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] < 1:
        raise ValueError(f"mocap packet encode: poses must have shape (N, 3) with N >= 1, got {p.shape}")
    n = p.shape[0]
    if int(frame) != frame or not 0 <= frame <= MAX_FRAME:
        raise ValueError(f"mocap packet encode: frame must be a whole number in [0, {MAX_FRAME}], got {frame!r}")
    if int(receiver_id) != receiver_id or not 0 <= receiver_id < n:
        raise ValueError(f"mocap packet encode: receiver_id must be in [0, {n}), got {receiver_id!r}")
    untracked = np.isnan(p).any(axis=1)
    if np.isinf(p).any():
        raise ValueError("mocap packet encode: poses must be finite or NaN (untracked), got inf")
    out = np.empty(3 * n + 2, dtype=_DTYPE)
    body = out[: 3 * n].reshape(n, 3)
    body[:, 0] = p[:, 0]
    body[:, 1] = p[:, 1]
    # Wrap to (−180, 180] after the float32 cast: a yaw just above −π can round to −180.
    yaw = np.degrees(p[:, 2]).astype(_DTYPE)
    yaw = (np.float32(180.0) - np.mod(np.float32(180.0) - yaw, np.float32(360.0))).astype(_DTYPE)
    body[:, 2] = yaw
    # Canonical quiet NaN in all three fields, whatever NaN (sign, payload) came in.
    body[untracked] = np.float32(np.nan)
    out[3 * n] = frame
    out[3 * n + 1] = receiver_id
    return out.tobytes()


def decode(data: bytes, n_trackables: int | None = None) -> MocapPacket:
    """Decode one datagram; raises ``PacketError`` for anything malformed.

    n_trackables: expected N; None accepts any N implied by the length.
    Checks: length a multiple of 4 giving 3N + 2 floats with N >= 1 (and = n_trackables when
    given); frame and receiver id finite whole numbers, frame >= 0, 0 <= receiver_id < N; each
    entry all-NaN (untracked) or all finite; |yaw| <= 180°.
    """
    if len(data) % 4 != 0:
        raise PacketError(f"mocap packet: length {len(data)} bytes is not a multiple of 4")
    n_floats = len(data) // 4
    if n_floats < 5 or (n_floats - 2) % 3 != 0:
        raise PacketError(f"mocap packet: {n_floats} floats is not 3N + 2 with N >= 1")
    n = (n_floats - 2) // 3
    if n_trackables is not None and n != n_trackables:
        raise PacketError(f"mocap packet: {n} trackables, expected {n_trackables} ({len(data)} bytes)")
    raw = np.frombuffer(data, dtype=_DTYPE).astype(float)
    frame_f, rid_f = raw[3 * n], raw[3 * n + 1]
    if not math.isfinite(frame_f) or frame_f != math.floor(frame_f) or frame_f < 0:
        raise PacketError(f"mocap packet: frame number must be a whole number >= 0, got {frame_f!r}")
    if not math.isfinite(rid_f) or rid_f != math.floor(rid_f) or not 0 <= rid_f < n:
        raise PacketError(f"mocap packet: receiver id must be a whole number in [0, {n}), got {rid_f!r}")
    body = raw[: 3 * n].reshape(n, 3)
    nan = np.isnan(body)
    partial = nan.any(axis=1) & ~nan.all(axis=1)
    if partial.any():
        raise PacketError(f"mocap packet: trackable(s) {np.flatnonzero(partial).tolist()} are partly NaN")
    if np.isinf(body).any():
        raise PacketError("mocap packet: infinite field")
    with np.errstate(invalid="ignore"):
        bad_yaw = np.abs(body[:, 2]) > 180.0
    if bad_yaw.any():
        raise PacketError(f"mocap packet: yaw outside [-180, 180] degrees: {body[bad_yaw, 2].tolist()}")
    yaw_deg = body[:, 2].copy()
    poses = body.copy()
    poses[:, 2] = np.radians(yaw_deg)
    poses.setflags(write=False)
    yaw_deg.setflags(write=False)
    return MocapPacket(poses=poses, yaw_deg=yaw_deg, frame=int(frame_f), receiver_id=int(rid_f))


def usable_entries(packet: MocapPacket) -> np.ndarray:
    """(N,) bool: which entries a thesis receiver keeps.

    The thesis receiver (Appendix A) keeps an entry only if x is not NaN *and* x, y and yaw are
    all non-zero (as sent: yaw in degrees); anything else is discarded. The non-zero test guards
    against an all-zero entry from a streaming program that has not seen the body yet, but it also
    drops a genuine pose that is exactly 0.0 in any field, e.g. a noise-free mocap reporting a
    robot at yaw 0 or on the mocap x axis. With camera noise an exact zero has negligible
    probability; with noise switched off, keep robots off the axes of the mocap frame.
    """
    x, y = packet.poses[:, 0], packet.poses[:, 1]
    with np.errstate(invalid="ignore"):
        return ~np.isnan(x) & (x != 0.0) & (y != 0.0) & (packet.yaw_deg != 0.0)
