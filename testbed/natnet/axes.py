"""Planar mocap poses <-> NatNet rigid-body position and quaternion (docs/protocol.md 8.6).

The testbed's mocap frame is right-handed with z up (the floor is its x-y plane, yaw counter-
clockwise about z). Motive streams Y-up by default: its ground plane is x-z, and the right-
handed Y-up frame with the same x and up axis has ``Z = -y``. So, for a planar pose
(x, y, yaw) at height h, with s the unit scale (1 for metres, 1000 for millimetres)::

    up_axis 'y':  position = s * (x, h, -y),  quaternion = (0, sin(yaw/2), 0, cos(yaw/2))
    up_axis 'z':  position = s * (x, y, h),   quaternion = (0, 0, sin(yaw/2), cos(yaw/2))

(quaternions as NatNet orders them, qx, qy, qz, qw). Going back, the heading of a body that may
also tilt (a real robot on a ramp) is the angle of its rotated x axis in the ground plane.
"""

from __future__ import annotations

import math

UP_AXES = ("y", "z")
UNITS_SCALE = {"m": 1.0, "mm": 1000.0}


def _check(up_axis: str, units: str) -> float:
    if up_axis not in UP_AXES:
        raise ValueError(f"NatNet axes: up_axis must be one of {UP_AXES}, got {up_axis!r}")
    if units not in UNITS_SCALE:
        raise ValueError(f"NatNet axes: units must be one of {tuple(UNITS_SCALE)}, got {units!r}")
    return UNITS_SCALE[units]


def to_natnet(x_m: float, y_m: float, yaw_rad: float, height_m: float, up_axis: str = "y",
              units: str = "m") -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    """(position, quaternion) of a planar pose in the mocap frame."""
    s = _check(up_axis, units)
    sh, ch = math.sin(yaw_rad / 2.0), math.cos(yaw_rad / 2.0)
    if up_axis == "y":
        return (s * x_m, s * height_m, -s * y_m), (0.0, sh, 0.0, ch)
    return (s * x_m, s * y_m, s * height_m), (0.0, 0.0, sh, ch)


def from_natnet(position, quaternion, up_axis: str = "y", units: str = "m") -> tuple[float, float, float]:
    """(x_m, y_m, yaw_rad) in the mocap frame of a NatNet position and quaternion (qx, qy, qz, qw)."""
    s = _check(up_axis, units)
    qx, qy, qz, qw = (float(v) for v in quaternion)
    # First column of the rotation matrix: where the body's x axis points.
    r00 = 1.0 - 2.0 * (qy * qy + qz * qz)
    r10 = 2.0 * (qx * qy + qw * qz)
    r20 = 2.0 * (qx * qz - qw * qy)
    px, py, pz = (float(v) / s for v in position)
    if up_axis == "y":
        return px, -pz, math.atan2(-r20, r00)
    return px, py, math.atan2(r10, r00)
