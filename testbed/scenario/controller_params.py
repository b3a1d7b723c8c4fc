"""Schema of the coverage controller's `agent.params` (thesis values by default).

The one place these parameters, their units and defaults are defined: the controller plug-in
(`testbed.control.coverage`) takes its defaults from here, and a scenario's params are checked
against this model at load time so that every problem is reported under the scenario's own
name (`R_m`, not the library's `detection_radius_m`).
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from ..coverage.escape import EscapeParams

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNeg = Annotated[float, Field(ge=0, allow_inf_nan=False)]
InnerFactor = Annotated[float, Field(gt=0, lt=1, allow_inf_nan=False)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _radii(owner, r: float | None, R: float | None) -> None:
    if r is not None and R is not None and not r < R:
        raise ValueError(f"{owner}r_m ({r}) must be smaller than R_m ({R})")


class PairOverride(_Strict):
    """Parameters towards one other robot that differ from the robot's own defaults."""

    R_m: Positive | None = None
    r_m: Positive | None = None
    inner_factor: InnerFactor | None = None
    gamma_a: NonNeg | None = None
    R_hat_m: Positive | None = None
    gamma_p: NonNeg | None = None
    avoid: bool | None = None
    proximity: bool | None = None
    inner_value: Literal["thesis", "modified"] | None = None


class ObstacleOverride(_Strict):
    """Parameters towards one obstacle that differ from the robot's own defaults."""

    R_m: Positive | None = None
    r_m: Positive | None = None
    inner_factor: InnerFactor | None = None
    gamma_a: NonNeg | None = None
    avoid: bool | None = None
    inner_value: Literal["thesis", "modified"] | None = None


class Region(_Strict):
    rect: tuple[float, float, float, float] = Field(description="[x_min, x_max, y_min, y_max] [m].")
    weight: NonNeg = Field(description="phi inside the rectangle [-].")

    @field_validator("rect")
    @classmethod
    def _ordered(cls, v):
        if not all(math.isfinite(x) for x in v) or v[0] > v[1] or v[2] > v[3]:
            raise ValueError(f"expected finite [x_min, x_max, y_min, y_max] with min <= max, got {list(v)}")
        return v


class Preference(_Strict):
    """The preference map phi (the thesis's eq. 13): `default` everywhere, then each region's weight (later wins)."""

    default: NonNeg = Field(1.0, description="phi everywhere outside the regions [-].")
    regions: tuple[Region, ...] = Field((), description="Rectangles with their own weight; later regions win.")

    @model_validator(mode="after")
    def _some_weight(self):
        if self.default == 0 and not any(r.weight > 0 for r in self.regions):
            raise ValueError("preference weights must not all be 0")
        return self


_ESCAPE = EscapeParams()  # the defaults live with the law (testbed.coverage.escape)


class Escape(_Strict):
    """Past the thesis (testbed.coverage.escape): when the robot's own map stops growing, drive to the nearest uncovered node of its Voronoi cell; the safety terms stay on."""

    stall_s: Positive = Field(_ESCAPE.stall_s, description="Window over which a stall is judged [s].")
    stall_gain: NonNeg = Field(_ESCAPE.stall_gain, le=1, description="A stall: the robot's own map (merged with its peers') covered less than this fraction of the domain more over the window [-].")
    covered_level: NonNeg = Field(_ESCAPE.covered_level, le=1, description="A node counts as covered at this fraction of C* [-].")
    speed_mps: Positive = Field(_ESCAPE.speed_mps, description="Pull towards the goal, in place of the coverage part [m/s].")
    arrive_m: Positive = Field(_ESCAPE.arrive_m, description="The goal is reached within this distance [m].")
    give_up_s: Positive = Field(_ESCAPE.give_up_s, description="A goal not reached in this long is given up and the stall judged again [s].")
    clearance_m: NonNeg = Field(_ESCAPE.clearance_m, description="Goals are at least this far from every obstacle's centre [m].")


class CoverageParams(_Strict):
    """`agent.params` of `controller: coverage` (thesis section 5 and its DSP code)."""

    k_c: Positive = Field(1.5e-4, description="Coverage speed gain [(m/s) per unit of the coverage gradient].")
    k_hat: Positive = Field(1.25, description="Avoidance / proximity speed gain [(m/s) per 1/m].")
    k_omega: Positive = Field(1.0, description="Heading gain [1/s].")
    R_m: Positive = Field(1.0, description="Avoidance detection radius R [m].")
    r_m: Positive = Field(0.5, description="Safety radius r [m], smaller than R_m.")
    inner_factor: InnerFactor = Field(0.2, description="Inside r, r is replaced by inner_factor * r (the thesis's eq. 18) [-].")
    gamma_a: NonNeg = Field(0.025, description="Weight of avoidance in the delta-norm [-].")
    R_hat_m: Positive = Field(3.0, description="Proximity radius R-hat [m] (DSP code 3.0; the thesis text says 1.5); also the map-merging distance.")
    gamma_p: NonNeg = Field(0.075, description="Weight of proximity in the delta-norm [-].")
    delta: float = Field(2.0, ge=1, allow_inf_nan=False, description="Exponent of the delta-norm [-].")
    avoid_robots: bool = Field(True, description="Avoid the other robots (the avoidance objective towards robots on).")
    avoid_obstacles: bool = Field(True, description="Avoid the obstacles.")
    proximity: bool = Field(True, description="Keep within R_hat_m of the other robots (the proximity objective on).")
    heading: Literal["resultant", "thesis_angle_sum", "thesis_dsp"] = Field("resultant", description="Reference heading: the resultant vector; the thesis text's sum of desired angles (eq. 19-20); or its DSP code's heading lines, ported line by line (see testbed.coverage.unicycle).")
    map_sharing: Literal["before_gradient", "dsp_chain"] = Field("before_gradient", description="How maps are shared: before_gradient merges the maps of the peers within R_hat_m into the robot's own before its gradient (one hop); dsp_chain is the thesis DSP code's: after the gradient, every pair of robots within R_hat_m (in id order, both ways) merges its maps, so coverage travels along a chain of robots.")
    inner_value: Literal["thesis", "modified"] = Field("thesis", description="Avoidance value inside r: 0 (thesis) or k r kept (modified).")
    pairs: dict[str, PairOverride] = Field(default_factory=dict, description="Per other robot, by its id: any of R_m, r_m, inner_factor, gamma_a, R_hat_m, gamma_p, avoid, proximity, inner_value, overriding the values above towards that robot.")
    obstacle_pairs: dict[str, ObstacleOverride] = Field(default_factory=dict, description="Per obstacle, by its id: any of R_m, r_m, inner_factor, gamma_a, avoid, inner_value, overriding the values above towards that obstacle.")
    preference: Preference | None = Field(None, description="The preference map phi (the thesis's eq. 13); default none (phi = 1 everywhere).")
    boundary: bool = Field(False, description="Avoid the arena's edges as the obstacles are avoided: the nearest point of each edge is an obstacle of the avoidance objective (radii boundary_r_m, boundary_R_m; gamma_a and inner_factor as above). Off by default: the thesis's law has no boundary term.")
    boundary_r_m: Positive = Field(0.25, description="Safety distance r from an arena edge, robot centre to edge [m].")
    boundary_R_m: Positive = Field(0.75, description="Detection distance R from an arena edge [m], larger than boundary_r_m.")
    escape: Escape | None = Field(None, description="Past the thesis, opt-in: leave the stuck equilibrium for the nearest uncovered node when the robot's map stops growing (see testbed.coverage.escape); default none (the thesis's law alone).")

    @model_validator(mode="after")
    def _radii_ordered(self):
        _radii("", self.r_m, self.R_m)
        _radii("boundary: ", self.boundary_r_m, self.boundary_R_m)
        for kind, table in (("pairs", self.pairs), ("obstacle_pairs", self.obstacle_pairs)):
            for key, over in table.items():
                _radii(f"{kind}.{key}: ", over.r_m if over.r_m is not None else self.r_m,
                       over.R_m if over.R_m is not None else self.R_m)
        return self


#: The defaults as plain data (what the controller plug-in merges a scenario's params over).
COVERAGE_DEFAULTS: dict = {k: f.default if f.default_factory is None else f.default_factory()
                           for k, f in CoverageParams.model_fields.items()}
