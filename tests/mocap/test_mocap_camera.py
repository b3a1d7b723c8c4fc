"""Overhead camera: exactness without noise, accuracy versus pixel noise, field of view.

Measured on the default camera (2048 px, 80°, 4 m; plate 0.2 m at 0.15 m; 3.15 mm/px), 2000
random poses in the 5 m arena (see the report): "plane" recovery, σ = 1 px, no rounding:
std(x) 1.60 mm (predicted σ·m_per_px/2 = 1.58 mm), yaw std 0.64° (predicted 0.64°);
defaults (σ = 0.3 px + 1 px rounding): mean position error 0.83 mm, yaw std 0.27°;
"ippe_square": ~10× worse (σ = 1 px: std(x) 22.6 mm, yaw 6.5°) because the 6-DoF solve trades
depth against tilt on a small fronto-parallel square. Speed: plane 5.7 µs per robot (10 robots
per frame), ippe_square 16 µs per robot.
"""

import math
from dataclasses import replace

import numpy as np
import pytest

from testbed.mocap.camera import CameraConfig, FiducialPlate, OverheadCamera
from testbed.mocap.frames import wrap_angle


def _poses(rng, n, half=2.5):
    return np.column_stack([rng.uniform(-half, half, n), rng.uniform(-half, half, n), rng.uniform(-math.pi, math.pi, n)])


@pytest.mark.parametrize("method", ["plane", "ippe_square"])
def test_noise_free_recovery_is_exact(method):
    cam = OverheadCamera(CameraConfig(pixel_noise_px=0.0, quantisation_px=0.0, method=method))
    rng = np.random.default_rng(2)
    truth = _poses(rng, 50)
    est = cam.observe(truth, rng)
    np.testing.assert_allclose(est[:, :2], truth[:, :2], atol=1e-6)
    np.testing.assert_allclose(wrap_angle(est[:, 2] - truth[:, 2]), 0.0, atol=1e-6)


def test_projection_geometry():
    cam = OverheadCamera(CameraConfig(pixel_noise_px=0.0, quantisation_px=0.0))
    uv = cam.project(np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]))
    centre = (2048 - 1) / 2.0
    np.testing.assert_allclose(uv[0].mean(axis=0), [centre, centre], atol=1e-9)
    # +x in the mocap frame is +u in the image, by f·Δx/Z pixels.
    f = 1024.0 / math.tan(math.radians(40.0))
    assert uv[1].mean(axis=0)[0] - centre == pytest.approx(f * 1.0 / (4.0 - 0.15), rel=1e-9)
    # The plate's forward edge (corners 1, 2) lies at larger u for yaw 0.
    assert uv[0][1, 0] > uv[0][0, 0] and uv[0][2, 0] > uv[0][3, 0]


def _errors(cam, n=1500, seed=3):
    rng = np.random.default_rng(seed)
    truth = _poses(rng, n)
    est = cam.observe(truth, rng)
    err = est - truth
    err[:, 2] = wrap_angle(err[:, 2])
    return err


def test_accuracy_follows_pixel_noise():
    """Error std matches the first-order prediction and scales linearly with pixel noise."""
    base = CameraConfig(quantisation_px=0.0)
    cam1 = OverheadCamera(replace(base, pixel_noise_px=1.0))
    cam2 = OverheadCamera(replace(base, pixel_noise_px=2.0))
    e1, e2 = _errors(cam1), _errors(cam2)
    k = cam1.metres_per_pixel
    # Centre = mean of 4 floor points, each with σ·k noise per axis.
    predicted_xy = 1.0 * k / 2.0
    # Procrustes yaw: σ·k / sqrt(Σ|corner|²), corners at (±s/2, ±s/2).
    predicted_yaw = 1.0 * k / math.sqrt(4 * 2 * 0.1**2)
    assert e1[:, 0].std() == pytest.approx(predicted_xy, rel=0.1)
    assert e1[:, 1].std() == pytest.approx(predicted_xy, rel=0.1)
    assert e1[:, 2].std() == pytest.approx(predicted_yaw, rel=0.1)
    assert abs(e1[:, 0].mean()) < 4 * predicted_xy / math.sqrt(len(e1))
    assert e2[:, 0].std() / e1[:, 0].std() == pytest.approx(2.0, rel=0.1)
    assert e2[:, 2].std() / e1[:, 2].std() == pytest.approx(2.0, rel=0.1)


def test_quantisation_alone_gives_uniform_error():
    cam = OverheadCamera(CameraConfig(pixel_noise_px=0.0, quantisation_px=1.0))
    e = _errors(cam)
    # Rounding is uniform on ±0.5 px: σ = 1/sqrt(12) px per corner coordinate.
    assert e[:, 0].std() == pytest.approx(cam.metres_per_pixel / math.sqrt(12) / 2.0, rel=0.15)
    assert np.abs(e[:, 0]).max() <= cam.metres_per_pixel * 0.5 + 1e-9


def test_default_accuracy_is_millimetric():
    e = _errors(OverheadCamera())
    assert np.hypot(e[:, 0], e[:, 1]).mean() < 2e-3
    assert np.degrees(e[:, 2].std()) < 0.5


def test_ippe_is_less_accurate_than_plane():
    base = CameraConfig(pixel_noise_px=1.0, quantisation_px=0.0)
    e_plane = _errors(OverheadCamera(base), n=300)
    e_ippe = _errors(OverheadCamera(replace(base, method="ippe_square")), n=300)
    assert np.hypot(*e_ippe[:, :2].T).mean() > 2 * np.hypot(*e_plane[:, :2].T).mean()


def test_field_of_view_covers_arena_and_ends():
    cam = OverheadCamera()
    x0, x1, y0, y1 = cam.tracking_area_m()
    assert x0 < -2.5 - 0.3 and x1 > 2.5 + 0.3 and y0 < -2.5 - 0.3 and y1 > 2.5 + 0.3
    rng = np.random.default_rng(4)
    corners_inset = 0.15  # > half diagonal of the plate (0.141 m)
    poses = np.array([
        [0.0, 0.0, 0.3],                       # centre
        [2.5, -2.5, 1.0],                      # arena corner
        [x1 - corners_inset, 0.0, 0.7],        # just inside the edge
        [x1 + 0.01, 0.0, 0.0],                 # centre outside
        [x1 - 0.05, 0.0, 0.0],                 # centre inside, plate crosses the edge
        [0.0, y0 - 1.0, 0.0],                  # far outside
        [np.nan, np.nan, np.nan],              # no truth
    ])
    est = cam.observe(poses, rng)
    tracked = ~np.isnan(est[:, 0])
    assert tracked.tolist() == [True, True, True, False, False, False, False]
    assert np.isnan(est[~tracked]).all()
    assert cam.measure(poses[3], rng) is None
    m = cam.measure(poses[0], rng)
    assert m is not None and abs(m[0]) < 0.01


def test_narrower_field_of_view_shrinks_tracking():
    rng = np.random.default_rng(5)
    pose = np.array([[2.4, 2.4, 0.0]])
    assert not np.isnan(OverheadCamera().observe(pose, rng)).any()
    narrow = OverheadCamera(CameraConfig(hfov_deg=60.0))
    assert np.isnan(narrow.observe(pose, rng)).all()


def test_same_seed_same_measurement():
    cam = OverheadCamera()
    truth = _poses(np.random.default_rng(6), 10)
    a = cam.observe(truth, np.random.default_rng(7))
    b = cam.observe(truth, np.random.default_rng(7))
    np.testing.assert_array_equal(a, b)


def test_bad_configs_rejected():
    with pytest.raises(ValueError, match="hfov_deg"):
        CameraConfig(hfov_deg=190.0)
    with pytest.raises(ValueError, match="method"):
        CameraConfig(method="magic")
    with pytest.raises(ValueError, match="below the camera"):
        OverheadCamera(CameraConfig(height_m=0.1), FiducialPlate(height_m=0.15))
    with pytest.raises(ValueError, match=r"\(N, 4, 2\)"):
        OverheadCamera().recover(np.zeros((4, 2)))


def test_a_robot_on_a_mocap_axis_is_not_reported_at_exactly_zero():
    """The thesis receiver drops any entry with an exact 0.0. A real camera's sub-pixel output is
    continuous, so a robot standing still on the mocap y axis (x = 0) keeps its stream."""
    from testbed.mocap.frames import MocapTransform
    from testbed.mocap.packet import decode
    from testbed.mocap.system import MocapSystem
    system = MocapSystem(n_trackables=1, rng=np.random.default_rng(0), camera=OverheadCamera(),
                         transform=MocapTransform(offset_m=(2.5, 2.5)))
    dropped = sum(decode(system.step(np.array([[2.5, 1.0, 0.0]])).datagrams[0]).own_pose() is None
                  for _ in range(1000))
    assert dropped == 0
