"""Parameters of the safe coverage control laws, with the thesis defaults.

Every value is a frozen dataclass field with its unit in the docstring. The defaults are the
thesis's experimental parameters (§5.2), taking the DSP code's value where text and code differ
(see the notes on :class:`ProximityParams`). Symbols follow the thesis: ``R``/``r`` avoidance
detection/safety radii, ``R̂`` proximity radius, ``γ`` scaling coefficients of the δ-norm (T 8),
``M``/``R_i`` peak sensing and sensing radius (T 10), ``C*`` the desired coverage (T 13), ``k̂``,
``k^c``, ``k^ω`` the unicycle gains (T 17), (T 20).

All checks raise :class:`ValueError` naming the parameter, the bad value and what was expected.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Mapping
from dataclasses import dataclass, field
from enum import Enum
from types import MappingProxyType

__all__ = [
    "AvoidanceParams",
    "ProximityParams",
    "PairParams",
    "SensingParams",
    "HeadingMode",
    "UnicycleGains",
    "ControllerParams",
    "THESIS_OBSTACLES_M",
]

#: The two thesis obstacles, (x, y) in metres in the 5 m × 5 m domain (DSP code ``xpos_ot``).
THESIS_OBSTACLES_M: tuple[tuple[float, float], ...] = ((1.9, 2.2), (3.1, 4.3))


def _positive(owner: str, name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{owner}: {name} must be a finite number > 0, got {value!r}")


def _non_negative(owner: str, name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
        raise ValueError(f"{owner}: {name} must be a finite number >= 0, got {value!r}")


@dataclass(frozen=True)
class AvoidanceParams:
    """Avoidance objective (T 2)–(T 4), (T 18) for one pair (robot–robot or robot–obstacle).

    Attributes:
        detection_radius_m: ``R_ij``, metres; the objective is zero at or beyond it. Thesis 1.0.
        safety_radius_m: ``r_ij``, metres, ``0 < r < R``; the objective blows up as the distance
            falls to it from above. Thesis 0.5.
        inner_factor: ``k_ij ∈ (0, 1)``, dimensionless; inside the safety radius ``r`` is replaced
            by ``k·r`` (T 18) so the push stays large. Thesis code 0.2.
        gamma: ``γ^a_ij >= 0``, dimensionless weight in the δ-norm (T 8). Thesis 0.025.
        enabled: whether this pair's avoidance objective is on.
        inner_value: the objective's value inside ``r``: ``"thesis"`` (0, as (T 2) and the
            thesis code; the δ-norm then drops the pair's push) or ``"modified"`` (``k·r`` as in
            the gradient, so the push stays); see ``testbed.coverage.objectives``.
    """

    detection_radius_m: float = 1.0
    safety_radius_m: float = 0.5
    inner_factor: float = 0.2
    gamma: float = 0.025
    enabled: bool = True
    inner_value: str = "thesis"

    def __post_init__(self) -> None:
        _positive("AvoidanceParams", "detection_radius_m", self.detection_radius_m)
        _positive("AvoidanceParams", "safety_radius_m", self.safety_radius_m)
        if not self.safety_radius_m < self.detection_radius_m:
            raise ValueError(
                "AvoidanceParams: safety_radius_m must be < detection_radius_m, got "
                f"r={self.safety_radius_m!r}, R={self.detection_radius_m!r}"
            )
        if not (0.0 < self.inner_factor < 1.0):
            raise ValueError(
                f"AvoidanceParams: inner_factor must be in (0, 1), got {self.inner_factor!r}"
            )
        _non_negative("AvoidanceParams", "gamma", self.gamma)
        if self.inner_value not in ("thesis", "modified"):
            raise ValueError(f"AvoidanceParams: inner_value must be 'thesis' or 'modified', got {self.inner_value!r}")


@dataclass(frozen=True)
class ProximityParams:
    """Proximity objective (T 5)–(T 6) for one robot–robot pair.

    Attributes:
        radius_m: ``R̂_ij``, metres: the largest wanted distance for reliable communication; the
            objective is zero within it. It is also the distance within which two robots merge
            their coverage maps. Default 3.0, the DSP code's ``D_PROX`` (commented "was 1.5");
            the thesis text (§5.2) states 1.5.
        gamma: ``γ^p_ij >= 0``, dimensionless weight in the δ-norm (T 8). Thesis 0.075.
        enabled: whether this pair's proximity objective is on (map merging is not affected).
    """

    radius_m: float = 3.0
    gamma: float = 0.075
    enabled: bool = True

    def __post_init__(self) -> None:
        _positive("ProximityParams", "radius_m", self.radius_m)
        _non_negative("ProximityParams", "gamma", self.gamma)


@dataclass(frozen=True)
class PairParams:
    """Everything robot ``i`` uses about one other robot ``j``: avoidance and proximity."""

    avoidance: AvoidanceParams = field(default_factory=AvoidanceParams)
    proximity: ProximityParams = field(default_factory=ProximityParams)


@dataclass(frozen=True)
class SensingParams:
    """Sensing function (T 10) of one robot.

    Attributes:
        peak: ``M_i > 0``, coverage units per second: the sensing rate at the robot's position.
            Thesis 12.
        radius_m: ``R_i > 0``, metres: the sensing radius; sensing is zero beyond it. Thesis 0.25.
    """

    peak: float = 12.0
    radius_m: float = 0.25

    def __post_init__(self) -> None:
        _positive("SensingParams", "peak", self.peak)
        _positive("SensingParams", "radius_m", self.radius_m)


class HeadingMode(str, Enum):
    """How the unicycle's reference heading φ is chosen (see :mod:`testbed.coverage.unicycle`).

    ``RESULTANT`` (default): the heading of the commanded planar vector ``−k̂ b^ap + k^c b^c``.
    ``THESIS_ANGLE_SUM``: the thesis's text, "sum of the desired angles" (§5.2): the (T 19) angle
    of ``b^ap`` plus the (T 19) angle of ``b^c``.
    ``THESIS_DSP``: the heading lines of the thesis's DSP code, ported line by line
    (:func:`testbed.coverage.unicycle.dsp_heading_control`): what its robots ran.
    The two thesis modes exist to replay the thesis; the sum of two angles is not the direction of
    anything.
    """

    RESULTANT = "resultant"
    THESIS_ANGLE_SUM = "thesis_angle_sum"
    THESIS_DSP = "thesis_dsp"


class MapSharing(str, Enum):
    """How a robot's map takes in its peers' (see :class:`testbed.coverage.controller.CoverageController`).

    ``BEFORE_GRADIENT`` (default): the peers within proximity are merged into the robot's own map
    before its gradient (one hop). ``DSP_CHAIN``: the thesis DSP code's order: the gradient on the
    map as it is, then every pair of robots within proximity merges both ways, so what one robot
    covered reaches another through a chain of robots in range.
    """

    BEFORE_GRADIENT = "before_gradient"
    DSP_CHAIN = "dsp_chain"


@dataclass(frozen=True)
class UnicycleGains:
    """Gains of the unicycle law (T 17), (T 20).

    Attributes:
        k_hat: ``k̂_i > 0``, avoidance/proximity speed gain, (m/s) per unit of ``‖∇v_i‖`` (1/m).
            Thesis 1.25.
        k_c: ``k^c_i > 0``, coverage speed gain, (m/s) per unit of ``‖a_i‖``. Thesis 1.5e-4.
        k_omega: ``k^ω_i > 0``, heading gain, (rad/s) per rad. Thesis 1.
        heading_mode: how the reference heading is chosen; see :class:`HeadingMode`.
    """

    k_hat: float = 1.25
    k_c: float = 1.5e-4
    k_omega: float = 1.0
    heading_mode: HeadingMode = HeadingMode.RESULTANT

    def __post_init__(self) -> None:
        _positive("UnicycleGains", "k_hat", self.k_hat)
        _positive("UnicycleGains", "k_c", self.k_c)
        _positive("UnicycleGains", "k_omega", self.k_omega)
        try:
            mode = HeadingMode(self.heading_mode)
        except ValueError:
            raise ValueError(
                "UnicycleGains: heading_mode must be one of "
                f"{[m.value for m in HeadingMode]}, got {self.heading_mode!r}"
            ) from None
        object.__setattr__(self, "heading_mode", mode)


def _frozen_mapping(owner: str, name: str, value: Mapping, kind: type) -> Mapping:
    if not isinstance(value, Mapping):
        raise ValueError(f"{owner}: {name} must be a mapping, got {type(value).__name__}")
    for key, item in value.items():
        if not isinstance(item, kind):
            raise ValueError(
                f"{owner}: {name}[{key!r}] must be a {kind.__name__}, got {type(item).__name__}"
            )
    return MappingProxyType(dict(value))


@dataclass(frozen=True)
class ControllerParams:
    """All parameters of one robot's safe coverage controller.

    Attributes:
        sensing: this robot's sensing function (T 10).
        c_star: ``C* > 0``, the desired coverage, coverage units (sensing rate × seconds).
            Thesis 40.
        gains: the unicycle gains.
        delta: ``δ >= 1``, the exponent of the δ-norm (T 7). Thesis 2.
        robot_pair: avoidance and proximity towards any other robot without an override.
        robot_pairs: per-peer overrides, peer id → :class:`PairParams`.
        obstacle: avoidance towards any obstacle without an override.
        obstacles: per-obstacle overrides, obstacle id → :class:`AvoidanceParams`.
        map_sharing: how the peers' maps are merged; see :class:`MapSharing`.
    """

    sensing: SensingParams = field(default_factory=SensingParams)
    c_star: float = 40.0
    gains: UnicycleGains = field(default_factory=UnicycleGains)
    delta: float = 2.0
    robot_pair: PairParams = field(default_factory=PairParams)
    robot_pairs: Mapping[Hashable, PairParams] = field(default_factory=dict)
    obstacle: AvoidanceParams = field(default_factory=AvoidanceParams)
    obstacles: Mapping[Hashable, AvoidanceParams] = field(default_factory=dict)
    map_sharing: MapSharing = MapSharing.BEFORE_GRADIENT

    def __post_init__(self) -> None:
        _positive("ControllerParams", "c_star", self.c_star)
        try:
            object.__setattr__(self, "map_sharing", MapSharing(self.map_sharing))
        except ValueError:
            raise ValueError(
                f"ControllerParams: map_sharing must be one of {[m.value for m in MapSharing]}, "
                f"got {self.map_sharing!r}") from None
        if not (isinstance(self.delta, (int, float)) and math.isfinite(self.delta)
                and self.delta >= 1.0):
            raise ValueError(f"ControllerParams: delta must be a finite number >= 1, got {self.delta!r}")
        object.__setattr__(
            self, "robot_pairs",
            _frozen_mapping("ControllerParams", "robot_pairs", self.robot_pairs, PairParams))
        object.__setattr__(
            self, "obstacles",
            _frozen_mapping("ControllerParams", "obstacles", self.obstacles, AvoidanceParams))

    def pair(self, peer_id: Hashable) -> PairParams:
        """The parameters towards robot ``peer_id`` (its override, else :attr:`robot_pair`)."""
        return self.robot_pairs.get(peer_id, self.robot_pair)

    def obstacle_pair(self, obstacle_id: Hashable) -> AvoidanceParams:
        """The avoidance parameters towards obstacle ``obstacle_id``."""
        return self.obstacles.get(obstacle_id, self.obstacle)
