"""The feasible set of one sensor's next position and its target-facing boundary (Z §III-D, §IV).

Everything is in coordinates relative to the predicted target ``p̂_T(k+1|k)`` (the origin O),
in metres. With ``c = p_S(k) − p̂_T(k+1|k)``, the next relative position ``s`` must satisfy

    ‖s − c‖ ≤ r,   r = min(v_max δt, ‖c‖)   (speed limit; circle C_r around C)
    ‖s‖ ≥ ρ                                   (keep-out; circle C_ρ around O)

By Lemma 3 the optimum of the single-sensor problem lies on Θ, the part of the boundary of this
set that faces the target. Θ is a chain of circular arcs; which ones depends on the case
(Z Fig. 3): I: ``ρ ≤ ‖c‖ − r``, arc A-D-B of C_r between the tangent points; II:
``√(‖c‖² − r²) < ρ ≤ ‖c‖ + r``, arc E-G-F of C_ρ; III: ``‖c‖ − r < ρ ≤ √(‖c‖² − r²)``, arcs
A-E (C_r), E-G-F (C_ρ), F-B (C_r); IV: ``ρ > ‖c‖ + r``, the set is empty.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from . import _kernels
from ._checks import finite_nonnegative, finite_positive, vector
from .errors import TrackingArgumentError

__all__ = [
    "FeasibleCase",
    "Arc",
    "step_radius",
    "classify",
    "facing_boundary",
    "case_iv_point",
    "closest_point_to_target",
    "is_feasible",
    "project_to_feasible",
    "boundary_grid",
    "random_boundary_point",
]

_TWO_PI = 2.0 * math.pi


class FeasibleCase(IntEnum):
    """The four shapes of the feasible set (Z Fig. 3)."""

    I = 1  # noqa: E741 (the paper's numbering)
    II = 2
    III = 3
    IV = 4


@dataclass(frozen=True)
class Arc:
    """A circular arc ``center + radius·(cos α, sin α)``, α from ``start_rad`` over ``sweep_rad``.

    ``sweep_rad`` is signed (negative: clockwise) so that the arcs of Θ chain end to start.
    ``on_step_circle`` tells C_r (speed limit) from C_ρ (keep-out).
    """

    center: tuple[float, float]
    radius: float
    start_rad: float
    sweep_rad: float
    on_step_circle: bool

    @property
    def length(self) -> float:
        """Arc length in metres."""
        return self.radius * abs(self.sweep_rad)

    def point(self, fraction) -> np.ndarray:
        """Points at the given fractions (scalar or (n,)) of the arc, shape (2,) or (n, 2)."""
        alpha = self.start_rad + np.asarray(fraction, dtype=float) * self.sweep_rad
        return self.at_angle(alpha)

    def at_angle(self, alpha) -> np.ndarray:
        """Points of the whole circle at angles ``alpha`` (rad), shape (2,) or (n, 2)."""
        alpha = np.asarray(alpha, dtype=float)
        pts = np.stack([np.cos(alpha), np.sin(alpha)], axis=-1) * self.radius
        return pts + np.asarray(self.center)

    def contains_angle(self, alpha, tol_rad: float = 1e-9) -> np.ndarray:
        """Whether angles ``alpha`` (rad, any branch) lie on the arc, to ``tol_rad``."""
        sign = 1.0 if self.sweep_rad >= 0.0 else -1.0
        d = np.mod(sign * (np.asarray(alpha, dtype=float) - self.start_rad), _TWO_PI)
        return (d <= abs(self.sweep_rad) + tol_rad) | (d >= _TWO_PI - tol_rad)


def step_radius(c_norm: float, max_step: float) -> float:
    """``r = min(v_max δt, ‖c‖)`` (Z 23): a sensor never plans to jump past the target."""
    return min(float(max_step), float(c_norm))


def classify(c_norm: float, r: float, rho: float) -> FeasibleCase:
    """Which of the four cases (Z §IV A–D) the feasible set is in."""
    if rho > c_norm + r:
        return FeasibleCase.IV
    if rho <= c_norm - r:
        return FeasibleCase.I
    if rho * rho > c_norm * c_norm - r * r:
        return FeasibleCase.II
    return FeasibleCase.III


def _clip_acos(x: float) -> float:
    return math.acos(max(-1.0, min(1.0, x)))


def _check_geometry(owner: str, c, r, rho) -> tuple[np.ndarray, float, float]:
    c = vector(owner, "c", c, 2)
    r = finite_nonnegative(owner, "r", r)
    rho = finite_positive(owner, "rho", rho)
    if r > math.hypot(c[0], c[1]) * (1.0 + 1e-12) + 1e-15:
        raise TrackingArgumentError(
            f"{owner}: r={r!r} exceeds ‖c‖={math.hypot(c[0], c[1])!r}; "
            "use step_radius() to apply r = min(v_max δt, ‖c‖)"
        )
    return c, r, rho


def facing_boundary(c, r: float, rho: float) -> tuple[Arc, ...]:
    """Θ, the target-facing boundary of the feasible set, as a chain of arcs (Z Fig. 3).

    Args:
        c: (2,) current sensor position relative to the predicted target, m.
        r: step radius ``min(v_max δt, ‖c‖)``, m.
        rho: keep-out radius ρ > 0, m.

    Returns:
        The arcs in chain order A→…→B; empty in case IV.
    """
    c, r, rho = _check_geometry("facing_boundary", c, r, rho)
    return _facing_boundary(c, r, rho)


def _facing_boundary(c: np.ndarray, r: float, rho: float) -> tuple[Arc, ...]:
    """:func:`facing_boundary` on checked arguments (the baselines call it every step)."""
    n = math.hypot(c[0], c[1])
    case = classify(n, r, rho)
    if case is FeasibleCase.IV:
        return ()
    phi_c = math.atan2(c[1], c[0])
    centre = (float(c[0]), float(c[1]))
    # Tangent points seen from C: angle π ± β from the direction of c, cos β = r/‖c‖.
    beta = _clip_acos(r / n) if n > 0.0 else 0.0
    if case is FeasibleCase.I:
        return (Arc(centre, r, phi_c + math.pi + beta, -2.0 * beta, True),)
    # Intersections E, F of C_r and C_ρ: angle ∓ω seen from O, π ± β_E seen from C.
    omega = _clip_acos((rho * rho + n * n - r * r) / (2.0 * rho * n))
    keepout = Arc((0.0, 0.0), rho, phi_c - omega, 2.0 * omega, False)
    if case is FeasibleCase.II:
        return (keepout,)
    beta_e = _clip_acos((n * n + r * r - rho * rho) / (2.0 * n * r))
    side = beta - beta_e
    return (
        Arc(centre, r, phi_c + math.pi + beta, -side, True),
        keepout,
        Arc(centre, r, phi_c + math.pi - beta_e, -side, True),
    )


def case_iv_point(c, r: float) -> np.ndarray:
    """Case IV (empty set): move straight away from the target by ``r`` (Z 61)."""
    c = np.asarray(c, dtype=float)
    n = math.hypot(c[0], c[1])
    if n == 0.0:
        # Sitting on the prediction: no direction is better than another, so stay (r = 0 anyway).
        return c.copy()
    return c * ((n + r) / n)


def closest_point_to_target(c, r: float, rho: float) -> np.ndarray:
    """Feasible point closest to the predicted target: the rule for a sensor that sees nothing.

    (Z Remark 2): a sensor with ``κ_d = κ_θ = 0`` moves towards ``p̂_T(k+1|k)`` while respecting
    both constraints: to D (``‖c‖ − r`` along c) if that keeps ρ, else to G (ρ along c); in case IV
    it moves away as :func:`case_iv_point`.
    """
    c, r, rho = _check_geometry("closest_point_to_target", c, r, rho)
    n = math.hypot(c[0], c[1])
    if classify(n, r, rho) is FeasibleCase.IV:
        return case_iv_point(c, r)
    return c * (max(n - r, rho) / n)


def is_feasible(s, c, r: float, rho: float, tol_m: float = 1e-9) -> np.ndarray:
    """Whether points ``s`` ((2,) or (n, 2)) satisfy both constraints to ``tol_m``."""
    s = np.asarray(s, dtype=float)
    c = np.asarray(c, dtype=float)
    return (np.linalg.norm(s - c, axis=-1) <= r + tol_m) & (
        np.linalg.norm(s, axis=-1) >= rho - tol_m
    )


def project_to_feasible(p, c, r: float, rho: float) -> np.ndarray:
    """The feasible point nearest to ``p`` (Euclidean), used by the projected gradient baseline.

    The set is not convex, so the projection is found among the few points where it can be:
    ``p`` itself, the radial projections onto C_r and C_ρ, and the corners E, F. In case IV the
    case-IV point is returned.
    """
    p = vector("project_to_feasible", "p", p, 2)
    c, r, rho = _check_geometry("project_to_feasible", c, r, rho)
    return np.array(_kernels.project(float(p[0]), float(p[1]), float(c[0]), float(c[1]), r, rho))


def _chain_points(arcs: tuple[Arc, ...], distances: np.ndarray) -> np.ndarray:
    lengths = np.array([arc.length for arc in arcs])
    bounds = np.concatenate([[0.0], np.cumsum(lengths)])
    idx = np.clip(np.searchsorted(bounds, distances, side="right") - 1, 0, len(arcs) - 1)
    out = np.empty((distances.size, 2))
    for i, arc in enumerate(arcs):
        on = idx == i
        if not on.any():
            continue
        if lengths[i] == 0.0:
            frac = np.zeros(int(on.sum()))
        else:
            frac = np.minimum(1.0, (distances[on] - bounds[i]) / lengths[i])
        out[on] = arc.point(frac)
    return out


def _chain_point(arcs: tuple[Arc, ...], dist: float) -> np.ndarray:
    """:func:`_chain_points` for one distance, without the arrays (RM draws one per sensor)."""
    bounds = [0.0]
    for arc in arcs:
        bounds.append(bounds[-1] + arc.length)
    i = min(max(bisect.bisect_right(bounds, dist) - 1, 0), len(arcs) - 1)
    arc = arcs[i]
    frac = 0.0 if arc.length == 0.0 else min(1.0, (dist - bounds[i]) / arc.length)
    alpha = arc.start_rad + frac * arc.sweep_rad
    return np.array([math.cos(alpha) * arc.radius + arc.center[0], math.sin(alpha) * arc.radius + arc.center[1]])


def boundary_grid(arcs: tuple[Arc, ...], n_cells: int) -> np.ndarray:
    """Θ cut into ``n_cells`` arcs of equal length: the ``n_cells + 1`` cut points, (n, 2).

    The grid of the exhaustive-search baseline (Z §VI: 24 cells per sensor).
    """
    if not isinstance(n_cells, (int, np.integer)) or isinstance(n_cells, bool) or n_cells < 1:
        raise TrackingArgumentError(f"boundary_grid: n_cells must be an int >= 1, got {n_cells!r}")
    if not arcs:
        raise TrackingArgumentError("boundary_grid: the boundary is empty (case IV)")
    total = sum(arc.length for arc in arcs)
    return _chain_points(arcs, np.linspace(0.0, total, int(n_cells) + 1))


def random_boundary_point(arcs: tuple[Arc, ...], rng: np.random.Generator) -> np.ndarray:
    """A point of Θ drawn uniformly by arc length (the random-motion baseline), (2,)."""
    if not isinstance(rng, np.random.Generator):
        raise TrackingArgumentError(
            f"random_boundary_point: rng must be a numpy.random.Generator, got {type(rng).__name__}"
        )
    if not arcs:
        raise TrackingArgumentError("random_boundary_point: the boundary is empty (case IV)")
    total = sum(arc.length for arc in arcs)
    return _chain_point(arcs, rng.uniform(0.0, total))
