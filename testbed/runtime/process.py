"""What every child process of a run does the same way: die with its parent, leave Ctrl-C to
the simulator (which shuts everyone down in order), and read its run configuration."""

from __future__ import annotations

import ctypes
import os
import signal

from ..scenario import load_scenario

PR_SET_PDEATHSIG = 1


def become_child(parent_pid: int) -> None:
    """Make this process end when the run's simulator process ends, however it ends.

    Ctrl-C in a terminal reaches the whole process group; children ignore it and wait for the
    simulator's SHUTDOWN, so the recording is closed in order. If the simulator dies without
    one (SIGKILL), the kernel sends SIGTERM here (Linux PR_SET_PDEATHSIG): nothing is orphaned.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):
        pass
    signal.signal(signal.SIGTERM, lambda *_: os._exit(143))
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(143)


def load_run(scenario_path: str):
    return load_scenario(scenario_path)
