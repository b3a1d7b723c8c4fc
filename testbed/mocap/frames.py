"""The mocap frame and its transform to the arena frame (SPEC §2).

Arena frame: origin at one corner of the covered square, x and y along its sides, z up,
yaw counter-clockwise from +x. Mocap frame: origin at the arena centre by default.

The transform is a planar rigid motion with an optional reflection of the mocap y axis::

    p_arena   = R(rotation) · S · p_mocap + offset,      S = diag(1, -1 if flip_y else 1)
    yaw_arena = rotation + s · yaw_mocap,                 s = -1 if flip_y else 1

Choice of default (documented here because the thesis does something else): the thesis code
maps OptiTrack to arena coordinates with ``x + 2.5`` and ``-y + 2.5`` because its OptiTrack
ground-plane tool "sets [y] opposite of what I want" (Appendix A). That flip belongs to the real
OptiTrack calibration of that lab; our simulated mocap defines its own right-handed frame, so
the default is a plain translation by (2.5, 2.5) m with no flip. ``MocapTransform.thesis()``
gives the flipped variant. With a flip the yaw is reflected too (``s = -1``), which is what a
reflection does to a heading; the thesis code kept the OptiTrack yaw unchanged, which is only
consistent if that yaw was itself reported clockwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

TWO_PI = 2.0 * math.pi


def wrap_angle(angle_rad: np.ndarray | float) -> np.ndarray | float:
    """Wrap angles to (−π, π] (radians); arrays keep their shape, NaN stays NaN."""
    a = np.asarray(angle_rad, dtype=float)
    # -((-a + π) mod 2π) + π maps onto (−π, π]: the mod puts −π on the open end.
    wrapped = np.pi - np.mod(np.pi - a, TWO_PI)
    if np.ndim(wrapped) == 0:
        return float(wrapped)
    return wrapped


@dataclass(frozen=True)
class MocapTransform:
    """Mocap ↔ arena transform.

    offset_m: position of the mocap origin in the arena frame, (x, y) in metres.
    rotation_rad: angle from the arena x axis to the (possibly reflected) mocap x axis.
    flip_y: reflect the mocap y axis (and with it the yaw) before rotating.
    """

    offset_m: tuple[float, float] = (2.5, 2.5)
    rotation_rad: float = 0.0
    flip_y: bool = False

    def __post_init__(self) -> None:
        if len(self.offset_m) != 2 or not all(math.isfinite(v) for v in self.offset_m):
            raise ValueError(f"MocapTransform: offset_m must be two finite numbers, got {self.offset_m!r}")
        if not math.isfinite(self.rotation_rad):
            raise ValueError(f"MocapTransform: rotation_rad must be finite, got {self.rotation_rad!r}")

    @classmethod
    def centred(cls, arena_side_m: float = 5.0) -> "MocapTransform":
        """Mocap origin at the centre of a square arena of the given side (metres), no flip."""
        return cls(offset_m=(arena_side_m / 2.0, arena_side_m / 2.0))

    @classmethod
    def thesis(cls) -> "MocapTransform":
        """The thesis lab's mapping: shift by +2.5 m and flip y (yaw reflected with it)."""
        return cls(offset_m=(2.5, 2.5), flip_y=True)

    def to_json(self) -> dict:
        """As endpoints.json's "mocap_to_arena" carries it."""
        return {"offset_m": [float(v) for v in self.offset_m], "rotation_rad": float(self.rotation_rad),
                "flip_y": bool(self.flip_y)}

    @property
    def _sign(self) -> float:
        return -1.0 if self.flip_y else 1.0

    def _matrix(self) -> np.ndarray:
        """2×2 linear part R · S."""
        c, s = math.cos(self.rotation_rad), math.sin(self.rotation_rad)
        return np.array([[c, -s], [s, c]]) @ np.diag([1.0, self._sign])

    # Every mocap frame and every agent tick transforms poses: build the matrices once.
    @cached_property
    def _to_arena_T(self) -> np.ndarray:
        return self._matrix().T

    @cached_property
    def _to_mocap_T(self) -> np.ndarray:
        # (R S)^-1 = S R^T since S is its own inverse and R is orthogonal.
        return np.linalg.inv(self._matrix()).T

    @cached_property
    def _offset(self) -> np.ndarray:
        return np.asarray(self.offset_m, dtype=float)

    def to_arena(self, poses_mocap: np.ndarray) -> np.ndarray:
        """Mocap → arena. poses_mocap: (3,) or (N, 3) [x_m, y_m, yaw_rad]; same shape out.

        Yaw is wrapped to (−π, π]; NaN rows (untracked) stay NaN.
        """
        p = np.asarray(poses_mocap, dtype=float)
        q = np.atleast_2d(p)
        _check_poses(q, "to_arena")
        out = np.empty_like(q)
        out[:, :2] = q[:, :2] @ self._to_arena_T + self._offset
        out[:, 2] = wrap_angle(self.rotation_rad + self._sign * q[:, 2])
        return out.reshape(p.shape)

    def to_mocap(self, poses_arena: np.ndarray) -> np.ndarray:
        """Arena → mocap, the inverse of ``to_arena``; (3,) or (N, 3) [x_m, y_m, yaw_rad]."""
        p = np.asarray(poses_arena, dtype=float)
        q = np.atleast_2d(p)
        _check_poses(q, "to_mocap")
        out = np.empty_like(q)
        out[:, :2] = (q[:, :2] - self._offset) @ self._to_mocap_T
        out[:, 2] = wrap_angle(self._sign * (q[:, 2] - self.rotation_rad))
        return out.reshape(p.shape)


def _check_poses(q: np.ndarray, who: str) -> None:
    if q.ndim != 2 or q.shape[1] != 3:
        raise ValueError(f"MocapTransform.{who}: poses must have shape (3,) or (N, 3), got {q.shape}")
