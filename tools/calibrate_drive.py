"""Calibration runs of the drive train (the figures a lab measures on a new robot).

Drives one robot straight for 2 m and turns it in place at a few rates, through the real
simulator and firmware, and prints JSON: forward-speed ratio and lateral drift, the turn rate
achieved vs commanded, and the effective track width implied by the wheel speeds
(W_eff = (v_R - v_L) / omega), the model parameter `firmware.track_width_eff_m`.

    python tools/calibrate_drive.py [--set robot_model.firmware.k_turn=4 ...]
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from testbed.scenario.loader import apply_override, validate_scenario
from testbed.sim.simulator import Simulator


def run(overrides: list[str]) -> dict:
    # An open floor: the robot starts in the middle of a 20 m arena; figures are relative to the start.
    data = {"name": "calibrate", "arena": {"size_m": [20, 20]}, "robots": [{"id": "r0", "pose": [10, 10, 0]}]}
    for o in overrides:
        data = apply_override(data, o)
    scn = validate_scenario(data)
    sim = Simulator(scn)
    hz = scn.physics.control_hz
    r = sim.world.geometry.wheel_radius_m

    def hold(v, w, seconds):
        out = []
        for _ in range(int(seconds * hz)):
            sim.set_command(0, v, w)
            out.append(sim.step_tick())
        return out

    v_cmd = 0.3
    states = hold(v_cmd, 0.0, 2.0 / v_cmd + 0.5)
    x, y = states[-1].pose[0, :2] - (10.0, 10.0)
    speeds = [np.hypot(*s.velocity[0, :2]) for s in states[-100:]]
    result = {"straight": {"commanded_mps": v_cmd, "speed_ratio": float(np.mean(speeds) / v_cmd),
                           "distance_m": float(x), "lateral_drift_m": float(y)}, "turn_in_place": []}
    for w_cmd in (0.5, 1.0, 2.0):
        hold(0.0, 0.0, 1.0)
        states = hold(0.0, w_cmd, 4.0)[200:]
        w = np.array([s.velocity[0, 2] for s in states])
        diff = np.array([(s.wheel_speed_radps[0, 1] - s.wheel_speed_radps[0, 0]) * r for s in states])
        result["turn_in_place"].append({
            "commanded_radps": w_cmd, "achieved_radps": float(w.mean()), "ratio": float(w.mean() / w_cmd),
            "ripple_std_radps": float(w.std()), "track_width_eff_m": float(diff.mean() / w.mean()),
            "torque_limit_fraction": float(np.mean([s.at_limit_frac[0] for s in states])),
        })
    sim.close()
    return result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="PATH=VALUE")
    args = ap.parse_args(argv)
    print(json.dumps(run(args.overrides), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
