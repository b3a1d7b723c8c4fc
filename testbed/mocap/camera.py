"""A geometric overhead camera that tracks square fiducial plates (SPEC §4).

Each robot carries a square plate of side ``FiducialPlate.side_m`` on top, at height
``FiducialPlate.height_m`` above the floor, centred on the robot and with its first edge along
the robot's heading. The four corners are projected through an ideal pinhole camera
(``cv2.projectPoints``, no lens distortion), disturbed with Gaussian pixel noise and rounded to
the pixel grid, and the pose is recovered from those image corners. Accuracy and the tracking
volume therefore follow from the camera (resolution, field of view, height) instead of being set
as numbers.

Corners are labelled, as an ArUco marker's are (its bit pattern fixes which corner is which), so
the recovered yaw has no 90° ambiguity. Corner order, in the plate frame (x forward, y left, m)::

    0: (-s/2, +s/2)   1: (+s/2, +s/2)   2: (+s/2, -s/2)   3: (-s/2, -s/2)

which is the order ``cv2.SOLVEPNP_IPPE_SQUARE`` expects.

Pose recovery methods (``CameraConfig.method``):
- ``"plane"`` (default): the plate height is known, so each image corner's ray is intersected
  with the plane z = plate height (the plane-to-image homography, inverted in closed form), and
  a 2-D least-squares rigid fit (Procrustes) of the four floor points gives x, y, yaw. Exact
  without noise, vectorised over robots, and it uses the height constraint, so it is both faster
  and more accurate than a 6-DoF solve. See the measurements in the test module.
- ``"ippe_square"``: ``cv2.solvePnP(..., SOLVEPNP_IPPE_SQUARE)`` per robot, full 6-DoF, then the
  planar part is taken. Kept for comparison and for a tilted camera.

Frames: the camera lives in the mocap frame (origin at the arena centre, z up, floor at z = 0).
Camera axes: x along mocap +x, y along mocap −y, z (optical axis) straight down, so a
right-handed camera frame looks at the floor and image u grows with mocap x.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

METHODS = ("plane", "ippe_square")


@dataclass(frozen=True)
class FiducialPlate:
    """The square fiducial on top of a robot.

    side_m: edge length (m). The thesis robots are ~0.3 m across; 0.2 m fits on top.
    height_m: height of the plate above the floor (m).
    """

    side_m: float = 0.2
    height_m: float = 0.15

    def __post_init__(self) -> None:
        if not (self.side_m > 0.0 and math.isfinite(self.side_m)):
            raise ValueError(f"FiducialPlate: side_m must be positive, got {self.side_m!r}")
        if not (self.height_m >= 0.0 and math.isfinite(self.height_m)):
            raise ValueError(f"FiducialPlate: height_m must be >= 0, got {self.height_m!r}")

    def corners_local(self) -> np.ndarray:
        """(4, 3) corners in the plate frame (m), in the labelled order of the module doc."""
        h = self.side_m / 2.0
        return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])


@dataclass(frozen=True)
class CameraConfig:
    """Overhead camera parameters.

    Defaults: a 2048 × 2048 px camera with an 80° field of view (both axes, square pixels)
    4.0 m above the arena centre. At the default plate height (0.15 m) it sees a square of
    ±3.23 m about the centre, so the thesis's 5 m × 5 m arena (±2.5 m) is covered with a
    ~0.6 m margin for the plate to stay wholly in view; one pixel is ~3.2 mm on the plate.

    width_px, height_px: image size (pixels).
    hfov_deg: horizontal field of view (degrees); the vertical one follows from square pixels.
    height_m: height of the optical centre above the floor (m).
    position_xy_m: camera (x, y) in the mocap frame (m).
    pixel_noise_px: standard deviation of the Gaussian corner noise, per image axis (pixels).
    quantisation_px: corners are rounded to multiples of this (pixels) before the detection
        noise is added; 0 disables rounding.
    method: pose recovery, "plane" or "ippe_square" (see module doc).
    """

    width_px: int = 2048
    height_px: int = 2048
    hfov_deg: float = 80.0
    height_m: float = 4.0
    position_xy_m: tuple[float, float] = (0.0, 0.0)
    pixel_noise_px: float = 0.3
    quantisation_px: float = 1.0
    method: str = "plane"

    def __post_init__(self) -> None:
        if self.width_px < 2 or self.height_px < 2:
            raise ValueError(f"CameraConfig: image must be at least 2x2 px, got {self.width_px}x{self.height_px}")
        if not 0.0 < self.hfov_deg < 180.0:
            raise ValueError(f"CameraConfig: hfov_deg must be in (0, 180), got {self.hfov_deg!r}")
        if not self.height_m > 0.0:
            raise ValueError(f"CameraConfig: height_m must be positive, got {self.height_m!r}")
        if self.pixel_noise_px < 0.0 or self.quantisation_px < 0.0:
            raise ValueError(
                f"CameraConfig: pixel_noise_px and quantisation_px must be >= 0, got "
                f"{self.pixel_noise_px!r}, {self.quantisation_px!r}"
            )
        if self.method not in METHODS:
            raise ValueError(f"CameraConfig: method must be one of {METHODS}, got {self.method!r}")


@dataclass
class OverheadCamera:
    """Pinhole camera above the arena looking straight down; see the module doc.

    Poses in and out are in the mocap frame: [x_m, y_m, yaw_rad], shape (N, 3).
    """

    config: CameraConfig = field(default_factory=CameraConfig)
    plate: FiducialPlate = field(default_factory=FiducialPlate)

    def __post_init__(self) -> None:
        c = self.config
        if self.plate.height_m >= c.height_m:
            raise ValueError(
                f"OverheadCamera: plate height {self.plate.height_m} m must be below the camera ({c.height_m} m)"
            )
        f = (c.width_px / 2.0) / math.tan(math.radians(c.hfov_deg) / 2.0)
        # OpenCV's pixel centres are at integers, so the image spans [-0.5, W-0.5].
        self.camera_matrix = np.array(
            [[f, 0.0, (c.width_px - 1) / 2.0], [0.0, f, (c.height_px - 1) / 2.0], [0.0, 0.0, 1.0]]
        )
        self._k_inv = np.linalg.inv(self.camera_matrix)
        self.rotation_world_to_camera = np.diag([1.0, -1.0, -1.0])
        self.position_m = np.array([c.position_xy_m[0], c.position_xy_m[1], c.height_m])
        self.rvec, _ = cv2.Rodrigues(self.rotation_world_to_camera)
        self.tvec = -self.rotation_world_to_camera @ self.position_m
        self._dist = np.zeros(5)
        self._corners_local = self.plate.corners_local()

    @property
    def focal_px(self) -> float:
        """Focal length (pixels)."""
        return float(self.camera_matrix[0, 0])

    @property
    def metres_per_pixel(self) -> float:
        """Size of one pixel on the plate plane (m/px)."""
        return (self.config.height_m - self.plate.height_m) / self.focal_px

    def tracking_area_m(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of plate-plane points inside the image (m, mocap frame).

        A robot is tracked when its whole plate lies inside this rectangle.
        """
        c = self.config
        k = self.metres_per_pixel
        cx, cy = self.camera_matrix[0, 2], self.camera_matrix[1, 2]
        x0, y0 = c.position_xy_m
        # u grows with x, v grows with −y (camera y = −world y).
        return (x0 - cx * k, x0 + (c.width_px - 1 - cx) * k, y0 - (c.height_px - 1 - cy) * k, y0 + cy * k)

    def plate_corners(self, poses: np.ndarray) -> np.ndarray:
        """(N, 4, 3) plate corners in the mocap frame (m) for poses (N, 3)."""
        p = _as_poses(poses)
        c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
        lx, ly = self._corners_local[:, 0], self._corners_local[:, 1]
        out = np.empty((p.shape[0], 4, 3))
        out[:, :, 0] = p[:, None, 0] + c[:, None] * lx - s[:, None] * ly
        out[:, :, 1] = p[:, None, 1] + s[:, None] * lx + c[:, None] * ly
        out[:, :, 2] = self.plate.height_m
        return out

    def project(self, poses: np.ndarray) -> np.ndarray:
        """(N, 4, 2) exact image coordinates (pixels: u right, v down) of each plate's corners."""
        corners = self.plate_corners(poses).reshape(-1, 3)
        if corners.shape[0] == 0:
            return np.empty((0, 4, 2))
        uv, _ = cv2.projectPoints(corners, self.rvec, self.tvec, self.camera_matrix, self._dist)
        return uv.reshape(-1, 4, 2)

    def measure_corners(self, poses: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Quantised, then noisy corners, and visibility.

        Returns corners (N, 4, 2) in pixels and visible (N,) bool: True when all four corners
        fall inside the image (a partly visible plate is not tracked, as with a real marker).
        NaN input poses give invisible rows.
        """
        c = self.config
        uv = self.project(poses)
        # The image samples the plate on the pixel grid, then the corner detector estimates each
        # corner to sub-pixel precision with its own noise: rounding first keeps the grid's
        # systematic error, and the noise after it keeps the output continuous, as a real
        # camera's is (rounding last would report the same corners frame after frame, and a
        # robot standing on a mocap axis at exactly 0.0, which the thesis receiver discards).
        if c.quantisation_px > 0.0:
            uv = np.round(uv / c.quantisation_px) * c.quantisation_px
        if c.pixel_noise_px > 0.0:
            uv = uv + rng.normal(0.0, c.pixel_noise_px, size=uv.shape)
        with np.errstate(invalid="ignore"):
            inside = (
                (uv[..., 0] >= 0.0)
                & (uv[..., 0] <= c.width_px - 1)
                & (uv[..., 1] >= 0.0)
                & (uv[..., 1] <= c.height_px - 1)
            )
        return uv, inside.all(axis=1)

    def recover(self, corners_px: np.ndarray) -> np.ndarray:
        """Poses (N, 3) [x_m, y_m, yaw_rad] in the mocap frame from image corners (N, 4, 2).

        No visibility check: see ``observe`` for that.
        """
        uv = np.asarray(corners_px, dtype=float)
        if uv.ndim != 3 or uv.shape[1:] != (4, 2):
            raise ValueError(f"OverheadCamera.recover: corners must have shape (N, 4, 2), got {uv.shape}")
        if self.config.method == "plane":
            return self._recover_plane(uv)
        return np.array([self._recover_ippe(q) for q in uv]).reshape(-1, 3)

    def observe(self, poses: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Measured poses (N, 3) in the mocap frame; NaN rows for robots not wholly in view."""
        uv, visible = self.measure_corners(poses, rng)
        out = np.full((uv.shape[0], 3), np.nan)
        if visible.any():
            out[visible] = self.recover(uv[visible])
        return out

    def measure(self, pose: np.ndarray, rng: np.random.Generator) -> tuple[float, float, float] | None:
        """One robot: (x_m, y_m, yaw_rad) in the mocap frame, or None when untracked."""
        row = self.observe(np.asarray(pose, dtype=float).reshape(1, 3), rng)[0]
        if np.isnan(row).any():
            return None
        return float(row[0]), float(row[1]), float(row[2])

    def _recover_plane(self, uv: np.ndarray) -> np.ndarray:
        n = uv.shape[0]
        pix = np.concatenate([uv.reshape(-1, 2), np.ones((n * 4, 1))], axis=1)
        rays_world = pix @ self._k_inv.T @ self.rotation_world_to_camera  # R^T d for each row d
        scale = (self.plate.height_m - self.position_m[2]) / rays_world[:, 2]
        floor = (self.position_m[:2] + scale[:, None] * rays_world[:, :2]).reshape(n, 4, 2)
        centre = floor.mean(axis=1)
        rel = floor - centre[:, None, :]
        model = self._corners_local[:, :2]  # already centred
        # Least-squares rotation between the model square and the measured one (2-D Procrustes).
        cross = (model[None, :, 0] * rel[..., 1] - model[None, :, 1] * rel[..., 0]).sum(axis=1)
        dot = (model[None, :, 0] * rel[..., 0] + model[None, :, 1] * rel[..., 1]).sum(axis=1)
        return np.column_stack([centre, np.arctan2(cross, dot)])

    def _recover_ippe(self, uv: np.ndarray) -> np.ndarray:
        ok, rvec, tvec = cv2.solvePnP(
            self._corners_local, uv.reshape(4, 1, 2), self.camera_matrix, self._dist,
            flags=cv2.SOLVEPNP_IPPE_SQUARE,
        )
        if not ok:
            return np.full(3, np.nan)
        r_cp, _ = cv2.Rodrigues(rvec)
        r_wp = self.rotation_world_to_camera.T @ r_cp
        t_wp = self.position_m + self.rotation_world_to_camera.T @ tvec.ravel()
        return np.array([t_wp[0], t_wp[1], math.atan2(r_wp[1, 0], r_wp[0, 0])])


def _as_poses(poses: np.ndarray) -> np.ndarray:
    p = np.asarray(poses, dtype=float)
    if p.ndim == 1:
        p = p.reshape(1, -1)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"OverheadCamera: poses must have shape (N, 3) [x_m, y_m, yaw_rad], got {np.shape(poses)}")
    return p
