"""Scoring a SLAM run against the truth the simulator knows (pure numpy: the full stack's monitor
feeds it the agent's reports and the true poses).

Per report (one per mission step): ``tr(P)/M`` (M = 3 + 2m states), the robot's position and
heading error, the RMS error of the mapped beacons, the NEES of the whole state against its
M degrees of freedom, the same odometry's dead-reckoning position error, and the planner's
wall time. ``summary()`` is the run's ``slam`` entry of metrics.json.
"""

from __future__ import annotations

import math

import numpy as np

from .models import wrap_angle

__all__ = ["SlamScore", "chi2_quantile"]


def chi2_quantile(p: float, dof: int) -> float:
    """Wilson–Hilferty approximation of the chi-square quantile (within 1 % from 3 dof at 95-99 %);
    scipy is not needed for a band on a plot."""
    from statistics import NormalDist
    z = NormalDist().inv_cdf(p)
    a = 2.0 / (9.0 * dof)
    return dof * (1.0 - a + z * math.sqrt(a)) ** 3


class SlamScore:
    """beacons_xy: (B, 2) true beacon positions (m), indexed by their wire index; ids: their names."""

    def __init__(self, beacons_xy: np.ndarray, ids: list[str]):
        self.beacons = np.asarray(beacons_xy, dtype=float).reshape(-1, 2)
        self.ids = list(ids)
        self.rows: list[dict] = []
        self.rejected = 0
        self.final: tuple | None = None   # (beacon_ids, mean, cov) of the newest report
        self.true_poses: list[np.ndarray] = []
        self.est_poses: list[np.ndarray] = []
        self.dr_poses: list[np.ndarray] = []

    def add(self, step: int, t_s: float, beacon_ids, mean, cov, true_pose, dead_reckoning, objective,
            plan_time_s: float, planned) -> dict | None:
        """Score one report; None (counted in ``rejected``) when its covariance is not positive
        definite, so nothing is scored on a broken filter's word."""
        mean, cov = np.asarray(mean, float), np.asarray(cov, float)
        try:
            np.linalg.cholesky(cov)
        except np.linalg.LinAlgError:
            self.rejected += 1
            return None
        ids = [int(b) for b in beacon_ids]
        if any(b >= len(self.beacons) for b in ids):
            self.rejected += 1
            return None
        true_pose = np.asarray(true_pose, float)
        truth = np.concatenate([true_pose, self.beacons[ids].reshape(-1)])
        e = truth - mean
        e[2] = wrap_angle(e[2])
        n = mean.size
        beacon_err = np.hypot(*(self.beacons[ids] - mean[3:].reshape(-1, 2)).T) if ids else np.zeros(0)
        dr = np.asarray(dead_reckoning, float)
        row = {
            "step": int(step), "t_s": float(t_s), "beacons_mapped": len(ids),
            "trace_per_state": float(np.trace(cov)) / n,
            "robot_error_m": float(math.hypot(e[0], e[1])),
            "robot_yaw_error_rad": float(abs(e[2])),
            "beacon_rms_error_m": float(np.sqrt(np.mean(beacon_err**2))) if ids else None,
            "nees": float(e @ np.linalg.solve(cov, e)), "dof": n,
            "dead_reckoning_error_m": float(math.hypot(*(dr[:2] - true_pose[:2]))),
            "objective": None if objective is None else float(objective),
            "plan_time_s": float(plan_time_s), "planned_steps": len(planned),
        }
        self.rows.append(row)
        self.final = (ids, mean, cov)
        self.true_poses.append(true_pose)
        self.est_poses.append(mean[:3].copy())
        self.dr_poses.append(dr.copy())
        return row

    def series(self, key: str) -> np.ndarray:
        return np.array([np.nan if r[key] is None else r[key] for r in self.rows], dtype=float)

    def summary(self) -> dict:
        if not self.rows:
            return {"steps": 0, "reports": 0, "reports_rejected": self.rejected}
        last = self.rows[-1]
        nees = self.series("nees")
        dof = self.series("dof")
        inside = nees <= np.array([chi2_quantile(0.99, int(d)) for d in dof])
        planned = [r for r in self.rows if r["planned_steps"]]
        pt = np.array([r["plan_time_s"] for r in planned]) if planned else np.zeros(0)
        ids, mean, cov = self.final
        return {
            "steps": last["step"], "reports": len(self.rows), "reports_rejected": self.rejected,
            "final_time_s": last["t_s"], "beacons_mapped": last["beacons_mapped"], "states": int(last["dof"]),
            "final_trace_per_state": last["trace_per_state"],
            "robot_rms_error_m": float(np.sqrt(np.mean(self.series("robot_error_m") ** 2))),
            "robot_final_error_m": last["robot_error_m"],
            "robot_final_yaw_error_rad": last["robot_yaw_error_rad"],
            "beacon_rms_error_m": last["beacon_rms_error_m"],
            "dead_reckoning_rms_error_m": float(np.sqrt(np.mean(self.series("dead_reckoning_error_m") ** 2))),
            "dead_reckoning_final_error_m": last["dead_reckoning_error_m"],
            "nees_mean": float(nees.mean()),
            "nees_per_state_mean": float(np.mean(nees / dof)),
            "nees_inside_99_fraction": float(inside.mean()),
            "plan_time_per_step_s": {"mean": float(pt.mean()) if pt.size else None,
                                     "max": float(pt.max()) if pt.size else None, "steps_planned": int(pt.size)},
            "final_beacons": {self.ids[b]: {"estimate_m": [float(mean[3 + 2 * k]), float(mean[4 + 2 * k])],
                                            "true_m": self.beacons[b].tolist(),
                                            "sigma_m": [float(math.sqrt(cov[3 + 2 * k, 3 + 2 * k])),
                                                        float(math.sqrt(cov[4 + 2 * k, 4 + 2 * k]))]}
                              for k, b in enumerate(ids)},
        }
