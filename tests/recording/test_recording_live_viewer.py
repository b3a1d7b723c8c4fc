"""`testbed run ... --viewer URL` streams the recording live to a real Rerun server process (the
`rerun` binary of the installed rerun-sdk, saving what it receives), while still writing
recording.rrd: the stream arrives while the run goes on, with the same blueprint and data."""

import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from progress_helpers import wait_for
from testbed.recording.readback import blueprint, entity_rows

ROOT = Path(__file__).resolve().parents[2]
RERUN = Path(sys.executable).parent / "rerun"


def _free_tcp_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _rows(path: Path, prefix: str) -> int:
    """Rows logged under an entity prefix so far (0 while the file is not readable yet)."""
    try:
        return sum(n for e, n in entity_rows(path).items() if e.startswith(prefix))
    except Exception:  # a file still being written may end mid-chunk
        return 0


# The server writes a stream, not a finished file: reading it back says so, rightly.
@pytest.mark.filterwarnings("ignore:RRD file has no footer")
def test_run_streams_live_to_a_rerun_server_and_still_writes_the_file(tmp_path):
    port = _free_tcp_port()
    received, log = tmp_path / "received.rrd", tmp_path / "rerun.log"
    server = subprocess.Popen([str(RERUN), "--bind", "127.0.0.1", "--port", str(port), "--save", str(received)],
                              stdout=log.open("wb"), stderr=subprocess.STDOUT)
    run = None
    try:
        wait_for(lambda: "Listening for gRPC" in log.read_text(errors="replace") or server.poll() is not None, 60,
                 "the Rerun server to listen")
        assert server.poll() is None, log.read_text()
        out = tmp_path / "run"
        run = subprocess.Popen([sys.executable, "-m", "testbed.cli", "run", str(ROOT / "scenarios/runtime/natnet.yaml"),
                                "--out", str(out), "--no-progress", "--duration", "3", "--set", "runtime.clock=realtime",
                                "--set", "outputs.flush_every_s=0.5", "--viewer", f"rerun+http://127.0.0.1:{port}/proxy"],
                               cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        # Live: the robots' poses reach the server before the run has ended.
        wait_for(lambda: _rows(received, "/world/robots/") > 0 or run.poll() is not None, 120, "live rows")
        assert run.poll() is None, "the run ended before anything reached the server"
        assert run.wait(timeout=120) == 0, run.stderr.read().decode()[-3000:]
        local = out / "recording.rrd"
        # The robots' poses: one entity per robot, a row every other tick of the 3 s.
        want = {e: n for e, n in entity_rows(local).items() if e.startswith("/world/robots/") and e.count("/") == 3}
        assert len(want) == 3 and all(n > 100 for n in want.values()), want
        wait_for(lambda: {e: n for e, n in entity_rows(received).items() if e in want} == want, 60,
                 "every pose row at the server")
    finally:
        for p in (run, server):
            if p is not None and p.poll() is None:
                p.send_signal(signal.SIGINT)
                try:
                    p.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
    views = lambda bp: sorted(v["ViewBlueprint:display_name"] for k, v in bp.items()  # noqa: E731
                              if k.startswith("/view/") and "ViewBlueprint:display_name" in v)
    assert views(blueprint(received)) == views(blueprint(local)) != []


def test_a_viewer_that_is_not_a_rerun_url_is_bad_input(tmp_path):
    out = tmp_path / "run"
    p = subprocess.run([sys.executable, "-m", "testbed.cli", "run", str(ROOT / "scenarios/drive_demo.yaml"), "--out",
                        str(out), "--viewer", "http://127.0.0.1:9876"], cwd=ROOT, capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 2 and "rerun+http://" in p.stderr
    assert not out.exists() or not any(out.iterdir())
