"""Mocap error model beyond the camera: dropout, latency, link faults, stalls (SPEC §4).

The pipeline for one camera frame k captured at time t_k (see ``testbed.mocap.system``):

1. dropout: with ``frame_dropout_prob`` the whole frame is lost; otherwise each trackable is
   independently reported untracked (NaN) with ``trackable_dropout_prob`` (marker occlusion);
2. latency: the frame is published ``latency_frames`` frames later (a delay line);
3. stall: a frame whose publication time falls in a stall window is not published at all (the
   stream is silent; frames captured meanwhile are lost, not buffered, as when the streaming
   program hangs), and the frame counter keeps counting camera frames, so receivers see a gap;
4. corruption (deterministic, for tests of the receivers): between ``start_s`` and ``end_s`` of
   capture time a robot's pose is replaced by a fixed outlier (a reflection, a bad solve), two
   robots' poses are swapped (a marker swap), or every pose is offset (the mocap origin moved);
5. per receiver: a link fault (from ``start_s`` robot k gets nothing: the thesis's Experiment 5,
   where robot 2's link to the OptiTrack broadcaster broke) or a random packet loss
   (``packet_loss_prob``) withholds that robot's datagram.

All randomness comes from the ``numpy.random.Generator`` given to ``MocapFaults``, drawn in a
fixed order per frame, so a run is reproducible from its seed.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class LinkFault:
    """From ``start_s`` until ``end_s`` (s, sim time; default: for ever) ``robot_id`` gets no packets."""

    robot_id: int
    start_s: float
    end_s: float = math.inf

    def __post_init__(self) -> None:
        if self.robot_id < 0:
            raise ValueError(f"LinkFault: robot_id must be >= 0, got {self.robot_id!r}")
        if not self.end_s > self.start_s:
            raise ValueError(f"LinkFault: end_s ({self.end_s}) must be after start_s ({self.start_s})")

    def active(self, t_s: float) -> bool:
        return self.start_s <= t_s < self.end_s


@dataclass(frozen=True)
class StallWindow:
    """The whole stream is silent for ``start_s <= t < end_s`` (s, sim time)."""

    start_s: float
    end_s: float

    def __post_init__(self) -> None:
        if not self.end_s > self.start_s:
            raise ValueError(f"StallWindow: end_s ({self.end_s}) must be after start_s ({self.start_s})")

    def active(self, t_s: float) -> bool:
        return self.start_s <= t_s < self.end_s


@dataclass(frozen=True)
class Corruption:
    """Poses reported wrong for ``start_s <= t < end_s`` of capture time (s).

    kind ``outlier``: robot ``robots[0]`` reported at ``pose`` ([x_m, y_m, yaw_rad], mocap frame);
    ``swap``: robots ``robots[0]`` and ``robots[1]`` exchange poses; ``offset``: every tracked
    pose shifted by ``offset_m`` ([dx, dy], mocap frame).
    """

    kind: str
    start_s: float
    end_s: float
    robots: tuple[int, ...] = ()
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    offset_m: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        need = {"outlier": 1, "swap": 2, "offset": 0}
        if self.kind not in need:
            raise ValueError(f"Corruption: kind must be one of {sorted(need)}, got {self.kind!r}")
        if len(self.robots) != need[self.kind] or any(r < 0 for r in self.robots):
            raise ValueError(f"Corruption: a {self.kind} names {need[self.kind]} robot(s), got {self.robots!r}")
        if not self.end_s > self.start_s:
            raise ValueError(f"Corruption: end_s ({self.end_s}) must be after start_s ({self.start_s})")

    def apply(self, t_s: float, poses: np.ndarray) -> None:
        """Corrupt ``poses`` (N, 3, mocap frame) in place when active at capture time ``t_s``."""
        if not self.start_s <= t_s < self.end_s:
            return
        if self.kind == "outlier":
            poses[self.robots[0]] = self.pose
        elif self.kind == "swap":
            a, b = self.robots
            poses[[a, b]] = poses[[b, a]]
        else:
            poses[:, :2] += self.offset_m  # NaN rows stay NaN


@dataclass(frozen=True)
class FaultConfig:
    """Mocap fault parameters; all default to a perfect stream.

    latency_frames: publication delay, whole frames (thesis: ≤ 1 frame, 10 ms at 100 Hz).
    frame_dropout_prob: probability a whole frame is lost.
    trackable_dropout_prob: probability one trackable is untracked in one frame.
    packet_loss_prob: probability one receiver's datagram of one frame is lost.
    link_faults: per-robot broken links.
    stalls: whole-stream stall windows.
    corruptions: windows of wrong poses (outliers, swaps, origin offsets).
    """

    latency_frames: int = 0
    frame_dropout_prob: float = 0.0
    trackable_dropout_prob: float = 0.0
    packet_loss_prob: float = 0.0
    link_faults: tuple[LinkFault, ...] = ()
    stalls: tuple[StallWindow, ...] = ()
    corruptions: tuple[Corruption, ...] = ()

    def __post_init__(self) -> None:
        if int(self.latency_frames) != self.latency_frames or self.latency_frames < 0:
            raise ValueError(f"FaultConfig: latency_frames must be a whole number >= 0, got {self.latency_frames!r}")
        for name in ("frame_dropout_prob", "trackable_dropout_prob", "packet_loss_prob"):
            p = getattr(self, name)
            if not 0.0 <= p <= 1.0:
                raise ValueError(f"FaultConfig: {name} must be in [0, 1], got {p!r}")


@dataclass
class MocapFaults:
    """Stateful fault injector (the delay line lives here). One per mocap stream.

    Statistics (counts since construction): ``frames_dropped``, ``trackables_dropped``,
    ``frames_stalled``, ``packets_lost``, ``packets_blocked`` (link faults).
    """

    config: FaultConfig
    rng: np.random.Generator
    frames_dropped: int = 0
    trackables_dropped: int = 0
    frames_stalled: int = 0
    packets_lost: int = 0
    packets_blocked: int = 0
    _delay: deque = field(default_factory=deque, repr=False)

    def apply_dropout(self, poses: np.ndarray) -> np.ndarray | None:
        """Dropout on one captured frame. poses: (N, 3); returns a copy with NaN rows, or None
        when the whole frame is lost. Draws the same number of variates every frame."""
        c = self.config
        frame_u = self.rng.random()
        track_u = self.rng.random(poses.shape[0])
        if frame_u < c.frame_dropout_prob:
            self.frames_dropped += 1
            return None
        out = np.array(poses, dtype=float, copy=True)
        lost = track_u < c.trackable_dropout_prob
        # Count only trackables that were visible: losing an untracked one changes nothing.
        self.trackables_dropped += int((lost & ~np.isnan(out[:, 0])).sum())
        out[lost] = np.nan
        return out

    def corrupt(self, t_s: float, poses: np.ndarray) -> None:
        """Apply every corruption window active at capture time ``t_s`` to poses, in place."""
        for c in self.config.corruptions:
            c.apply(t_s, poses)

    def delay(self, item: object) -> object | None:
        """Delay line of ``latency_frames``: push this frame's item (or None for a lost frame),
        get the item captured ``latency_frames`` frames ago (None while the line fills)."""
        self._delay.append(item)
        if len(self._delay) > self.config.latency_frames:
            return self._delay.popleft()
        return None

    def stalled(self, t_s: float) -> bool:
        """True when publication at ``t_s`` falls in a stall window (counted when a frame is due)."""
        return any(w.active(t_s) for w in self.config.stalls)

    def note_stalled(self) -> None:
        self.frames_stalled += 1

    def delivers(self, receiver_id: int, t_s: float) -> bool:
        """Whether robot ``receiver_id`` gets its datagram published at ``t_s``.

        Draws one variate per call (so a link fault does not shift the random sequence of the
        other robots); call once per receiver per published frame, in a fixed receiver order.
        """
        u = self.rng.random()
        if any(f.robot_id == receiver_id and f.active(t_s) for f in self.config.link_faults):
            self.packets_blocked += 1
            return False
        if u < self.config.packet_loss_prob:
            self.packets_lost += 1
            return False
        return True
