"""The mocap pipeline without transport: truth in, per-robot packets out (SPEC §4).

``MocapSystem.step`` is called once per camera frame (100 Hz by default) with the true poses in
the arena frame. It converts them to the mocap frame, measures them with the overhead camera,
applies the faults and returns what the mocap process should send this frame, one datagram per
receiving robot, in the thesis packet format. The caller owns the clock and the sockets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from testbed.mocap.camera import OverheadCamera
from testbed.mocap.faults import FaultConfig, MocapFaults
from testbed.mocap.frames import MocapTransform
from testbed.mocap.packet import encode


@dataclass(frozen=True)
class MocapFrame:
    """One measured camera frame.

    frame: camera frame number (0, 1, 2, … one per camera period, also across lost frames).
    capture_t_s: sim time the frame was captured (s).
    poses: (N, 3) [x_m, y_m, yaw_rad] in the mocap frame, NaN rows for untracked trackables.
    """

    frame: int
    capture_t_s: float
    poses: np.ndarray


@dataclass(frozen=True)
class Publication:
    """What to send at one camera frame: the (possibly delayed) frame and each receiver's bytes."""

    publish_t_s: float
    frame: MocapFrame
    datagrams: dict[int, bytes]


@dataclass
class MocapSystem:
    """Camera + faults + codec for ``n_trackables`` robots (trackable id = robot index).

    rate_hz: camera frame rate (Hz); ``step`` must be called once per frame, in order.
    rng: the only random source (camera noise and faults draw from it in a fixed order).
    """

    n_trackables: int
    rng: np.random.Generator
    camera: OverheadCamera = field(default_factory=OverheadCamera)
    transform: MocapTransform = field(default_factory=MocapTransform)
    faults: FaultConfig = field(default_factory=FaultConfig)
    rate_hz: float = 100.0
    next_frame: int = 0

    def __post_init__(self) -> None:
        if self.n_trackables < 1:
            raise ValueError(f"MocapSystem: n_trackables must be >= 1, got {self.n_trackables!r}")
        if not (self.rate_hz > 0.0 and math.isfinite(self.rate_hz)):
            raise ValueError(f"MocapSystem: rate_hz must be positive, got {self.rate_hz!r}")
        self.fault_state = MocapFaults(self.faults, self.rng)

    def frame_time_s(self, frame: int) -> float:
        """Capture time of camera frame ``frame`` (s)."""
        return frame / self.rate_hz

    def capture(self, truth_arena: np.ndarray) -> MocapFrame | None:
        """Measure the next camera frame from true poses (N, 3) in the arena frame.

        Returns None when the whole frame is lost (dropout). Advances the frame counter.
        """
        truth = np.asarray(truth_arena, dtype=float)
        if truth.shape != (self.n_trackables, 3):
            raise ValueError(
                f"MocapSystem.capture: truth must have shape ({self.n_trackables}, 3), got {truth.shape}"
            )
        frame = self.next_frame
        self.next_frame += 1
        measured = np.array(self.camera.observe(self.transform.to_mocap(truth), self.rng), dtype=float)
        self.fault_state.corrupt(self.frame_time_s(frame), measured)
        kept = self.fault_state.apply_dropout(measured)
        if kept is None:
            return None
        kept.setflags(write=False)
        return MocapFrame(frame=frame, capture_t_s=self.frame_time_s(frame), poses=kept)

    def step(self, truth_arena: np.ndarray, receivers: list[int] | None = None) -> Publication | None:
        """Capture one frame and return what to publish now, or None when nothing is sent.

        receivers: robot ids that get a datagram (default: every trackable), each packet
        carrying that robot's id in its last field.
        """
        publish_t = self.frame_time_s(self.next_frame)
        captured = self.capture(truth_arena)
        due = self.fault_state.delay(captured)
        if due is None:
            return None
        if self.fault_state.stalled(publish_t):
            self.fault_state.note_stalled()
            return None
        ids = list(range(self.n_trackables)) if receivers is None else receivers
        datagrams = {
            rid: encode(due.poses, due.frame, rid) for rid in ids if self.fault_state.delivers(rid, publish_t)
        }
        return Publication(publish_t_s=publish_t, frame=due, datagrams=datagrams)
