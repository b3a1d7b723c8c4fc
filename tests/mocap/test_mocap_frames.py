"""Mocap ↔ arena transform: round trips, known points, wrapping."""

import math

import numpy as np
import pytest

from testbed.mocap.frames import MocapTransform, wrap_angle

TRANSFORMS = [
    MocapTransform(),
    MocapTransform.thesis(),
    MocapTransform(offset_m=(1.0, -3.0), rotation_rad=0.7),
    MocapTransform(offset_m=(0.3, 0.2), rotation_rad=-2.9, flip_y=True),
]


@pytest.mark.parametrize("tf", TRANSFORMS, ids=["default", "thesis", "rotated", "rotated-flipped"])
def test_round_trip(tf):
    rng = np.random.default_rng(1)
    poses = np.column_stack([rng.uniform(-3, 3, 200), rng.uniform(-3, 3, 200), rng.uniform(-math.pi, math.pi, 200)])
    back = tf.to_mocap(tf.to_arena(poses))
    np.testing.assert_allclose(back[:, :2], poses[:, :2], atol=1e-12)
    np.testing.assert_allclose(wrap_angle(back[:, 2] - poses[:, 2]), 0.0, atol=1e-12)
    again = tf.to_arena(tf.to_mocap(poses))
    np.testing.assert_allclose(again[:, :2], poses[:, :2], atol=1e-12)


def test_default_is_centre_translation():
    tf = MocapTransform()
    np.testing.assert_allclose(tf.to_arena(np.zeros(3)), [2.5, 2.5, 0.0])
    np.testing.assert_allclose(tf.to_arena(np.array([1.0, -0.5, 0.3])), [3.5, 2.0, 0.3])
    assert MocapTransform.centred(4.0).to_arena(np.zeros(3))[0] == pytest.approx(2.0)


def test_thesis_flip_matches_thesis_code():
    # Thesis: xpos_ot = x + 2.5, ypos_ot = -y + 2.5 (Appendix A).
    out = MocapTransform.thesis().to_arena(np.array([1.2, 0.4, 0.5]))
    np.testing.assert_allclose(out, [3.7, 2.1, -0.5])


def test_rotation_moves_heading_with_axes():
    tf = MocapTransform(offset_m=(0.0, 0.0), rotation_rad=math.pi / 2)
    np.testing.assert_allclose(tf.to_arena(np.array([1.0, 0.0, 0.0])), [0.0, 1.0, math.pi / 2], atol=1e-12)


def test_nan_rows_stay_nan():
    out = MocapTransform().to_arena(np.array([[np.nan] * 3, [0.0, 0.0, 0.0]]))
    assert np.isnan(out[0]).all() and np.isfinite(out[1]).all()


def test_wrap_angle_half_open_interval():
    assert wrap_angle(math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)
    assert wrap_angle(3 * math.pi + 0.1) == pytest.approx(-math.pi + 0.1)
    a = np.linspace(-20, 20, 1001)
    w = wrap_angle(a)
    assert np.all(w > -math.pi) and np.all(w <= math.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)


def test_bad_shape_rejected():
    with pytest.raises(ValueError, match=r"shape \(3,\) or \(N, 3\)"):
        MocapTransform().to_arena(np.zeros((2, 2)))
