"""Helpers for tests of whole runs: processes, files, waiting."""

import os
from pathlib import Path

from progress_helpers import SimClock, wait_for  # noqa: F401  (re-exported for the runtime tests)
from testbed.runtime.ports import free_udp_port


ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios" / "runtime"


def processes_mentioning(text: str) -> list[int]:
    """PIDs of live processes whose command line contains `text` (the run directory)."""
    pids = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit() or int(d.name) == os.getpid():
            continue
        try:
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            state = (d / "stat").read_text().split()[2]
        except OSError:
            continue
        if text in cmd and state != "Z":
            pids.append(int(d.name))
    return pids


def free_port() -> int:
    """A UDP port free right now on loopback: tests never use fixed ports, so two suites can
    run at once on one machine."""
    return free_udp_port("127.0.0.1")





def hand_setup(robots: int = 3, index: int = 0):
    """A plug-in Setup for robot ``index`` of a hand-made world (no scenario)."""
    import numpy as np

    from testbed.plugin import Setup, hand_made_world
    world = hand_made_world(robots=robots)
    return Setup(world.robots[index], world, np.random.default_rng(0))


def thesis_estimator():
    """The default estimator plug-in with FusionConfig()'s thesis values."""
    from testbed.estimation.fusion import ThesisFusion
    return ThesisFusion(None, hand_setup())


def idle_controller():
    from testbed.control.idle import Idle
    return Idle(None, hand_setup())
