"""Lloyd's algorithm for coverage (Cortes, Martinez, Karatas and Bullo, 2004), one robot's share.

Each robot knows every robot's position from the mocap frames (the thesis robots did the same),
computes the Voronoi partition of the arena on a grid, and drives towards the centroid of its
own cell. The team's locational cost

    H(p) = sum_i  integral over V_i of |q - p_i|^2 phi(q) dq,

which Lloyd's iteration decreases, is recorded as a series (`cost_m4`), with the cell as a heat
map and the centroid as a point in the recording. phi is uniform here (a density would weight
the cells' centroids and the cost alike).
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from testbed.plugin import Command, Controller, Observation, Outputs, Setup


class LloydParams(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    cells: int = Field(40, ge=4, le=120, description="Grid nodes per side of the arena used to integrate [-].")
    k_v_per_s: float = Field(0.8, gt=0, description="Speed per metre from the centroid [1/s].")
    v_max_mps: float = Field(0.2, gt=0, description="Speed limit [m/s].")
    k_turn_per_s: float = Field(2.5, gt=0, description="Turn rate per radian of heading error [1/s].")
    arrive_m: float = Field(0.03, gt=0, description="Close enough to the centroid [m].")


class Lloyd(Controller):
    Params = LloydParams
    scalars = ("cost_m4", "to_centroid_m")

    def __init__(self, params: LloydParams, setup: Setup) -> None:
        self.p = params
        self.me = setup.robot.index
        w, h = setup.world.arena_m
        rows = max(4, round(params.cells * h / w))
        xs = (np.arange(params.cells) + 0.5) * w / params.cells
        ys = (np.arange(rows) + 0.5) * h / rows
        self.q = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)   # nodes, row 0 at y = 0
        self.shape = (rows, params.cells)
        self.dA = (w / params.cells) * (h / rows)
        self.extent = (0.0, w, 0.0, h)

    def step(self, obs: Observation, out: Outputs) -> Command:
        pose = obs.estimate.pose
        known = {j: (p.x_m, p.y_m) for j, p in obs.peers.items()}
        known[self.me] = (pose.x_m, pose.y_m)
        ids = sorted(known)
        p = np.array([known[j] for j in ids])
        d2 = ((self.q[:, None, :] - p[None, :, :]) ** 2).sum(axis=-1)
        owner = d2.argmin(axis=1)
        out.scalar("cost_m4", float(d2[np.arange(len(owner)), owner].sum() * self.dA))
        mine = owner == ids.index(self.me)
        centroid = self.q[mine].mean(axis=0)
        if obs.step % 10 == 0:  # a heat map per tick would cost the recorder more than the law costs here
            out.grid("cell", mine.reshape(self.shape).astype(float), self.extent)
        out.points("centroid", [centroid])
        dx, dy = centroid[0] - pose.x_m, centroid[1] - pose.y_m
        dist = math.hypot(dx, dy)
        out.scalar("to_centroid_m", dist)
        if dist < self.p.arrive_m:
            return Command(0.0, 0.0)
        error = math.remainder(math.atan2(dy, dx) - pose.yaw_rad, math.tau)
        v = min(self.p.v_max_mps, self.p.k_v_per_s * dist) * max(0.0, math.cos(error))
        return Command(v, self.p.k_turn_per_s * error)
