"""Entry point of every child process of a run:
`python -m testbed.runtime.process NODE RUN_DIR [ARGS ...] PARENT_PID`.

It asks the kernel to end this process with its parent *before* importing anything heavy:
importing numpy, scipy, PyBullet or the node itself takes about a second on an idle machine
and far longer on a loaded one, and a child still importing when its launcher is killed would
otherwise outlive it. Only the standard library is imported at module level here.
"""

from __future__ import annotations

import ctypes
import importlib
import os
import signal
import sys

PR_SET_PDEATHSIG = 1
NODES = ("agent_node", "mocap_node")


def become_child(parent_pid: int) -> None:
    """Make this process end when the run's simulator process ends, however it ends.

    Ctrl-C in a terminal reaches the whole process group; children ignore it and wait for the
    simulator's SHUTDOWN, so the recording is closed in order. If the simulator dies without
    one (SIGKILL), the kernel sends SIGTERM here (Linux PR_SET_PDEATHSIG): nothing is orphaned.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, lambda *_: os._exit(143))
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(143)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) < 3 or argv[0] not in NODES or not argv[-1].isdigit():
        print(f"usage: python -m testbed.runtime.process {{{','.join(NODES)}}} RUN_DIR [ARGS ...] PARENT_PID",
              file=sys.stderr)
        return 2
    node, *args, parent = argv
    become_child(int(parent))
    return importlib.import_module(f"testbed.runtime.{node}").main(args)


if __name__ == "__main__":
    sys.exit(main())
