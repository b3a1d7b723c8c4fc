"""Many runs at once on this machine: `testbed run` commands as child processes, started while
the cores they need are free.

A run's cost is the cores it keeps busy, estimated from its scenario: an in-process run (no
agents, or runtime.transport inprocess) is one core; a full-stack run is the simulator's core plus a quarter of one per other process (agents
and mocap mostly wait on their sockets). Runs start while their costs sum to at most the
budget (the cores this process may use), and one always runs, however costly: five full-stack
runs of five processes each do not all start on two cores.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path


def cores() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def run_cost(scn) -> float:
    """Cores a run of `scn` keeps busy (see the module docstring)."""
    if not scn.distributed or scn.runtime.transport == "inprocess":
        return 1.0
    others = 1 + sum(r.drive == "agent" for r in scn.robots)  # the mocap and the spawned agents
    return 1.0 + 0.25 * others


@dataclass
class Job:
    """One `testbed run`; ``returncode`` and ``wall_s`` are set when it has ended."""

    name: str
    argv: list[str]
    cost: float
    log: Path
    returncode: int | None = None
    wall_s: float = 0.0
    proc: subprocess.Popen | None = field(default=None, repr=False)
    _log_file: object = field(default=None, repr=False)
    _started: float = field(default=0.0, repr=False)  # time.perf_counter() at its start


def testbed_run_argv(scenario: Path, out: Path, extra: list[str]) -> list[str]:
    """The command line of one run, with this interpreter (so a virtual environment carries over)."""
    return [sys.executable, "-m", "testbed", "run", str(scenario), "--out", str(out), "--overwrite",
            "--no-progress", *extra]


def run_jobs(jobs: list[Job], budget: float, on_start=None, on_done=None, poll_s: float = 0.05) -> None:
    """Run every job, at most `budget` cores' worth at once, in the order given. Ctrl-C (or
    SIGTERM) is passed on to the running children, which end cleanly and write their outputs;
    then KeyboardInterrupt is raised, the jobs that were running ended (returncode and wall_s
    set, on_done not called) and those not started left with returncode None."""
    pending, running = list(jobs), []
    try:
        while pending or running:
            for j in [j for j in running if j.proc.poll() is not None]:
                j.returncode, j.wall_s = j.proc.returncode, time.perf_counter() - j._started
                j._log_file.close()
                running.remove(j)
                if on_done:
                    on_done(j)
            while pending and (not running or sum(j.cost for j in running) + pending[0].cost <= budget + 1e-9):
                j = pending.pop(0)
                j.log.parent.mkdir(parents=True, exist_ok=True)
                j._started = time.perf_counter()
                j._log_file = open(j.log, "wb")
                j.proc = subprocess.Popen(j.argv, stdout=j._log_file, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
                running.append(j)
                if on_start:
                    on_start(j)
            if running:
                time.sleep(poll_s)  # a run lasts seconds: 20 checks a second cost nothing
    except KeyboardInterrupt:
        for j in running:
            j.proc.send_signal(signal.SIGINT)
        for j in running:
            try:
                j.returncode = j.proc.wait(timeout=60)
            except subprocess.TimeoutExpired:
                j.proc.kill()
                j.returncode = j.proc.wait()
            j.wall_s = time.perf_counter() - j._started
            j._log_file.close()
        raise
