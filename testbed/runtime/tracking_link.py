"""Target tracking on the full stack: the simulator's side (measurements from the truth) and the
scenario -> fusion-centre configuration the agent uses. The maths is `testbed.tracking`."""

from __future__ import annotations

import math

import numpy as np

from ..protocol.codec import MeasurementMsg
from ..tracking.fusion_centre import FusionCentre, SensorSpec
from ..tracking.models import SensorModel, simulate_measurement


def sensor_model(ts) -> SensorModel:
    """A robot's `tracking` block as the measurement model."""
    if ts.measures == "distance_bearing":
        return SensorModel.distance_bearing(ts.sigma_d_m, ts.sigma_theta_rad)
    if ts.measures == "distance":
        return SensorModel.distance_only(ts.sigma_d_m)
    return SensorModel.bearing_only(ts.sigma_theta_rad)


def period_ticks(scn) -> int:
    return int(round(scn.tracking.period_s * scn.physics.control_hz))


class MeasurementSource:
    """Every tracking period, each sensor robot's measurement of the target from the true poses,
    with the configured noise and range; seeded, so a lockstep run is repeatable."""

    def __init__(self, scn, rng: np.random.Generator):
        self.target = scn.target_index
        self.sensors = {i: (sensor_model(scn.robots[i].tracking), scn.robots[i].tracking.range_m) for i in scn.sensor_indices}
        self.every = period_ticks(scn)
        self.rng = rng

    def due(self, tick: int) -> bool:
        return tick % self.every == 0

    def measure(self, tick: int, t_s: float, poses: np.ndarray) -> list[MeasurementMsg]:
        """poses: (N, 3) true [x, y, yaw] at t_s."""
        out = []
        target = poses[self.target, :2]
        for i, (model, range_m) in self.sensors.items():
            d = math.hypot(*(target - poses[i, :2]))
            # Draw the noise even when out of range, so the stream does not depend on geometry.
            z = simulate_measurement(model, poses[i], target, self.rng) if d > 0 else None
            if z is None or d > range_m:
                out.append(MeasurementMsg(i, self.target, tick, t_s))
                continue
            rng_m = float(max(0.0, z[0])) if model.has_distance else None
            bearing = float(z[-1]) if model.has_bearing else None
            out.append(MeasurementMsg(i, self.target, tick, t_s, range_m=rng_m, bearing_rad=bearing))
        return out


def fusion_centre(scn, rng: np.random.Generator) -> FusionCentre:
    tr = scn.tracking
    sensors = {}
    for i in scn.sensor_indices:
        t = scn.robots[i].tracking
        sensors[i] = SensorSpec(sensor_model(t), t.rho_m, t.v_max_mps, t.rho_margin_sigmas, t.rho_margin_lag)
    return FusionCentre(sensors, tr.x0, np.diag(tr.p0_diag), tr.period_s, tr.q, method=tr.method, rng=rng)


def measurement_vector(msg: MeasurementMsg, model: SensorModel) -> np.ndarray | None:
    """The z the EKF expects from a MEASUREMENT, or None when the sensor did not detect the
    target (or sent less than its model measures)."""
    z = []
    if model.has_distance:
        if msg.range_m is None:
            return None
        z.append(msg.range_m)
    if model.has_bearing:
        if msg.bearing_rad is None:
            return None
        z.append(msg.bearing_rad)
    return np.array(z)
