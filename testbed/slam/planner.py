"""Trajectory planners for EKF-SLAM: circle, greedy and the paper's multi-step look-ahead.

Every planner answers one question, through one small interface (:class:`Planner`): given the
current estimate and how many steps are left in the mission, which turn rate ``γ`` should the
robot apply for the next step? The speed ``v`` is fixed; ``γ`` is chosen from a discrete set
``Γ`` (the paper's "Ctr" column: 3 values with 3 beacons, 7 with 7).

- :class:`CirclePlanner`: a fixed ``γ`` (no planning; the paper's circular path).
- :class:`GreedyPlanner`: one-step look-ahead (the paper's §IV-A).
- :class:`MultiStepPlanner`: N-step look-ahead under the paper's Assumptions II and III (the
  beacons predicted to be seen are seen; every future innovation is zero). Then the future means
  follow the controls exactly, so do the Jacobians, and ``P_N`` is a deterministic function of
  the control sequence (16). The planner applies the first control and re-plans with one step
  fewer after the real update: the *shrinking horizon* of §V-B. With a fixed horizon ``N₀``
  shorter than the steps left it is the receding horizon of §V-D (typical MPC), and it shrinks
  again over the last ``N₀`` steps.

Objective: ``tr(P_N)/M`` at the end of the horizon, ``M = 3 + 2m`` states (Table I's figure).

The search (:func:`plan_sequence`)
----------------------------------
``|Γ|^N`` sequences. Two things make it cheaper while staying exact:

1. **Prefix sharing.** The tree of sequences is expanded level by level; each node's covariance
   is propagated once (predict + update with the predicted-measurement Jacobians at the
   predicted mean) and shared by every sequence through it, so a tree costs ``Σ_{d=1..N} |Γ|^d``
   propagations instead of ``N |Γ|^N``. A whole level is one batched numpy call (in chunks of
   4096 children), which is what makes it fast in Python; at the last level only the traces
   are formed. (Breadth-first rather than depth-first: the batching pays more than the deeper
   incumbent a depth-first walk would find early.)
2. **Branch and bound** on a lower bound of the final trace that holds for every completion of a
   node (:func:`final_trace_lower_bound`, proved there). The incumbent is the best greedy
   completion of the first bounded level's ``|Γ|`` best nodes (real leaves, so upper bounds on
   the optimum); a node is dropped when its bound exceeds the incumbent by more than a relative
   ``1e-9`` (rounding margin: the bound and the leaves are different sums). Bounds are tried
   only 2 to 5 steps from the leaves: with one step left the bound costs what the leaves cost,
   and further up it is too loose to cut (measured). It pays with 3 controls from ``N ≈ 8``
   (``N = 10``: 20 000 of 88 572 propagations); with 7 controls it has not been seen to cut.
   By default it is on from ``N = 7`` (:data:`BOUND_AUTO_MIN_HORIZON`).

**Exact:** under Assumptions II and III, the returned sequence minimises ``tr(P_N)/M`` over all of
``Γ^N`` — the same sequence and value as enumerating every sequence (:func:`brute_force_plan`;
ties go to the sequence first in the order of ``Γ``; values agree to rounding).
**Not exact** (approximations of the method, not of the search): the zero-innovation model
itself (the real ``P_N`` depends on the real measurements through the linearisation points); the
receding horizon (with ``N₀`` < steps left the planner optimises the trace ``N₀`` steps ahead,
not at the mission's end); the discrete control set.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from ._checks import count, number, positive
from .ekf import BeaconObservation, SlamEstimate, predict, update
from .errors import SlamArgumentError
from .models import BEACON_DIM, POSE_DIM, MotionModel, RangeBearingSensor, wrap_angle

__all__ = [
    "PlanningModel",
    "PlanResult",
    "Planner",
    "CirclePlanner",
    "GreedyPlanner",
    "MultiStepPlanner",
    "plan_sequence",
    "brute_force_plan",
    "zero_innovation_rollout",
    "predicted_estimate",
    "final_trace_lower_bound",
]

#: Relative margin of the bound test: a subtree is pruned only when bound > best·(1 + this).
PRUNE_MARGIN = 1e-9
#: Bounds are tried on nodes with at least this many steps left: with one step left the bound
#: costs about what the node's leaves cost, so it cannot pay for itself.
BOUND_MIN_STEPS = 2
#: ... and at most this many: further from the leaves the bound is too loose to cut anything
#: (measured: nothing pruned with more than 5 steps left, 3 controls, horizons 6 to 10).
BOUND_MAX_STEPS = 5
#: ``use_bound=None`` turns the bound on from this horizon. Measured on the Table I set-ups: with
#: 3 controls it cut nothing in most states below N = 7 and cost up to 2× there (the greedy dives
#: and the bounds), while at N = 8 it saved a third of the time and at N = 10 two thirds; with 7
#: controls (N ≤ 4 is all that is affordable) it cut nothing.
BOUND_AUTO_MIN_HORIZON = 7
#: Children propagated per batched call (memory: each is an n×n matrix).
_CHUNK_CHILDREN = 4096
#: From this many children per call on, the Cholesky whitening beats a batched general solve.
_WHITEN_MIN_BATCH = 128


@dataclass(frozen=True)
class PlanningModel:
    """What a planner knows: models, speed and the control set.

    Attributes:
        motion: the process model (step ``T`` and actuator noise).
        sensor: the beacon sensor (noise; range limit and field of view decide, at the predicted
            poses, which beacons the planner expects to see — Assumption II).
        speed_mps: the fixed speed ``v``, m/s, >= 0.
        turn_rates_radps: the control set ``Γ`` of turn rates, rad/s, distinct, at least one.
    """

    motion: MotionModel
    sensor: RangeBearingSensor
    speed_mps: float
    turn_rates_radps: tuple[float, ...]

    def __post_init__(self) -> None:
        owner = "PlanningModel"
        if not isinstance(self.motion, MotionModel):
            raise SlamArgumentError(f"{owner}: motion must be a MotionModel, got {type(self.motion).__name__}")
        if not isinstance(self.sensor, RangeBearingSensor):
            raise SlamArgumentError(
                f"{owner}: sensor must be a RangeBearingSensor, got {type(self.sensor).__name__}"
            )
        v = number(owner, "speed_mps", self.speed_mps)
        if v < 0.0:
            raise SlamArgumentError(f"{owner}: speed_mps must be >= 0, got {v!r}")
        object.__setattr__(self, "speed_mps", v)
        rates = tuple(number(owner, "turn_rates_radps[]", g) for g in self.turn_rates_radps)
        if not rates or len(set(rates)) != len(rates):
            raise SlamArgumentError(
                f"{owner}: turn_rates_radps must be a non-empty set of distinct values, got {rates}"
            )
        object.__setattr__(self, "turn_rates_radps", rates)

    @classmethod
    def evenly_spaced(
        cls, motion: MotionModel, sensor: RangeBearingSensor, speed_mps: float, max_turn_rate_radps: float, n_controls: int
    ) -> "PlanningModel":
        """``Γ`` = ``n_controls`` turn rates evenly spaced in ``[−γ_max, γ_max]`` (odd counts include 0)."""
        g = positive("PlanningModel.evenly_spaced", "max_turn_rate_radps", max_turn_rate_radps)
        k = count("PlanningModel.evenly_spaced", "n_controls", n_controls)
        # Rounded to 12 digits so that 0 and 0.2 print as such (linspace leaves 5e-17 and 0.19999…).
        rates = (0.0,) if k == 1 else tuple(float(x) + 0.0 for x in np.round(np.linspace(-g, g, k), 12))
        return cls(motion, sensor, speed_mps, rates)


@dataclass(frozen=True)
class PlanResult:
    """One planning decision.

    Attributes:
        turn_rates_radps: the planned sequence of turn rates (length = horizon); the first is applied.
        objective: predicted ``tr(P_N)/M`` at the end of the horizon under zero innovations, or
            ``None`` for a planner that does not predict (the circle).
        horizon_steps: N used for this decision.
        nodes_evaluated: covariance propagations done (tree nodes, leaves included).
        subtrees_pruned: subtrees skipped by the bound.
    """

    turn_rates_radps: tuple[float, ...]
    objective: float | None
    horizon_steps: int
    nodes_evaluated: int = 0
    subtrees_pruned: int = 0

    @property
    def turn_rate_radps(self) -> float:
        """The control to apply now."""
        return self.turn_rates_radps[0]


@runtime_checkable
class Planner(Protocol):
    """The planners' one interface: the next decision from the current estimate.

    ``steps_left`` is the number of steps still to go in the mission (>= 1); the multi-step
    planner's horizon is ``min(N₀, steps_left)``, the others ignore it.
    """

    name: str

    def plan(self, estimate: SlamEstimate, steps_left: int) -> PlanResult: ...

    def next_control(self, estimate: SlamEstimate, steps_left: int) -> float: ...


class _Base:
    name = "base"

    def next_control(self, estimate: SlamEstimate, steps_left: int) -> float:
        """The turn rate ``γ`` to apply for the next step, rad/s."""
        return self.plan(estimate, steps_left).turn_rate_radps


class CirclePlanner(_Base):
    """Always the same turn rate: a circle of radius ``v/γ`` (no planning)."""

    name = "circle"

    def __init__(self, turn_rate_radps: float) -> None:
        self.turn_rate = number("CirclePlanner", "turn_rate_radps", turn_rate_radps)

    def plan(self, estimate: SlamEstimate, steps_left: int) -> PlanResult:
        count("CirclePlanner.plan", "steps_left", steps_left)
        return PlanResult((self.turn_rate,), None, 1)


class GreedyPlanner(_Base):
    """One-step look-ahead: the ``γ`` in ``Γ`` that minimises the next ``tr(P)`` (paper §IV-A)."""

    name = "greedy"

    def __init__(self, model: PlanningModel) -> None:
        if not isinstance(model, PlanningModel):
            raise SlamArgumentError(f"GreedyPlanner: model must be a PlanningModel, got {type(model).__name__}")
        self.model = model

    def plan(self, estimate: SlamEstimate, steps_left: int) -> PlanResult:
        count("GreedyPlanner.plan", "steps_left", steps_left)
        return plan_sequence(estimate, self.model, 1)


class MultiStepPlanner(_Base):
    """N-step look-ahead with the shrinking horizon (paper §V-B), receding ``N₀`` when N is large (§V-D).

    Args:
        model: the planning model.
        horizon_steps: ``N₀``; each decision looks ``min(N₀, steps_left)`` steps ahead. ``None``
            looks to the mission's end (the pure shrinking horizon: ``|Γ|^steps_left`` sequences).
        use_bound: prune with :func:`final_trace_lower_bound`: True, False or None (default:
            from horizons of :data:`BOUND_AUTO_MIN_HORIZON`). Exact either way.
        max_sequences: refuse a decision whose tree has more leaves than this, rather than run
            for hours; raise it deliberately if you mean it.
    """

    name = "multistep"

    def __init__(
        self,
        model: PlanningModel,
        horizon_steps: int | None = None,
        use_bound: bool | None = None,
        max_sequences: int = 10**7,
    ) -> None:
        if not isinstance(model, PlanningModel):
            raise SlamArgumentError(f"MultiStepPlanner: model must be a PlanningModel, got {type(model).__name__}")
        self.model = model
        self.horizon_steps = None if horizon_steps is None else count("MultiStepPlanner", "horizon_steps", horizon_steps)
        self.use_bound = None if use_bound is None else bool(use_bound)
        self.max_sequences = count("MultiStepPlanner", "max_sequences", max_sequences)

    def horizon(self, steps_left: int) -> int:
        """The horizon of the decision with ``steps_left`` steps to go."""
        steps_left = count("MultiStepPlanner", "steps_left", steps_left)
        return steps_left if self.horizon_steps is None else min(self.horizon_steps, steps_left)

    def plan(self, estimate: SlamEstimate, steps_left: int) -> PlanResult:
        n = self.horizon(steps_left)
        leaves = len(self.model.turn_rates_radps) ** n
        if leaves > self.max_sequences:
            raise SlamArgumentError(
                f"MultiStepPlanner: horizon {n} with {len(self.model.turn_rates_radps)} controls is "
                f"{leaves} sequences, above max_sequences={self.max_sequences}; set horizon_steps (N₀)"
            )
        return plan_sequence(estimate, self.model, n, use_bound=self.use_bound)


# --------------------------------------------------------------------------------------------
# Zero-innovation propagation, batched over the children of several nodes.


class _Tree:
    """Constants of one search: index arrays for the stacked Jacobians, noise, control set."""

    def __init__(self, model: PlanningModel, n_beacons: int, gammas=None) -> None:
        self.model = model
        self.m = n_beacons
        self.n = POSE_DIM + BEACON_DIM * n_beacons
        self.gammas = np.asarray(model.turn_rates_radps if gammas is None else gammas, dtype=float)
        self.k = self.gammas.size
        self.gamma_min, self.gamma_max = float(self.gammas.min()), float(self.gammas.max())
        self.dt = model.motion.dt_s
        self.v = model.speed_mps
        self.sigma = model.motion.noise_cov
        sr2 = model.sensor.sigma_range_m**2
        sb2 = model.sensor.sigma_bearing_rad**2
        self.sr2, self.sb2 = sr2, sb2
        self.R = np.kron(np.eye(n_beacons), np.diag([sr2, sb2]))
        i = np.arange(n_beacons)
        # Flat positions of each beacon's 2×2 block in a (2m, n) stacked Jacobian: (i, row j, col a).
        ii, jj, aa = np.meshgrid(i, np.arange(2), np.arange(2), indexing="ij")
        self.block_rows = (2 * ii + jj).reshape(-1)
        self.block_cols = (POSE_DIM + 2 * ii + aa).reshape(-1)
        self.all_around = model.sensor.all_around

    def children(self, means: np.ndarray, covs: np.ndarray, full: bool):
        """Predict + zero-innovation update of every control from every parent.

        Args:
            means: (B, n) parent means; covs: (B, n, n) parent covariances.
            full: return child covariances (else only their traces).

        Returns:
            ``(child_means (B, K, n), child_covs (B, K, n, n) or None, traces (B, K))``.
        """
        b, k, n, m = means.shape[0], self.k, self.n, self.m
        pose = means[:, :POSE_DIM]
        heading = pose[:, 2:3] + self.gammas[None, :] * self.dt  # (B, K)
        vt = self.v * self.dt
        c, s = np.cos(heading), np.sin(heading)
        child_means = np.repeat(means[:, None, :], k, axis=1)
        child_means[:, :, 0] = pose[:, 0:1] + vt * c
        child_means[:, :, 1] = pose[:, 1:2] + vt * s
        child_means[:, :, 2] = wrap_angle(heading)
        F = np.zeros((b, k, 3, 3))
        F[..., 0, 0] = F[..., 1, 1] = F[..., 2, 2] = 1.0
        F[..., 0, 2] = -vt * s
        F[..., 1, 2] = vt * c
        G = np.zeros((b, k, 3, 2))
        G[..., 0, 0] = self.dt * c
        G[..., 1, 0] = self.dt * s
        G[..., 0, 1] = -vt * self.dt * s
        G[..., 1, 1] = vt * self.dt * c
        G[..., 2, 1] = self.dt
        # Predict: robot rows F P_r·, then the robot block's columns, plus G Σ Gᵀ.
        P = np.repeat(covs[:, None, :, :], k, axis=1)  # (B, K, n, n)
        rows = F @ covs[:, None, :POSE_DIM, :]  # (B, K, 3, n)
        P[:, :, :POSE_DIM, :] = rows
        P[:, :, :, :POSE_DIM] = np.swapaxes(rows, -1, -2)
        P[:, :, :POSE_DIM, :POSE_DIM] = rows[..., :POSE_DIM] @ np.swapaxes(F, -1, -2) + G @ self.sigma @ np.swapaxes(G, -1, -2)
        if m == 0:
            tr = np.trace(P, axis1=-2, axis2=-1)
            return child_means, (P if full else None), tr
        # Update with the predicted-measurement Jacobians at the predicted mean (S 9).
        d = means[:, None, POSE_DIM:].reshape(b, 1, m, 2) - child_means[:, :, None, :2]  # (B, K, m, 2)
        q = np.einsum("bkmi,bkmi->bkm", d, d)
        r = np.sqrt(q)
        hb = np.empty((b, k, m, 2, 2))
        hb[..., 0, 0] = d[..., 0] / r
        hb[..., 0, 1] = d[..., 1] / r
        hb[..., 1, 0] = -d[..., 1] / q
        hb[..., 1, 1] = d[..., 0] / q
        H = np.zeros((b, k, 2 * m, n))
        hp = -hb.reshape(b, k, 2 * m, 2)
        H[..., :2] = hp
        H[..., 1::2, 2] = -1.0
        H[..., self.block_rows, self.block_cols] = hb.reshape(b, k, 4 * m)
        if not self.all_around:
            seen = _visible(self.model.sensor, d, heading)  # (B, K, m)
            H *= np.repeat(seen, 2, axis=-1)[..., None]
        HP = H @ P  # (B, K, 2m, n)
        S = HP @ np.swapaxes(H, -1, -2) + self.R
        # P⁺ = P − (H P)ᵀ S⁻¹ (H P). Many systems: whiten, V = L⁻¹ H P with S = L Lᵀ, so
        # P⁺ = P − Vᵀ V; few: a batched solve, X = S⁻¹ H P. Same algebra, whichever is faster.
        if b * k >= _WHITEN_MIN_BATCH:
            V = _whiten(S, HP)
            X = V
        else:
            V = HP
            X = np.linalg.solve(S, HP)
        tr = np.trace(P, axis1=-2, axis2=-1) - np.einsum("bkij,bkij->bk", V, X)
        if not full:
            return child_means, None, tr
        P = P - np.swapaxes(V, -1, -2) @ X
        P = 0.5 * (P + np.swapaxes(P, -1, -2))
        return child_means, P, tr

    def bounds(self, means: np.ndarray, covs: np.ndarray, steps_left: int) -> np.ndarray:
        """:func:`final_trace_lower_bound` for a batch (B, n), (B, n, n); returns (B,) traces."""
        b, n, m = means.shape[0], self.n, self.m
        s = int(steps_left)
        pose = means[:, :POSE_DIM]
        vt = self.v * self.dt
        # (2') The first remaining step's turn-rate noise, whatever the control.
        covs = covs.copy()
        covs[:, 2, 2] += self.sigma[1, 1] * self.dt**2
        # (5) Discs holding the robot's position after k = 1..s more steps, relative to p_d.
        j = np.arange(1, s + 1)
        half = np.minimum(j * (self.gamma_max - self.gamma_min) * self.dt / 2.0, math.pi / 2.0)
        theta = pose[:, 2:3] + j[None, :] * (self.gamma_max + self.gamma_min) * self.dt / 2.0  # (B, s)
        step_len = vt * np.cos(half)[None, :]
        centre = np.stack([np.cumsum(step_len * np.cos(theta), 1), np.cumsum(step_len * np.sin(theta), 1)], -1)
        radius = np.cumsum(vt * np.sin(half))  # (s,)
        if m == 0:
            w_rr, beacon_part = covs[:, :POSE_DIM, :POSE_DIM], np.zeros(b)
        else:
            bxy = means[:, POSE_DIM:].reshape(b, m, 2)
            w = bxy - pose[:, None, :2]  # (B, m, 2), at the node
            # P Kᵀ and K P Kᵀ from K's structure: K_i = [−I₂, (w_y, −w_x)ᵀ | I₂ at beacon i].
            hc = np.stack([w[..., 1], -w[..., 0]], axis=-1)  # (B, m, 2)
            PKt = (
                covs[:, :, POSE_DIM:].reshape(b, n, m, 2)
                - covs[:, :, None, 0:2]
                + covs[:, :, 2, None, None] * hc[:, None, :, :]
            ).reshape(b, n, 2 * m)
            KPKt = (
                PKt[:, POSE_DIM:, :].reshape(b, m, 2, 2 * m)
                - PKt[:, None, 0:2, :]
                + hc[..., None] * PKt[:, None, None, 2, :]
            ).reshape(b, 2 * m, 2 * m)
            wk = bxy[:, :, None, :] - (pose[:, None, None, :2] + centre[:, None, :, :])  # (B, m, s, 2)
            rk = np.hypot(wk[..., 0], wk[..., 1])
            u0, u1 = wk[..., 0] / rk, wk[..., 1] / rk  # unit robot→beacon at each disc's centre
            a = 1.0 / self.sr2
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                S = radius[None, None, :] / rk  # sin of the cone's half-angle, (B, m, s)
                reach = np.any(S >= 1.0, axis=2)  # (B, m): the robot could reach this beacon
                infinite = np.any(reach, axis=1)
                S = np.minimum(S, 1.0)
                ck = np.maximum(1.0 / (self.sb2 * (rk - radius[None, None, :]) ** 2) - a, 0.0)
                c0 = np.maximum(1.0 / (self.sb2 * rk**2) - a, 0.0)
                # Loewner bound (5): m mᵀ ⪯ (S²/t) u uᵀ + ((1−S²)/(1−t)) u⊥u⊥ᵀ, t = √S.
                t = np.sqrt(S)
                p_coef = np.where(S > 0.0, ck * S * t, 0.0)  # S²/√S
                # (1 − S²)/(1 − t) = (1 + t)(1 + S), finite as S → 1.
                q_coef = np.where(S > 0.0, ck * (1.0 + t) * (1.0 + S), ck)
            # A beacon the robot could reach gets infinite information (Ω⁻¹ = 0 below); keep its
            # placeholder finite. Every other beacon keeps its full coefficients.
            p_coef = np.where(reach[..., None], 0.0, p_coef)
            q_coef = np.where(reach[..., None], 0.0, q_coef)
            # Ω_up and Ω₀ per beacon (2×2, in world axes), u⊥ = (−u1, u0).
            up0, up1 = -u1, u0
            o_up = np.stack(
                [
                    s * a + np.sum(p_coef * u0 * u0 + q_coef * up0 * up0, -1),
                    np.sum(p_coef * u0 * u1 + q_coef * up0 * up1, -1),
                    s * a + np.sum(p_coef * u1 * u1 + q_coef * up1 * up1, -1),
                ],
                -1,
            )  # (B, m, 3): xx, xy, yy
            c0s = np.where(np.isfinite(c0), c0, 0.0)
            o_0 = np.stack(
                [s * a + np.sum(c0s * up0 * up0, -1), np.sum(c0s * up0 * up1, -1), s * a + np.sum(c0s * up1 * up1, -1)], -1
            )
            both = np.concatenate([_inv2(o_up), _inv2(o_0)], axis=0)  # (2B, m, 2, 2)
            both[:b][reach] = 0.0  # Ω_up⁻¹ = 0: infinite information for a reachable beacon
            T = np.concatenate([KPKt, KPKt], axis=0)
            idx = np.arange(m)
            for r in range(2):
                for c in range(2):
                    T[:, 2 * idx + r, 2 * idx + c] += both[:, :, r, c]
            PKt2 = np.concatenate([PKt, PKt], axis=0)
            Y = np.linalg.solve(T, np.swapaxes(PKt2, -1, -2))  # (2B, 2m, n)
            # tr(W_bb) for both, W_up's robot block.
            red = np.einsum("bir,bri->b", PKt2[:, POSE_DIM:, :], Y[:, :, POSE_DIM:])
            tr_bb = np.trace(covs[:, POSE_DIM:, POSE_DIM:], axis1=-2, axis2=-1)
            tr_up, tr_0 = tr_bb - red[:b], tr_bb - red[b:]
            w_rr = covs[:, :POSE_DIM, :POSE_DIM] - PKt[:, :POSE_DIM, :] @ Y[:b, :, :POSE_DIM]
            # (6) Supporting hyperplane of the convex f_b(Ω) at Ω₀: gradient blocks G_ii = Z_iᵀ Z_i,
            # Z = E_b W₀ Kᵀ = E_b (P Kᵀ − P Kᵀ T₀⁻¹ K P Kᵀ).
            Z = (PKt[:, POSE_DIM:, :] - np.swapaxes(Y[b:, :, POSE_DIM:], -1, -2) @ KPKt).reshape(b, 2 * m, m, 2)
            g00 = np.einsum("brm,brm->bm", Z[..., 0], Z[..., 0])[:, :, None]
            g01 = np.einsum("brm,brm->bm", Z[..., 0], Z[..., 1])[:, :, None]
            g11 = np.einsum("brm,brm->bm", Z[..., 1], Z[..., 1])[:, :, None]
            A = g00 * up0 * up0 + 2.0 * g01 * up0 * up1 + g11 * up1 * up1  # e₁ = u⊥
            C = g00 * u0 * u0 + 2.0 * g01 * u0 * u1 + g11 * u1 * u1  # e₂ = −u
            Bc = -(g00 * up0 * u0 + g01 * (up0 * u1 + up1 * u0) + g11 * up1 * u1)
            mid, dev = 0.5 * (A + C), 0.5 * (A - C)
            amp = np.hypot(dev, Bc)
            psi = np.abs(np.arctan2(Bc, dev))
            two_alpha = 2.0 * np.arcsin(S)
            top = mid + np.where(psi <= two_alpha, amp, amp * np.cos(np.maximum(psi - two_alpha, 0.0)))
            with np.errstate(invalid="ignore"):
                gain = np.sum(ck * top - c0s * A, axis=(1, 2))
            lin = np.where(infinite | ~np.isfinite(gain), -np.inf, tr_0 - gain)
            beacon_part = np.maximum(tr_up, lin)
        # Robot block: tr(Φ_r W_rr Φ_rᵀ) minimised over e = JΔ in the last step's disc.
        wxx, wyy, wff = w_rr[:, 0, 0], w_rr[:, 1, 1], w_rr[:, 2, 2]
        g = w_rr[:, :2, 2]  # (B, 2)
        ec = np.stack([-centre[:, -1, 1], centre[:, -1, 0]], axis=-1)
        big_r = radius[-1]
        wff_safe = np.maximum(wff, np.finfo(float).tiny)
        e_star = -g / wff_safe[:, None]
        off = e_star - ec
        dist = np.hypot(off[:, 0], off[:, 1])
        scale = np.where(dist > big_r, big_r / np.maximum(dist, np.finfo(float).tiny), 1.0)
        e = ec + off * scale[:, None]
        robot_shift = 2.0 * np.sum(e * g, -1) + wff * np.sum(e * e, -1)
        return beacon_part + wxx + wyy + wff + robot_shift

def _whiten(S: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """``L⁻¹ Y`` for a batch, ``S = L Lᵀ`` (LAPACK Cholesky, then forward substitution by rows).

    Faster than a batched general solve for many small systems, and ``S`` is SPD here
    (``H P Hᵀ + R`` with ``R`` positive definite).
    """
    L = np.linalg.cholesky(S)
    V = np.empty_like(Y)
    for j in range(S.shape[-1]):
        acc = Y[..., j, :]
        if j:
            acc = acc - np.einsum("...i,...ik->...k", L[..., j, :j], V[..., :j, :])
        V[..., j, :] = acc / L[..., j, j, None]
    return V


def _inv2(o: np.ndarray) -> np.ndarray:
    """Inverses of symmetric 2×2 matrices given as ``[..., (xx, xy, yy)]``; shape ``[..., 2, 2]``."""
    det = o[..., 0] * o[..., 2] - o[..., 1] ** 2
    out = np.empty(o.shape[:-1] + (2, 2))
    out[..., 0, 0] = o[..., 2] / det
    out[..., 1, 1] = o[..., 0] / det
    out[..., 0, 1] = out[..., 1, 0] = -o[..., 1] / det
    return out


def _woodbury(covs: np.ndarray, Kmat: np.ndarray, omega_inv: np.ndarray) -> np.ndarray:
    """``(P⁻¹ + Kᵀ Ω K)⁻¹ = P − P Kᵀ (K P Kᵀ + Ω⁻¹)⁻¹ K P``, Ω block-diagonal given by its inverse blocks."""
    m = omega_inv.shape[1]
    PKt = covs @ np.swapaxes(Kmat, -1, -2)
    T = Kmat @ PKt
    idx = np.arange(m)
    for j in range(2):
        for a in range(2):
            T[:, 2 * idx + j, 2 * idx + a] += omega_inv[:, :, j, a]
    return covs - PKt @ np.linalg.solve(T, np.swapaxes(PKt, -1, -2))

def _visible(sensor: RangeBearingSensor, d: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Assumption II at predicted poses: (B, K, m) booleans from the relative vectors ``d``."""
    r = np.hypot(d[..., 0], d[..., 1])
    ok = (r <= sensor.max_range_m) & (r >= sensor.min_range_m) & (r > 0.0)
    if sensor.fov_rad < 2.0 * math.pi:
        bearing = wrap_angle(np.arctan2(d[..., 1], d[..., 0]) - heading[..., None])
        ok &= np.abs(bearing) <= 0.5 * sensor.fov_rad
    return ok


def _check(owner: str, estimate, model, horizon_steps) -> int:
    if not isinstance(estimate, SlamEstimate):
        raise SlamArgumentError(f"{owner}: estimate must be a SlamEstimate, got {type(estimate).__name__}")
    if not isinstance(model, PlanningModel):
        raise SlamArgumentError(f"{owner}: model must be a PlanningModel, got {type(model).__name__}")
    return count(owner, "horizon_steps", horizon_steps)


def plan_sequence(
    estimate: SlamEstimate, model: PlanningModel, horizon_steps: int, use_bound: bool | None = None
) -> PlanResult:
    """The exact minimiser of ``tr(P_N)/M`` over ``Γ^N`` under zero innovations (see the module doc).

    Level by level with prefix sharing (every tree node propagated once, in batches) and
    branch and bound on :func:`final_trace_lower_bound`. ``use_bound``: True, False, or None
    (default) for on from horizons of :data:`BOUND_AUTO_MIN_HORIZON` steps. The answer is the
    same either way; only the time differs.
    """
    N = _check("plan_sequence", estimate, model, horizon_steps)
    if use_bound is None:
        use_bound = N >= BOUND_AUTO_MIN_HORIZON
    tree = _Tree(model, estimate.n_beacons)
    k = tree.k
    mean0 = np.asarray(estimate.mean)[None]
    cov0 = np.asarray(estimate.cov)[None]
    nodes = pruned = 0
    incumbent = math.inf
    means, covs = mean0, cov0
    prefixes = np.zeros((1, 0), dtype=np.int64)
    for depth in range(1, N + 1):
        last = depth == N
        parts = []
        step = max(1, _CHUNK_CHILDREN // k)
        for lo in range(0, means.shape[0], step):
            cm, cp, tr = tree.children(means[lo : lo + step], covs[lo : lo + step], full=not last)
            parts.append((cm.reshape(-1, tree.n), None if last else cp.reshape(-1, tree.n, tree.n), tr.reshape(-1)))
        b = means.shape[0]
        nodes += b * k
        prefixes = np.concatenate([np.repeat(prefixes, k, axis=0), np.tile(np.arange(k), b)[:, None]], axis=1)
        traces = np.concatenate([p[2] for p in parts])
        if last:
            break
        means = np.concatenate([p[0] for p in parts])
        covs = np.concatenate([p[1] for p in parts])
        if use_bound and BOUND_MIN_STEPS <= N - depth <= BOUND_MAX_STEPS:
            # Incumbent: greedy completions of the first bounded level's best nodes. Each is a
            # leaf of the tree, so its trace is an upper bound on the optimum (pruning stays exact).
            if math.isinf(incumbent):
                best = np.argsort(traces, kind="stable")[:k]
                value, used = _greedy_dives(tree, means[best], covs[best], N - depth)
                incumbent = min(incumbent, value)
                nodes += used
            lb = np.concatenate(
                [tree.bounds(means[lo : lo + _CHUNK_CHILDREN], covs[lo : lo + _CHUNK_CHILDREN], N - depth)
                 for lo in range(0, means.shape[0], _CHUNK_CHILDREN)]
            )
            keep = ~(lb > incumbent * (1.0 + PRUNE_MARGIN))
            pruned += int(np.count_nonzero(~keep))
            means, covs, prefixes = means[keep], covs[keep], prefixes[keep]
    # np.argmin takes the first minimum and the leaves are in lexicographic order of Γ's indices.
    j = int(np.argmin(traces))
    seq = tuple(model.turn_rates_radps[i] for i in prefixes[j])
    return PlanResult(seq, float(traces[j]) / estimate.n_states, N, nodes, pruned)

def _greedy_dives(tree: _Tree, means: np.ndarray, covs: np.ndarray, steps: int) -> tuple[float, int]:
    """Complete each node greedily for ``steps`` steps (batched); the best final trace and the cost."""
    used = 0
    rows = np.arange(means.shape[0])
    for d in range(steps):
        cm, cp, tr = tree.children(means, covs, full=d < steps - 1)
        used += tr.size
        j = np.argmin(tr, axis=1)
        if d < steps - 1:
            means, covs = cm[rows, j], cp[rows, j]
    return float(tr[rows, j].min()), used


def predicted_estimate(estimate: SlamEstimate, model: PlanningModel, turn_rates_radps: Sequence[float]) -> SlamEstimate:
    """The planner's own zero-innovation prediction after a sequence (its batched propagation).

    The search evaluates exactly this for every node; :func:`zero_innovation_rollout` is the
    EKF's answer to the same question, and the two agree (tested).
    """
    if not isinstance(estimate, SlamEstimate) or not isinstance(model, PlanningModel):
        raise SlamArgumentError("predicted_estimate: needs a SlamEstimate and a PlanningModel")
    mu, P = np.asarray(estimate.mean)[None], np.asarray(estimate.cov)[None]
    for g in turn_rates_radps:
        tree = _Tree(model, estimate.n_beacons, gammas=[number("predicted_estimate", "turn rate", g)])
        cm, cp, _ = tree.children(mu, P, full=True)
        mu, P = cm[:, 0], cp[:, 0]
    return SlamEstimate(mu[0], P[0], estimate.beacon_ids)


def zero_innovation_rollout(
    estimate: SlamEstimate, model: PlanningModel, turn_rates_radps: Sequence[float]
) -> list[SlamEstimate]:
    """The estimates after each step of a sequence when every innovation is zero (Assumption III).

    Runs the EKF itself (:func:`~testbed.slam.ekf.predict` and :func:`~testbed.slam.ekf.update`
    with the predicted measurements of the beacons predicted to be visible), so it is the
    independent reference for the planner's own batched propagation.
    """
    if not isinstance(estimate, SlamEstimate) or not isinstance(model, PlanningModel):
        raise SlamArgumentError("zero_innovation_rollout: needs a SlamEstimate and a PlanningModel")
    out = []
    est = estimate
    for g in turn_rates_radps:
        est = predict(est, model.motion, model.speed_mps, float(g))
        out.append(est)
        if est.n_beacons:
            pose, beacons = est.pose, est.beacons_xy
            z = model.sensor.measure(pose, beacons)
            seen = model.sensor.visible(pose, beacons)
            obs = [
                BeaconObservation(bid, float(z[i, 0]), float(z[i, 1]))
                for i, bid in enumerate(est.beacon_ids)
                if seen[i]
            ]
            est = update(est, model.sensor, obs)
            out[-1] = est
    return out


def brute_force_plan(estimate: SlamEstimate, model: PlanningModel, horizon_steps: int) -> PlanResult:
    """Every sequence of ``Γ^N`` rolled out from scratch with the EKF: the reference for tests.

    Cost ``N |Γ|^N`` EKF steps; ties go to the sequence first in lexicographic order of ``Γ``.
    """
    N = _check("brute_force_plan", estimate, model, horizon_steps)
    k = len(model.turn_rates_radps)
    best_value, best_seq = math.inf, None
    for idx in np.ndindex(*([k] * N)):
        seq = [model.turn_rates_radps[j] for j in idx]
        value = float(np.trace(zero_innovation_rollout(estimate, model, seq)[-1].cov))
        if value < best_value:
            best_value, best_seq = value, tuple(seq)
    return PlanResult(best_seq, best_value / estimate.n_states, N, N * k**N, 0)


def final_trace_lower_bound(estimate: SlamEstimate, model: PlanningModel, steps_left: int) -> float:
    """A lower bound on ``tr(P_N)`` after ``steps_left`` more zero-innovation steps, for *any* controls.

    **Notation.** The node has mean ``x_d`` (pose ``p_d``, heading ``φ_d``) and covariance ``P_d``
    after its update; ``s = steps_left``; speed ``v``, step ``T``; turn rates in
    ``[γ_lo, γ_hi]`` (the range of ``Γ``); ``a = 1/σ_r²``, ``b(r) = 1/(σ_θ² r²)``;
    ``e_φ`` the heading axis. Discs ``D_k``, ``k = 1..s``: centre ``p_d + c_k``, radius ``ρ_k``,
    ``c_k = Σ_{j≤k} vT cos h_j (cos θ_j, sin θ_j)``, ``ρ_k = Σ_{j≤k} vT sin h_j``,
    ``θ_j = φ_d + jT(γ_lo + γ_hi)/2``, ``h_j = min(jT(γ_hi − γ_lo)/2, π/2)``. Per beacon ``i``
    and step ``k``: ``w̃ = b_i − p_d − c_k``, ``r̃ = |w̃|``, ``u = w̃/r̃``, ``u⊥`` = ``u`` turned
    left, ``S = ρ_k/r̃`` (the beacon is *reachable* if ``S ≥ 1``), ``c_k = max(b(r̃ − ρ_k) − a, 0)``,
    ``c⁰_k = max(b(r̃) − a, 0)``. ``K`` (2m × n) stacks ``K_i = [−I₂, (w_y, −w_x)ᵀ | I₂ at
    beacon i]``, ``w = b_i − p_d``. ``P' = P_d + σ_γ² T² e_φ e_φᵀ`` and
    ``W(Ω) = (P'⁻¹ + Kᵀ Ω K)⁻¹ = P' − P' Kᵀ (K P' Kᵀ + Ω⁻¹)⁻¹ K P'`` for block-diagonal ``Ω``.

    **Claim.** For every sequence of ``s`` turn rates in ``[γ_lo, γ_hi]``,
    ``tr P_N ≥ max(B_T, B_L) + B_r`` where

    - ``B_T = tr W(Ω↑)_bb``, ``Ω↑_i = s a I + Σ_k c_k (S^{3/2} u uᵀ + (1 + √S)(1 + S) u⊥u⊥ᵀ)``,
      and ``Ω↑_i⁻¹ = 0`` for a reachable beacon;
    - ``B_L = tr W₀_bb − Σ_{i,k} [c_k max_{m ∈ C_ik} mᵀ G_i m − c⁰_k u⊥ᵀ G_i u⊥]`` (``−∞`` if
      a beacon is reachable), ``W₀ = W(Ω⁰)``, ``Ω⁰_i = s a I + Σ_k c⁰_k u⊥u⊥ᵀ``, ``G_i`` the
      i-th diagonal 2×2 block of ``K W₀ E_bᵀ E_b W₀ Kᵀ`` (``E_b`` selects the beacons), ``C_ik``
      the unit vectors within ``arcsin S`` of ``u⊥``;
    - ``B_r = min_{e ∈ J D_s − J p_d} W_xx + W_yy + W_φφ + 2 eᵀ(W_xφ, W_yφ) + W_φφ |e|²`` with
      ``W = W(Ω↑)``, ``J`` the quarter turn.

    **Proof.**
    (1) With zero innovations the means follow the controls exactly, so ``F_k``, ``G_k``, ``H_k``
    are fixed by the controls and ``P`` obeys the Riccati recursion; in information form
    ``I_{k+1} = (F_k P_k F_kᵀ + Q_k)⁻¹ + H_{k+1}ᵀ R⁻¹ H_{k+1}``.
    (2) ``Q_k ⪰ 0`` and ``det F_k = 1`` give ``(F P Fᵀ + Q)⁻¹ ⪯ F⁻ᵀ I F⁻¹``; both sides are
    monotone in ``I`` (Loewner order), so by induction ``I_N`` is below the recursion with less
    process noise and more measurement information. For the first step keep part of the noise:
    ``F P Fᵀ + G Σ Gᵀ = F (P + F⁻¹G Σ GᵀF⁻ᵀ) Fᵀ`` and ``F⁻¹G = [[T cos, 0], [T sin, 0], [0, T]]``,
    so ``F⁻¹G Σ GᵀF⁻ᵀ = σ_v²T² (cos, sin, 0)(·)ᵀ + σ_γ²T² e_φe_φᵀ ⪰ σ_γ²T² e_φe_φᵀ`` for every
    heading: start from ``P'`` and drop all other process noise.
    (3) Range and bearing depend on ``x`` only through ``ρ_i = R(−φ)(b_i − p)``, the beacon in the
    robot frame (``r = |ρ|``, ``θ = atan2 ρ``). So ``H_i = H̃_i R(−φ) K_i`` and
    ``H_iᵀ R⁻¹ H_i = K_iᵀ Ω_ik K_i`` with ``Ω_ik = a u_k u_kᵀ + b(r_k) u_k⊥u_k⊥ᵀ``, ``u_k`` the
    world direction robot→beacon and ``r_k`` the range at step ``k`` (``K`` at step ``k``).
    Beacons out of view (range limit, field of view) add nothing, which is less.
    (4) ``ρ_i`` at step ``k+1`` is ``R(−γT)(ρ_i − δ)``, a function of ``ρ_i`` at step ``k``; the
    chain rule at the mean gives ``K_{k+1} F_k = K_k``. So every transported measurement term is
    ``Φ⁻ᵀ K_dᵀ Ω_k K_d Φ⁻¹`` with ``Φ = F_{N−1}⋯F_d``, and ``P_N ⪰ Φ W(Ω_tot) Φᵀ``,
    ``Ω_tot = Σ_k Ω_k``.
    (5) Where the robot can be: after ``j`` steps its heading is in ``φ_d + jT[γ_lo, γ_hi]``, so
    its ``j``-th displacement lies on an arc of radius ``vT`` and half-angle ``h_j`` about
    ``θ_j``, inside the disc of centre ``vT cos h_j (cos θ_j, sin θ_j)`` and radius
    ``vT sin h_j``; a sum of discs is a disc, so ``p_k ∈ D_k``. Seen from beacon ``i``, ``D_k``
    lies within ``arcsin S`` of the direction to its centre and at range ``≥ r̃ − ρ_k``. Hence
    ``Ω_ik = a I + (b(r_k) − a) m mᵀ``, ``m = u_k⊥ ∈ C_ik``, and ``b(r_k) − a ≤ c_k``.
    (6) ``B_T``: write ``m = (−sin ϑ, cos ϑ)`` in the basis ``(u, u⊥)``, ``sin²ϑ ≤ S²``, and
    ``t = √S ∈ [S², 1)``. ``mᵀ diag(S²/t, (1 − S²)/(1 − t))⁻¹ m`` is linear in ``sin²ϑ``, equal
    to ``(1 − t)/(1 − S²) ≤ 1`` at 0 and to 1 at ``S²``; so ``m mᵀ ⪯ S^{3/2} u uᵀ +
    (1 + √S)(1 + S) u⊥u⊥ᵀ``. Summing, ``Ω_tot ⪯ Ω↑``; ``W`` is decreasing in ``Ω``.
    (7) ``B_L``: ``f(Ω) = tr E_b W(Ω) E_bᵀ`` is convex on ``Ω ⪰ 0`` (``X ↦ tr C X⁻¹ Cᵀ`` is
    convex and ``X = P'⁻¹ + KᵀΩK`` is affine) with gradient ``−K W Eᵀ E W Kᵀ``; the supporting
    hyperplane at ``Ω⁰`` gives ``f(Ω_tot) ≥ f(Ω⁰) − Σ_i tr G_i (Ω_tot,i − Ω⁰_i)``, and
    ``tr G_i Ω_ik ≤ a tr G_i + c_k max_{C_ik} mᵀ G_i m`` since ``G_i ⪰ 0``. (The maximum of a
    2×2 quadratic form over an arc of directions is closed-form.)
    (8) ``Φ`` is the identity on the beacons, so the beacon block of ``Φ W Φᵀ`` is ``W_bb``; on
    the robot it is ``[[1, 0, −Δy], [0, 1, Δx], [0, 0, 1]]``, ``Δ = p_N − p_d ∈ D_s − p_d``, so
    the robot block's trace is the quadratic in ``e = JΔ`` of ``B_r``, at least its minimum over
    the disc. Add the two blocks. ∎

    How tight it is: within a few per cent over one or two steps, looser further out (it drops
    process noise and grants bearing-quality information over a cone that widens with the turn
    range); the search uses it only to skip subtrees, 2 to 5 steps from the leaves.
    """
    s = count("final_trace_lower_bound", "steps_left", steps_left)
    if not isinstance(estimate, SlamEstimate) or not isinstance(model, PlanningModel):
        raise SlamArgumentError("final_trace_lower_bound: needs a SlamEstimate and a PlanningModel")
    tree = _Tree(model, estimate.n_beacons)
    return float(tree.bounds(np.asarray(estimate.mean)[None], np.asarray(estimate.cov)[None], s)[0])
