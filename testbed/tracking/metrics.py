"""How well a tracking run estimated its target (pure: estimates and truth in).

Per fused estimate: the position error, the NEES e^T P_pp^-1 e (2 degrees of freedom: a
consistent filter averages 2 and has 95 % of its values below 5.99), and whether the truth lay
inside the 3-sigma ellipse (Mahalanobis distance <= 3). Steady state is the second half of the
run: the mean of each axis's standard deviation there.
"""

from __future__ import annotations

import numpy as np

CHI2_2DOF_95 = 5.991


class TrackingMetrics:
    def __init__(self):
        self.t: list[float] = []
        self.err: list[float] = []
        self.nees: list[float] = []
        self.sigma: list[tuple[float, float]] = []
        self.trace: list[float] = []
        self.est_xy: list[np.ndarray] = []
        self.truth_xy: list[np.ndarray] = []
        self.P_pp: list[np.ndarray] = []

    def add(self, t_s: float, est_xy, P_pp, truth_xy) -> tuple[float, float]:
        """Record one estimate; returns (error [m], NEES)."""
        e = np.asarray(est_xy, dtype=float)[:2] - np.asarray(truth_xy, dtype=float)[:2]
        P = np.asarray(P_pp, dtype=float)[:2, :2]
        nees = float(e @ np.linalg.solve(P, e))
        self.t.append(float(t_s))
        self.err.append(float(np.hypot(*e)))
        self.nees.append(nees)
        self.sigma.append((float(np.sqrt(P[0, 0])), float(np.sqrt(P[1, 1]))))
        self.trace.append(float(P[0, 0] + P[1, 1]))
        self.est_xy.append(np.asarray(est_xy, dtype=float)[:2].copy())
        self.truth_xy.append(np.asarray(truth_xy, dtype=float)[:2].copy())
        self.P_pp.append(P.copy())
        return self.err[-1], nees

    def summary(self) -> dict:
        if not self.t:
            return {"estimates": 0}
        err, nees = np.array(self.err), np.array(self.nees)
        half = len(err) // 2
        sig = np.array(self.sigma[half:])
        return {
            "estimates": len(err),
            "initial_error_m": float(err[0]),
            "final_error_m": float(err[-1]),
            "rms_error_m": float(np.sqrt(np.mean(err**2))),
            "rms_error_second_half_m": float(np.sqrt(np.mean(err[half:] ** 2))),
            "max_error_second_half_m": float(err[half:].max()),
            "steady_state_sigma_m": [float(sig[:, 0].mean()), float(sig[:, 1].mean())],
            "final_trace_m2": float(self.trace[-1]),
            "mean_nees": float(nees.mean()),
            "nees_below_chi2_95_fraction": float(np.mean(nees <= CHI2_2DOF_95)),
            "inside_3sigma_fraction": float(np.mean(nees <= 9.0)),
        }
