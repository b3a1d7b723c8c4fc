"""Helpers for driving one simulated robot in tests."""

import numpy as np

from testbed.scenario import validate_scenario


def one_robot(model=None, obstacles=(), pose=(0.0, 0.0, 0.0), **top):
    data = {"robots": [{"id": "r0", "pose": list(pose), "model": model or {}}], "obstacles": list(obstacles), **top}
    return validate_scenario(data)


def drive(sim, v, w, seconds, robot=0):
    """Command (v, w) every tick for `seconds`; return the list of TickStates."""
    states = []
    for _ in range(int(round(seconds * sim.scn.physics.control_hz))):
        sim.set_command(robot, v, w)
        states.append(sim.step_tick())
    return states


def coast(sim, seconds):
    """Step without sending any command (the watchdog's business)."""
    return [sim.step_tick() for _ in range(int(round(seconds * sim.scn.physics.control_hz)))]


def forward_speed(st, i=0):
    vx, vy, _ = st.velocity[i]
    yaw = st.pose[i, 2]
    return vx * np.cos(yaw) + vy * np.sin(yaw)


