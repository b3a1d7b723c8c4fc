"""How well a tracking run estimated its target (pure: estimates and truth in).

Per fused estimate: the position error, the NEES e^T P_pp^-1 e (2 degrees of freedom: a
consistent filter averages 2 and has 95 % of its values below 5.99), and whether the truth lay
inside the 3-sigma ellipse (Mahalanobis distance <= 3). Steady state is the second half of the
run: the mean of each axis's standard deviation there. An estimate whose position covariance is
not positive definite (an outside fusion centre may send one) is counted and not scored.
Alongside: each sensor's closest true distance to the target over the run.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

CHI2_2DOF_95 = 5.991


class TrackingMetrics:
    def __init__(self, sensor_ids: Sequence[str] = ()):
        self.sensor_ids = list(sensor_ids)
        self.t: list[float] = []
        self.est_xy: list[np.ndarray] = []
        self.truth_xy: list[np.ndarray] = []
        self.P_pp: list[np.ndarray] = []
        self.sensor_xy: list[np.ndarray] = []   # true sensor positions at each scored estimate
        self.rejected = 0
        self.min_distance = {rid: np.inf for rid in self.sensor_ids}

    def add_true_poses(self, sensor_xy: np.ndarray, target_xy: np.ndarray) -> None:
        """Every tick: sensor positions (M, 2) in sensor_ids order and the target's (2,)."""
        d = np.hypot(*(np.asarray(sensor_xy, dtype=float) - np.asarray(target_xy, dtype=float)).T)
        for rid, di in zip(self.sensor_ids, np.atleast_1d(d)):
            self.min_distance[rid] = min(self.min_distance[rid], float(di))

    def add(self, t_s: float, est_xy, P_pp, truth_xy, sensor_xy=None) -> tuple[float, float] | None:
        """Score one estimate; returns (error [m], NEES), or None: when P_pp is not positive
        definite (counted), or when the truth is not known (truth_xy None: not scored)."""
        P = np.asarray(P_pp, dtype=float)[:2, :2]
        try:
            np.linalg.cholesky(P)
        except np.linalg.LinAlgError:
            self.rejected += 1
            return None
        if truth_xy is None:
            return None
        est = np.asarray(est_xy, dtype=float)[:2].copy()
        truth = np.asarray(truth_xy, dtype=float)[:2].copy()
        e = est - truth
        self.t.append(float(t_s))
        self.est_xy.append(est)
        self.truth_xy.append(truth)
        self.P_pp.append(P.copy())
        self.sensor_xy.append(np.zeros((0, 2)) if sensor_xy is None else np.asarray(sensor_xy, dtype=float).copy())
        return float(np.hypot(*e)), float(e @ np.linalg.solve(P, e))

    @property
    def errors(self) -> np.ndarray:
        return np.hypot(*(np.array(self.est_xy) - np.array(self.truth_xy)).T) if self.t else np.zeros(0)

    @property
    def nees(self) -> np.ndarray:
        e = np.array(self.est_xy) - np.array(self.truth_xy)
        return np.array([ei @ np.linalg.solve(P, ei) for ei, P in zip(e, self.P_pp)])

    @property
    def sigmas(self) -> np.ndarray:
        """(K, 2) standard deviation of x and y per estimate [m]."""
        return np.sqrt(np.array([np.diag(P) for P in self.P_pp])).reshape(-1, 2)

    def summary(self) -> dict:
        out = {"estimates": len(self.t), "tracks_rejected": self.rejected,
               "min_distance_to_target_m": dict(self.min_distance)}
        if not self.t:
            return out
        err, nees, sig = self.errors, self.nees, self.sigmas
        half = len(err) // 2
        return {
            **out,
            "initial_error_m": float(err[0]),
            "final_error_m": float(err[-1]),
            "rms_error_m": float(np.sqrt(np.mean(err**2))),
            "rms_error_second_half_m": float(np.sqrt(np.mean(err[half:] ** 2))),
            "max_error_second_half_m": float(err[half:].max()),
            "steady_state_sigma_m": [float(sig[half:, 0].mean()), float(sig[half:, 1].mean())],
            "final_trace_m2": float(np.trace(self.P_pp[-1])),
            "mean_nees": float(nees.mean()),
            "nees_below_chi2_95_fraction": float(np.mean(nees <= CHI2_2DOF_95)),
            "inside_3sigma_fraction": float(np.mean(nees <= 9.0)),
        }
