"""The unicycle law (T 15)–(T 20) that merges avoidance/proximity and coverage.

With heading ``θ`` (rad, anticlockwise from +x), ``h = [cos θ, sin θ]``, the avoidance/proximity
part ``b^ap = ∇v_i`` (1/m, pushed against: ``c = −1``) and the coverage part ``b^c = a_i``
(followed: ``c = +1``)::

    u_1 = −k̂ (b^ap · h) + k^c (b^c · h)            speed, m/s   (T 17, summed over both parts)
    u_2 = k^ω wrap(φ − θ)                           yaw rate, rad/s   (T 20)

The reference heading ``φ``:

* :attr:`HeadingMode.RESULTANT` (default): the heading of the planar velocity the two parts ask
  for, ``w = −k̂ b^ap + k^c b^c``: ``φ = atan2(w_2, w_1)``; ``φ = θ`` (no turn) when ``w = 0``.
  Along ``φ``, ``u_1 = ‖w‖``, the largest speed the law can give.
* :attr:`HeadingMode.THESIS_ANGLE_SUM`: the thesis's text (§5.2): "the reference angle … was the
  sum of the desired angles for coverage and for avoidance and proximity calculated by (19)":
  ``φ = wrap(φ^ap + φ^c)`` with (T 19) ``φ^x = π/2 − arctan(b^x_1 / b^x_2)``, the principal
  arctan (so each ``φ^x ∈ [0, π)`` is the direction of the line through ``b^x``, either way along
  it, which is what makes ``|b^x · h|`` largest). A zero part contributes 0; ``b^x_2 = 0`` gives
  ``φ^x = 0``.
* :attr:`HeadingMode.THESIS_DSP`: what the thesis's robots ran, its DSP listing's heading lines
  ported line by line in :func:`dsp_heading_control`: ``θ_des = (π/2 − atan2(∇v_y, ∇v_x)) +
  (π/2 − atan2(a_y, a_x))`` (a zero part gives ``atan2(0, 0) = 0``, so it adds π/2), both angles
  brought to [−π, π] with ``fmodf`` and one turn, ``utheta = theta_gain · angle_diff`` with
  ``theta_gain = −1``. ``utheta`` is the firmware's ``turn``, which is positive clockwise
  ((T 21)–(T 22): the inner loop drives ``v_1 − v_2`` to ``turn``), so the yaw rate here is
  ``u_2 = −k^ω · utheta = k^ω wrap(θ_des − θ)``: the heading converges to ``θ_des``.
  The DSP's frame is the arena's: its ``(x + 2.5, −y + 2.5)`` flip of the OptiTrack ground plane
  (Y-up, so the plane's (x, z) is left-handed seen from above) makes a right-handed frame, in
  which the OptiTrack yaw about +Y is counter-clockwise, as its Kalman filter's
  ``[cos θ, sin θ]`` needs. ``θ_des`` measures each part clockwise from +y and adds them: with
  one part zero it is ``π − α``, the other part's direction ``α`` mirrored about the y axis, so
  the robot drives along that part only when it points near an axis and not at all at 45°
  (the speed is still ``w · h``: slower, never against ``w``). No reading of the listing's frame
  or turn sign changes that: the angle enters with coefficient −1, so the line steered along is
  a mirror image of the gradient's. Run on the thesis's Experiment 4 it keeps the wide-sensing
  robot in its corner (docs/coverage.md, "The heading law"), which the thesis's result rules out.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .params import HeadingMode, UnicycleGains

__all__ = ["UnicycleCommand", "wrap_angle", "thesis_desired_angle", "dsp_heading_control", "unicycle_command"]


class UnicycleCommand(NamedTuple):
    """A unicycle command: forward speed ``speed_mps`` (m/s) and yaw rate ``yaw_rate_radps`` (rad/s)."""

    speed_mps: float
    yaw_rate_radps: float


def wrap_angle(angle_rad: float) -> float:
    """``angle_rad`` wrapped to ``(−π, π]`` (the project's convention, SPEC §2)."""
    return math.pi - (math.pi - angle_rad) % (2.0 * math.pi)


def thesis_desired_angle(b: ArrayLike) -> float:
    """(T 19): ``π/2 − arctan(b_1 / b_2)`` in ``[0, π)``; 0 for ``b = 0`` or ``b_2 = 0``."""
    b1, b2 = _vector("thesis_desired_angle", b)
    if b2 == 0.0:
        return 0.0
    return math.pi / 2.0 - math.atan(b1 / b2)


def dsp_heading_control(theta_control: float, dvi_dx: float, dvi_dy: float, ax: float, ay: float,
                        theta_gain: float = -1.0) -> float:
    """The thesis DSP's ``utheta_control`` (its listing, coverage task), line for line.

    ``theta_control`` is the robot's Kalman heading (rad), ``(dvi_dx, dvi_dy)`` its ``∇v_i``,
    ``(ax, ay)`` its ``a_i``; the result is the firmware's ``turn`` (positive clockwise).
    """
    # + 0.0 makes a -0.0 (numpy's -k * 0) the +0.0 a C sum of zeros gives: atan2(0, -0) would be pi.
    dvi_dx, dvi_dy, ax, ay = dvi_dx + 0.0, dvi_dy + 0.0, ax + 0.0, ay + 0.0
    theta_des_ap = math.pi / 2.0 - math.atan2(dvi_dy, dvi_dx)
    theta_des_cov = math.pi / 2.0 - math.atan2(ay, ax)
    theta_des = theta_des_ap + theta_des_cov
    theta_control_temp = math.fmod(theta_control, 2 * math.pi)
    theta_des_temp = math.fmod(theta_des, 2 * math.pi)
    if theta_control_temp < -math.pi:
        theta_control_temp += 2 * math.pi
    if theta_control_temp > math.pi:
        theta_control_temp -= 2 * math.pi
    if theta_des_temp < -math.pi:
        theta_des_temp += 2 * math.pi
    if theta_des_temp > math.pi:
        theta_des_temp -= 2 * math.pi
    angle_diff1 = theta_des_temp - theta_control_temp
    if angle_diff1 > math.pi:
        angle_diff1 -= 2 * math.pi
    if angle_diff1 < -math.pi:
        angle_diff1 += 2 * math.pi
    return theta_gain * angle_diff1


def _vector(name: str, b: ArrayLike) -> tuple[float, float]:
    arr = np.asarray(b, dtype=float)
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: expected a finite (2,) vector, got {b!r}")
    return float(arr[0]), float(arr[1])


def unicycle_command(
    theta_rad: float, b_ap: ArrayLike, b_c: ArrayLike, gains: UnicycleGains = UnicycleGains()
) -> UnicycleCommand:
    """The unicycle command (T 17), (T 20).

    Args:
        theta_rad: the robot's heading ``θ``, rad.
        b_ap: ``(2,)`` ``∇v_i``, the avoidance/proximity gradient (:func:`delta_norm`), 1/m.
        b_c: ``(2,)`` ``a_i``, the coverage gradient (T 13).
        gains: ``k̂``, ``k^c``, ``k^ω`` and the heading mode.
    """
    if not (isinstance(theta_rad, (int, float, np.floating)) and math.isfinite(theta_rad)):
        raise ValueError(f"unicycle_command: theta_rad must be a finite number, got {theta_rad!r}")
    ap1, ap2 = _vector("unicycle_command: b_ap", b_ap)
    c1, c2 = _vector("unicycle_command: b_c", b_c)
    cos_t, sin_t = math.cos(theta_rad), math.sin(theta_rad)
    w1 = -gains.k_hat * ap1 + gains.k_c * c1
    w2 = -gains.k_hat * ap2 + gains.k_c * c2
    speed = w1 * cos_t + w2 * sin_t
    if gains.heading_mode is HeadingMode.THESIS_DSP:
        # The DSP's turn is positive clockwise; the project's yaw rate counter-clockwise.
        return UnicycleCommand(speed, -gains.k_omega * dsp_heading_control(theta_rad, ap1, ap2, c1, c2))
    if gains.heading_mode is HeadingMode.RESULTANT:
        phi = math.atan2(w2, w1) if (w1 != 0.0 or w2 != 0.0) else theta_rad
    else:
        phi = thesis_desired_angle((ap1, ap2)) + thesis_desired_angle((c1, c2))
    return UnicycleCommand(speed, gains.k_omega * wrap_angle(phi - theta_rad))
