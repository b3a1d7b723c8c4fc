"""``python -m testbed.agent_sdk RUN_DIR ROBOT module:Class [--params JSON]``: drive a robot of a
run with a controller class named by its import path (the current folder is searched first).

Exit codes as the ``testbed`` command's: 0 the run ended (SHUTDOWN, end of run); 2 what was
asked cannot be used (the class, its parameters, the robot, the run folder); 3 the run failed
for this robot (its controller or estimator raised, the run ended with an error or timeout,
the simulator fell silent, no START came); 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

from ..plugin import Controller, Estimator, PluginError, load_class
from ..protocol import ShutdownReason
from ..scenario import ScenarioError

OK, BAD_INPUT, RUN_FAILED, INTERRUPTED = 0, 2, 3, 130


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m testbed.agent_sdk", description=__doc__.split("\n\n")[0])
    ap.add_argument("run_dir", help="the run's output folder (testbed run ... --out DIR): endpoints.json appears there")
    ap.add_argument("robot", help="the robot's id (or index); its scenario entry says drive: external")
    ap.add_argument("controller", help="the controller class, module:Class (a testbed.plugin.Controller subclass)")
    ap.add_argument("--params", default=None, help="the controller's parameters, a JSON object (default: the robot's agent.params in the scenario)")
    ap.add_argument("--estimator", help="an estimator class, module:Class (default: thesis_kalman)")
    ap.add_argument("--seed", type=int, help="seed of the plug-ins' Generator (default: from the scenario's seed)")
    ap.add_argument("--scenario", help="the run's scenario (default: RUN_DIR/scenario.resolved.yaml)")
    ap.add_argument("--timeout", type=float, default=120.0, help="longest wait for endpoints.json and START [s]")
    a = ap.parse_args(argv)
    from .loop import run
    try:
        params = None if a.params is None else json.loads(a.params)
        if params is not None and not isinstance(params, dict):
            raise ValueError(f"--params must be a JSON object, got {a.params!r}")
        here = [os.getcwd()]
        controller = load_class(a.controller, Controller, python_path=here)
        estimator = load_class(a.estimator, Estimator, python_path=here) if a.estimator else None
        summary = run(a.run_dir, a.robot, controller, params=params, estimator=estimator, seed=a.seed,
                      scenario=a.scenario, timeout_s=a.timeout)
    except KeyboardInterrupt:
        return INTERRUPTED
    except TimeoutError as exc:
        print(f"agent_sdk: {exc}", file=sys.stderr)
        return RUN_FAILED
    except (PluginError, ScenarioError, LookupError, ValueError, OSError) as exc:
        print(f"agent_sdk: {exc}", file=sys.stderr)
        return BAD_INPUT
    dropped = ", ".join(f"{k} {n}" for k, n in sorted(summary.dropped.items())) or "none"
    ended = "the simulator fell silent" if summary.shutdown is None else f"SHUTDOWN ({summary.shutdown.name.lower()})"
    print(f"agent_sdk: robot {a.robot}: {summary.ticks} ticks, {summary.mocap_packets} mocap packets, "
          f"dropped {dropped}; {ended}", flush=True)
    for text in summary.faults:
        print(f"agent_sdk: fault: {text}", file=sys.stderr)
    if summary.faults or summary.shutdown != ShutdownReason.END_OF_RUN:
        return RUN_FAILED
    return OK


if __name__ == "__main__":
    sys.exit(main())
