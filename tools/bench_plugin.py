"""What the plug-in path costs an agent tick, measured in one run, as JSON on stdout.

The agent's per-tick work without sockets (``testbed.runtime.agent_core.AgentCore``: odometry,
the tick's mocap packet, the estimator, the controller, the tick's COMMAND, STATE and TELEMETRY)
for one robot on a waypoint route, with the controller named three ways:

- ``builtin``: ``controller: waypoint``, the installed name;
- ``import_path``: ``controller: testbed.control.waypoint:Waypoint``, as a user names their own;
- ``user``: the smallest example's ``go_to_point:GoToPoint`` (examples/smallest), which records
  a scalar every tick (so its VALUES item is built too).

Each case runs ``--ticks`` ticks, ``--repeats`` times, interleaved (builtin, import_path, user,
builtin, ...) so a noisy machine hits all alike; CPU time per tick (process time), medians and
the ratios to ``builtin``. The first two are the same class found two ways: the issue's target
is a ratio within 5 %.

    python tools/bench_plugin.py [--ticks 3000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from testbed.mocap.packet import MocapPacket
from testbed.plugin.loading import construct
from testbed.plugin.wire import values_messages
from testbed.protocol import SensorMsg
from testbed.runtime.agent_core import AgentCore
from testbed.runtime.config import mocap_transform, seeds
from testbed.scenario import validate_scenario
from testbed.scenario.plugins import setup_for

ROOT = Path(__file__).resolve().parents[1]
CASES = {"builtin": ("waypoint", {"waypoints": [[4.0, 1.0], [4.0, 4.0], [1.0, 4.0], [1.0, 1.0]], "cycle": True}),
         "import_path": ("testbed.control.waypoint:Waypoint",
                         {"waypoints": [[4.0, 1.0], [4.0, 4.0], [1.0, 4.0], [1.0, 1.0]], "cycle": True}),
         "user": ("go_to_point:GoToPoint", {"goal_m": [4.0, 4.0]})}


def core(name: str, params: dict) -> AgentCore:
    scn = validate_scenario({"duration_s": 100, "python_path": [str(ROOT / "examples" / "smallest")],
                             "robots": [{"id": "r0", "pose": [1, 1, 0], "drive": "agent",
                                         "agent": {"controller": name, "params": params, "settle_s": 0.1}}]})
    agent = scn.robots[0].agent
    setup = setup_for(scn, 0, np.random.default_rng(seeds(scn)["agent0"]))
    return AgentCore(0, construct(agent.estimator_class, agent.estimator_params_value, setup),
                     construct(agent.controller_class, agent.controller_params, setup), mocap_transform(scn),
                     counts_per_m=scn.robots[0].model.encoder.counts_per_m)


def one(name: str, params: dict, ticks: int) -> float:
    """CPU seconds per tick of a robot driving straight at 0.2 m/s, a mocap frame every tick."""
    c = core(name, params)
    cpm = 633.0
    poses = np.zeros((1, 3))
    t0 = time.process_time()
    for k in range(ticks):
        t = k * 0.01
        counts = int(0.2 * t * cpm)
        poses[0] = (1.0 + 0.2 * t - 2.5, 1.0 - 2.5, 0.0)  # mocap frame: centred on the arena
        c.on_mocap(MocapPacket(poses.copy(), np.zeros(1), k - 1, 0))
        _, state, tel = c.on_sensor(SensorMsg(0, k, t, counts, counts, (0.0,) * 10), state=k % 10 == 0,
                                    telemetry=k % 10 == 0)
        if c.values:
            values_messages(0, k, t, c.values)
    return (time.process_time() - t0) / ticks


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ticks", type=int, default=3000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    got: dict[str, list[float]] = {k: [] for k in CASES}
    for name, params in CASES.values():  # warm-up: imports, first compile
        one(name, params, 200)
    for _ in range(args.repeats):
        for case, (name, params) in CASES.items():
            got[case].append(one(name, params, args.ticks))
    med = {k: statistics.median(v) for k, v in got.items()}
    print(json.dumps({"ticks": args.ticks, "repeats": args.repeats,
                      "cpu_us_per_tick": {k: {"median": round(1e6 * v, 1), "min": round(1e6 * min(got[k]), 1),
                                              "max": round(1e6 * max(got[k]), 1)} for k, v in med.items()},
                      "ratio_to_builtin": {k: round(v / med["builtin"], 3) for k, v in med.items()}}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
