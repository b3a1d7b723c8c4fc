"""The run's independent random streams, all derived from the scenario seed.

Every process takes its own stream from here (the simulator, the mocap, each robot's agent, the
tracking and SLAM sources), and so does an outside program through the agent SDK: a robot's
plug-ins get the same Generator whether the run spawns their agent or an outside program hosts
them.
"""

from __future__ import annotations

import numpy as np


def seed_streams(scn) -> dict[str, np.random.SeedSequence]:
    """{"sim", "mocap", "agent0" … "agent<N-1>", "tracking", "slam"}: a SeedSequence each."""
    root = np.random.SeedSequence(scn.seed)
    # Appending a stream keeps the earlier ones: spawn's children depend only on their index.
    sim, mocap, *agents, tracking, slam = root.spawn(4 + len(scn.robots))
    return {"sim": sim, "mocap": mocap, **{f"agent{i}": s for i, s in enumerate(agents)}, "tracking": tracking,
            "slam": slam}


def agent_rng(scn, index: int) -> np.random.Generator:
    """Robot ``index``'s agent's Generator: its plug-ins' ``Setup.rng``."""
    return np.random.default_rng(seed_streams(scn)[f"agent{index}"])
