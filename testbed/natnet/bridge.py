"""The bridge's core, without sockets: NatNet frames in, thesis mocap packets out (SPEC section 4).

The thesis lab's condensing script, done properly: each configured rigid body (by name, as
Motive's model definitions give it, or by streaming id) is one robot index; a frame's bodies are
turned from Motive's axes and units into a planar pose (``testbed.natnet.axes``), through the
configured transform (Motive's ground plane -> the frame the packets carry, identity by
default) and encoded as one thesis packet per robot, the NatNet frame number as the packet's.
A robot whose body is missing from the frame or not tracked is NaN (untracked).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..mocap.frames import MocapTransform
from ..mocap.packet import MAX_FRAME, encode
from .axes import from_natnet
from .packets import Frame, RigidBodyDef

IDENTITY = MocapTransform(offset_m=(0.0, 0.0))


@dataclass(frozen=True)
class BodyMap:
    """Which rigid body is robot ``index`` (0 ... N - 1): by ``name`` or by streaming ``id``."""

    index: int
    name: str | None = None
    id: int | None = None

    def __post_init__(self) -> None:
        if (self.name is None) == (self.id is None):
            raise ValueError(f"NatNet bridge: robot {self.index} needs exactly one of a body name or id, "
                             f"got name={self.name!r}, id={self.id!r}")


@dataclass(frozen=True)
class BridgeConfig:
    """bodies: one BodyMap per robot, indices 0 ... N - 1; up_axis and units: the stream's
    (Motive's defaults y and m); transform: from the stream's ground plane (x, y of the mocap
    frame as ``testbed.natnet.axes`` defines it) to the frame the packets carry."""

    bodies: tuple[BodyMap, ...]
    up_axis: str = "y"
    units: str = "m"
    transform: MocapTransform = field(default_factory=lambda: IDENTITY)

    def __post_init__(self) -> None:
        if sorted(b.index for b in self.bodies) != list(range(len(self.bodies))) or not self.bodies:
            raise ValueError(f"NatNet bridge: robot indices must be 0 ... N - 1 once each, got "
                             f"{[b.index for b in self.bodies]}")


#: A frame number this far below the last one means Motive restarted (one a little below is a
#: datagram overtaken on the network, passed on as it is).
RESTART_FRAMES = 1000


class Bridge:
    """Turns frames into packets; ``set_model`` (from NAT_MODELDEF) resolves the names."""

    def __init__(self, config: BridgeConfig):
        self.config = config
        self.n = len(config.bodies)
        self._by_id = {b.id: b.index for b in config.bodies if b.id is not None}
        self._names = {b.name: b.index for b in config.bodies if b.name is not None}
        self.resolved = dict(self._by_id)  # streaming id -> robot index
        self.frames = 0
        self.refused_frames = 0  # frame numbers a thesis packet cannot carry
        self.restarts = 0        # Motive's frame count started again (a restarted Motive)
        self._offset = 0         # added to Motive's frame numbers: see packets()
        self._last_out: int | None = None

    @property
    def needs_model(self) -> bool:
        """True while some body named in the config has not been found in a model definition."""
        return len(self.resolved) < self.n

    def set_model(self, defs: list[RigidBodyDef]) -> list[str]:
        """Take the model definitions; returns the configured names still not found."""
        resolved = dict(self._by_id)
        for d in defs:
            if d.name in self._names:
                resolved[d.id] = self._names[d.name]
        self.resolved = resolved
        found = {self.config.bodies[i].name for i in resolved.values()}
        return sorted(n for n in self._names if n not in found)

    def poses(self, frame: Frame) -> np.ndarray:
        """(N, 3) [x_m, y_m, yaw_rad] in the packets' frame, NaN rows for robots not tracked."""
        c = self.config
        out = np.full((self.n, 3), np.nan)
        for b in frame.bodies:
            i = self.resolved.get(b.id)
            if i is None or not b.valid:
                continue
            x, y, yaw = from_natnet(b.position, b.quaternion, c.up_axis, c.units)
            if math.isfinite(x) and math.isfinite(y) and math.isfinite(yaw):
                out[i] = (x, y, yaw)
        tracked = ~np.isnan(out).any(axis=1)
        if tracked.any():
            out[tracked] = c.transform.to_arena(out[tracked])
        return out

    def packets(self, frame: Frame) -> dict[int, bytes] | None:
        """One thesis packet per robot index (addressed to it), or None for a frame number a
        packet cannot carry (negative, or beyond float32's exact integers: 2**24). The packets'
        frame number is Motive's, plus an offset once Motive restarted (``restarts``), so that
        the numbers the agents see never go back."""
        if not 0 <= frame.frame <= MAX_FRAME:
            self.refused_frames += 1
            return None
        out = frame.frame + self._offset
        if self._last_out is not None and out < self._last_out - RESTART_FRAMES:
            # Motive counts again from a low number: the agents take only frames newer than the
            # last (docs/protocol.md 5.2), so the packets' numbers go on from where they were.
            self._offset += self._last_out + 1 - out
            out = self._last_out + 1
            self.restarts += 1
        if out > MAX_FRAME:
            self.refused_frames += 1
            return None
        self._last_out = out if self._last_out is None else max(self._last_out, out)
        poses = self.poses(frame)
        self.frames += 1
        return {i: encode(poses, out, i) for i in range(self.n)}
