import signal
import subprocess
import sys

import pytest

from runtime_helpers import ROOT


@pytest.fixture
def launch(tmp_path):
    """Start `testbed run` as its own OS process (like a user would); kill it at the end."""
    procs = []

    def start(scenario, *extra, out=None, progress=False):
        """progress=True keeps the progress bar on stderr, for runtime_helpers.SimClock."""
        out = out or tmp_path / "run"
        p = subprocess.Popen([sys.executable, "-m", "testbed.cli", "run", str(scenario), "--out", str(out),
                              *([] if progress else ["--no-progress"]), *extra], cwd=ROOT,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        procs.append(p)
        return p, out
    yield start
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGKILL)
            p.wait()
