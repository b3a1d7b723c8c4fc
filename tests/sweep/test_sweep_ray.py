"""The Ray backend against a real Ray cluster that the test starts (`ray start --head`), on
loopback: the same runs as the local backend, the same numbers, the run folders back on the
driver (or written in place with --shared)."""

import csv
import importlib.util
import os
import secrets
import signal
import socket
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
import yaml
from progress_helpers import wait_for

ROOT = Path(__file__).resolve().parents[2]
CALIBRATION = ROOT / "scenarios" / "calibration" / "drive_calibration.yaml"

if importlib.util.find_spec("ray") is None:
    if os.environ.get("TESTBED_REQUIRE_RAY"):  # CI installs the extra: a skip there would hide a failure
        raise RuntimeError("TESTBED_REQUIRE_RAY is set but Ray is not installed")
    pytest.skip("Ray is not installed (pip install -e '.[ray]')", allow_module_level=True)


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def ray_cluster(monkeypatch):
    """A one-node Ray cluster of 2 CPUs, its own temp dir and ports (two suites at once must not
    meet), stopped by SIGTERM to `ray start --block`, which takes its processes down with it.
    Its own token too: Ray from 2.5x refuses to start a head without one (token authentication
    on by default), and an older Ray ignores it; the sweeps started by the test inherit it."""
    monkeypatch.setenv("RAY_AUTH_TOKEN", secrets.token_hex(32))
    ray_bin = Path(sys.executable).with_name("ray")
    tmp = tempfile.mkdtemp(prefix="ray")  # short: Ray's socket paths have a length limit
    port = _free_port()
    argv = [str(ray_bin), "start", "--head", "--block", "--node-ip-address", "127.0.0.1", "--port", str(port),
            "--num-cpus", "2", "--include-dashboard", "false", "--disable-usage-stats", "--temp-dir", tmp,
            *(a for flag in ("--dashboard-agent-listen-port", "--dashboard-agent-grpc-port", "--runtime-env-agent-port",
                             "--metrics-export-port") for a in (flag, str(_free_port())))]
    log = open(Path(tmp) / "start.log", "w+")
    proc = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
                            env=os.environ | {"RAY_USAGE_STATS_ENABLED": "0"})
    wait_for(lambda: "block forever" in Path(log.name).read_text() or proc.poll() is not None, 120, "the Ray head")
    assert proc.poll() is None and "block forever" in Path(log.name).read_text(), Path(log.name).read_text()[-3000:]
    try:
        yield f"127.0.0.1:{port}"
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=90)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        log.close()


def _rows(out):
    return {r["run_id"]: r for r in csv.DictReader(open(out / "results.csv"))}


@pytest.mark.long  # a Ray cluster starts in about 10 s and each task pays Ray's overhead: CI runs it with -m long
def test_ray_backend_runs_the_same_runs_with_the_same_results(tmp_path, ray_cluster):
    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump({"scenario": str(CALIBRATION), "set": {"duration_s": 1.0, "expect": []},
                                 "seeds": [1], "grid": {"robots.r0.script": [[[10.0, 0.2, 0.0]], [[10.0, 0.3, 0.0]]]},
                                 "metrics": ["robots.r0.distance_travelled_m", "final_poses.r0.*"]}, sort_keys=False))

    def sweep(out, *extra):
        p = subprocess.run([sys.executable, "-m", "testbed", "sweep", str(f), "--out", str(out), "--no-progress", *extra],
                           capture_output=True, text=True, cwd=ROOT, timeout=600)
        assert p.returncode == 0, p.stderr[-3000:]
        return _rows(out)

    local = sweep(tmp_path / "local", "--workers", "2")
    remote = sweep(tmp_path / "ray", "--backend", "ray", "--address", ray_cluster)
    shared = sweep(tmp_path / "shared", "--backend", "ray", "--address", ray_cluster, "--shared")
    assert sorted(local) == sorted(remote) == sorted(shared) == ["p000-s1", "p001-s1"]
    metric_cols = [k for k in local["p000-s1"] if k.startswith(("robots.", "final_poses.")) and k != "robots.r0.script"]
    assert len(metric_cols) == 4
    for rid in local:
        assert remote[rid]["status"] == shared[rid]["status"] == "ok"
        assert remote[rid]["node"] == shared[rid]["node"] not in ("", "local") and local[rid]["node"] == "local"
        for k in metric_cols:  # lockstep and seeded: which machine ran it does not matter
            assert remote[rid][k] == shared[rid][k] == local[rid][k], (rid, k)
        for out in ("ray", "shared"):
            folder = tmp_path / out / "runs" / rid
            assert (folder / "metrics.json").exists() and (folder / "recording.rrd").stat().st_size > 0
            assert (tmp_path / out / "logs" / f"{rid}.log").exists()


def test_an_address_no_cluster_answers_fails_fast_and_names_it(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump({"scenario": str(CALIBRATION), "set": {"duration_s": 0.5}}))
    port = _free_port()  # bound and closed: nothing listens there
    p = subprocess.run([sys.executable, "-m", "testbed", "sweep", str(f), "--out", str(tmp_path / "out"), "--no-progress",
                        "--backend", "ray", "--address", f"127.0.0.1:{port}"], capture_output=True, text=True, cwd=ROOT,
                       timeout=120)
    assert p.returncode == 3 and f"--address 127.0.0.1:{port}: no Ray cluster answers there" in p.stderr, p.stderr
