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
* :attr:`HeadingMode.THESIS_ANGLE_SUM`: the thesis (§5.2): "the reference angle … was the sum of the
  desired angles for coverage and for avoidance and proximity calculated by (19)":
  ``φ = wrap(φ^ap + φ^c)`` with (T 19) ``φ^x = π/2 − arctan(b^x_1 / b^x_2)``, the principal
  arctan (so each ``φ^x ∈ [0, π)`` is the direction of the line through ``b^x``, either way along
  it, which is what makes ``|b^x · h|`` largest). A zero part contributes 0; ``b^x_2 = 0`` gives
  ``φ^x = 0``. The thesis DSP code computed instead ``π/2 − atan2(b_2, b_1)`` (an angle measured
  from +y, clockwise) and used a heading gain of −1; that does not agree with (T 15), so it is not
  reproduced. The sum of two angles is not a direction: this mode exists only to replay the
  thesis.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .params import HeadingMode, UnicycleGains

__all__ = ["UnicycleCommand", "wrap_angle", "thesis_desired_angle", "unicycle_command"]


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
    if gains.heading_mode is HeadingMode.RESULTANT:
        phi = math.atan2(w2, w1) if (w1 != 0.0 or w2 != 0.0) else theta_rad
    else:
        phi = thesis_desired_angle((ap1, ap2)) + thesis_desired_angle((c1, c2))
    return UnicycleCommand(speed, gains.k_omega * wrap_angle(phi - theta_rad))
