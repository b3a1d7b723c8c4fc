"""An outside program driving one robot of a run through ``testbed.agent_sdk``.

The run starts it (the robot's ``agent.command``) with TESTBED_RUN_DIR (the run's output folder)
and TESTBED_ROBOT_ID (the robot's id, its scenario entry says ``drive: external``) set; by hand:

    testbed run my_hil.yaml --out out/hil &
    TESTBED_RUN_DIR=out/hil TESTBED_ROBOT_ID=r0 python examples/outside_agent/run_outside.py '[4.0, 1.0]'

The controller is the plain plug-in class of examples/smallest, the same class a scenario names
as ``agent.controller``, built with the robot's ``agent.params`` from the scenario unless a goal
[x, y] in metres (arena frame) is given as the argument.
"""

import json
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "smallest"))  # go_to_point.py, beside this folder

from go_to_point import GoToPoint  # noqa: E402

from testbed.agent_sdk import run  # noqa: E402

params = {"goal_m": json.loads(sys.argv[1])} if len(sys.argv) > 1 else None
summary = run(os.environ["TESTBED_RUN_DIR"], os.environ["TESTBED_ROBOT_ID"], GoToPoint, params=params)
print(f"{summary.ticks} ticks, {summary.mocap_packets} mocap packets, dropped {summary.dropped or 'none'}")
for text in summary.faults:
    print(f"fault: {text}", file=sys.stderr)
sys.exit(1 if summary.faults or summary.shutdown is None else 0)
