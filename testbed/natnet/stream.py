"""What the simulated Motive streams, without sockets: model definitions and one NatNet frame per
published mocap frame (docs/protocol.md 8.6).

Robot ``i`` is rigid body id ``i + 1`` (Motive numbers streaming ids from 1) named by its robot
id. A robot the camera did not see in a frame (NaN row: out of view, a trackable dropout) is
sent with tracking valid 0, position 0 and the identity quaternion, as Motive sends a body it
lost; a frame the mocap did not publish (a frame dropout, a stall) is not streamed at all, so
a NatNet client sees the same gaps in the frame numbers as the thesis stream's receivers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .axes import to_natnet
from .packets import Frame, RigidBodyDef, RigidBodyPose

CLOCK_HZ = 1_000_000_000  # the frame's uint64 stamps count nanoseconds of sim time


def body_id(index: int) -> int:
    """Streaming id of robot ``index``."""
    return index + 1


def mean_marker_error_m(pixel_noise_px: float, quantisation_px: float, metres_per_pixel: float) -> float:
    """The camera model's expected corner ("marker") position error [m]: per image axis the
    detection noise and the rounding to the pixel grid (uniform, variance q^2 / 12), and the mean
    length of such a 2-D Gaussian error (Rayleigh: sigma * sqrt(pi / 2))."""
    sigma_px = math.sqrt(pixel_noise_px**2 + quantisation_px**2 / 12.0)
    return sigma_px * metres_per_pixel * math.sqrt(math.pi / 2.0)


@dataclass(frozen=True)
class StreamConfig:
    """robot_ids: rigid body names in robot order; height_m: the rigid bodies' height (the
    fiducial plate's); mean_error_m: what each tracked body reports as mean marker error;
    up_axis 'y' (Motive's default) or 'z'; units 'm' (Motive's default) or 'mm'."""

    robot_ids: tuple[str, ...]
    height_m: float
    mean_error_m: float
    up_axis: str = "y"
    units: str = "m"

    def model_defs(self) -> list[RigidBodyDef]:
        return [RigidBodyDef(body_id(i), rid) for i, rid in enumerate(self.robot_ids)]

    def frame(self, number: int, capture_t_s: float, publish_t_s: float, poses: np.ndarray) -> Frame:
        """The NatNet frame of mocap frame ``number`` (poses (N, 3) [x_m, y_m, yaw_rad] in the
        mocap frame, NaN rows untracked), captured and published at those sim times [s]."""
        p = np.asarray(poses, dtype=float)
        if p.shape != (len(self.robot_ids), 3):
            raise ValueError(f"NatNet stream: poses must have shape ({len(self.robot_ids)}, 3), got {p.shape}")
        bodies = []
        for i, (x, y, yaw) in enumerate(p):
            if math.isnan(x) or math.isnan(y) or math.isnan(yaw):
                bodies.append(RigidBodyPose(body_id(i), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), 0.0, False))
                continue
            pos, quat = to_natnet(x, y, yaw, self.height_m, self.up_axis, self.units)
            bodies.append(RigidBodyPose(body_id(i), pos, quat, self.mean_error_m, True))
        capture_ns = round(capture_t_s * CLOCK_HZ)
        return Frame(number, tuple(bodies), float(capture_t_s),
                     (capture_ns, capture_ns, round(publish_t_s * CLOCK_HZ)))
