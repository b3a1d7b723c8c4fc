"""Waiting for a run's own progress (its sim time) instead of a fixed wall time."""

import re
import subprocess
import threading
import time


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
