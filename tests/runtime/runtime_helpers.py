"""Helpers for tests of whole runs: processes, files, waiting."""

import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path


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
    import socket
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(pred, timeout_s: float, what: str):
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        v = pred()
        if v:
            return v
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")




class SimClock:
    """Follows a `testbed run` process's progress bar on its stderr, so a test can wait for the
    run's own sim time (an event) instead of sleeping a fixed wall time. Launch the run with
    stderr=PIPE and without --no-progress; read what it printed with `stderr_text()`."""

    _BAR = re.compile(rb"(\d+(?:\.\d+)?)/\d+(?:\.\d+)? sim s")

    def __init__(self, proc: subprocess.Popen):
        self.proc, self.t_s, self._buf = proc, 0.0, bytearray()
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self) -> None:
        for chunk in iter(lambda: self.proc.stderr.read1(4096), b""):
            self._buf += chunk
            found = self._BAR.findall(bytes(self._buf[-400:]))
            if found:
                self.t_s = max(self.t_s, float(found[-1]))

    def wait_past(self, t_s: float, timeout_s: float = 120.0) -> None:
        wait_for(lambda: self.t_s >= t_s or self.proc.poll() is not None, timeout_s, f"sim time {t_s} s")
        assert self.t_s >= t_s, f"the run ended at sim time {self.t_s} s: {self.stderr_text()[-2000:]}"

    def stderr_text(self) -> str:
        if self.proc.poll() is not None:
            self._thread.join(timeout=30)
        return self._buf.decode(errors="replace")
