"""DC motor with a linear torque-speed curve and a current (torque) limit."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def motor_torque(duty: np.ndarray, wheel_speed_radps: np.ndarray, stall_torque_nm: np.ndarray,
                 no_load_speed_radps: np.ndarray) -> np.ndarray:
    """Shaft torque [N m] of a DC motor driven at `duty` in [-1, 1].

    Armature current is proportional to (applied voltage - back EMF), so the torque falls
    linearly with speed: tau = stall * (duty - speed / no_load). When the duty opposes the
    motion the same formula would exceed the stall torque; the driver's current limit clips it
    to +/- stall. Compiled: the firmware's loop calls it per robot and side with floats;
    arrays broadcast too ((N, 2) speeds with (N, 1) parameters).
    """
    tau = stall_torque_nm * (np.minimum(np.maximum(duty, -1.0), 1.0) - wheel_speed_radps / no_load_speed_radps)
    return np.minimum(np.maximum(tau, -stall_torque_nm), stall_torque_nm)
