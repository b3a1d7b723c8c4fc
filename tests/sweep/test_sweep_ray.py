"""The Ray backend against a real Ray cluster that the tests start (`ray start --head`), on
loopback: the same runs as the local backend, the same numbers, the run folders back on the
driver (or written in place with --shared); what a cluster's user trips over (a wrong token, a
cluster already running on the machine, a worker killed under a run, Ctrl-C) said in one line
and cleaned up after."""

import csv
import glob
import importlib.util
import json
import os
import re
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
from dataclasses import dataclass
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

# Which process is whose is read from /proc (a run's folder, its worker, its signal handlers).
linux = pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads processes from /proc")


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class Head:
    address: str
    token: str
    tmpdir: str  # its RAY_TMPDIR: Ray on this machine finds the cluster through a session file there
    sid: int     # the session of its processes: a process of this cluster, and of no other suite's

    def env(self, **changes):
        """The environment of a sweep that has this cluster's token (a change of None removes a variable)."""
        env = os.environ | {"RAY_AUTH_TOKEN": self.token, "RAY_USAGE_STATS_ENABLED": "0"}
        for k, v in changes.items():
            env.pop(k, None) if v is None else env.__setitem__(k, v)
        return env


@pytest.fixture(scope="module")
def ray_head():
    """A one-node Ray cluster of 2 CPUs for this module's tests, its own temp dir and ports (two
    suites at once must not meet), stopped by SIGTERM to `ray start --block`, which takes its
    processes down with it. Its own token too: Ray from 2.5x refuses to start a head without
    one (token authentication on by default), and an older Ray ignores it. Started as a lab's
    script starts it in the background: SIGINT ignored, which its workers inherit."""
    token = secrets.token_hex(32)
    ray_bin = Path(sys.executable).with_name("ray")
    base = tempfile.mkdtemp(prefix="ray")  # short: Ray's socket paths have a length limit
    port = _free_port()
    argv = [str(ray_bin), "start", "--head", "--block", "--node-ip-address", "127.0.0.1", "--port", str(port),
            "--num-cpus", "2", "--include-dashboard", "false", "--disable-usage-stats", "--temp-dir", f"{base}/ray",
            *(a for flag in ("--dashboard-agent-listen-port", "--dashboard-agent-grpc-port", "--runtime-env-agent-port",
                             "--metrics-export-port") for a in (flag, str(_free_port())))]
    log_path = Path(base) / "start.log"
    log = open(log_path, "w+")
    proc = subprocess.Popen(["sh", "-c", 'trap "" INT; exec "$@"', "sh", *argv], stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True, env=os.environ | {"RAY_AUTH_TOKEN": token, "RAY_USAGE_STATS_ENABLED": "0"})
    try:
        wait_for(lambda: "block forever" in log_path.read_text() or proc.poll() is not None, 120, "the Ray head")
        assert proc.poll() is None and "block forever" in log_path.read_text(), log_path.read_text()[-3000:]
        yield Head(f"127.0.0.1:{port}", token, base, proc.pid)
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=90)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        log.close()
        shutil.rmtree(base, ignore_errors=True)


def _rows(out):
    return {r["run_id"]: r for r in csv.DictReader(open(out / "results.csv"))}


def _sweep_file(tmp_path, duration_s, seeds=(1,), **more):
    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump({"scenario": str(CALIBRATION), "set": {"duration_s": duration_s, "expect": []},
                                 "seeds": list(seeds), "metrics": ["robots.r0.distance_travelled_m"], **more},
                                sort_keys=False))
    return f


def _sweep(f, out, *extra, env, wait=True):
    argv = [sys.executable, "-m", "testbed", "sweep", str(f), "--out", str(out), "--no-progress", *map(str, extra)]
    if not wait:
        return subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT, env=env)
    return subprocess.run(argv, capture_output=True, text=True, cwd=ROOT, timeout=600, env=env)


def _status(pid):
    try:
        return Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return ""


def _cmdline(pid):
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace").split("\0")
    except OSError:
        return []


def _session(pid):
    try:
        return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[3])
    except (OSError, IndexError, ValueError):
        return None


def _run_in_its_loop(head, run_id):
    """(its pid, its worker's pid, its temporary folder) of the head's `testbed run` of run
    `run_id`, once it handles SIGTERM itself (its tick loop is under way, and its task told the
    sweep where it runs long before); None until then."""
    for d in Path("/proc").iterdir():
        if not d.name.isdigit() or _session(d.name) != head.sid:
            continue
        argv = _cmdline(d.name)
        if "run" in argv and any("testbed-sweep-" in a and a.endswith(f"/{run_id}.yaml") for a in argv):
            caught = int(next((ln.split()[1] for ln in _status(d.name).splitlines() if ln.startswith("SigCgt:")), "0"), 16)
            if caught & (1 << (signal.SIGTERM - 1)):
                worker = int(next(ln.split()[1] for ln in _status(d.name).splitlines() if ln.startswith("PPid:")))
                return int(d.name), worker, str(Path(argv[argv.index("--out") + 1]).parent)
    return None


def _wait_for_run(head, sweep, run_id):
    wait_for(lambda: _run_in_its_loop(head, run_id) or sweep.poll() is not None, 120, "the run under way on the cluster")
    found = _run_in_its_loop(head, run_id)
    assert found, f"the sweep ended first: {sweep.communicate()[1][-3000:]}"
    return found


def _running(pid, folder):
    return any(folder in a for a in _cmdline(pid))


@pytest.mark.long  # a Ray cluster starts in about 10 s and each task pays Ray's overhead: CI runs it with -m long
def test_ray_backend_runs_the_same_runs_with_the_same_results(tmp_path, ray_head):
    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump({"scenario": str(CALIBRATION), "set": {"duration_s": 1.0, "expect": []},
                                 "seeds": [1], "grid": {"robots.r0.script": [[[10.0, 0.2, 0.0]], [[10.0, 0.3, 0.0]]]},
                                 "metrics": ["robots.r0.distance_travelled_m", "final_poses.r0.*"]}, sort_keys=False))

    def sweep(out, *extra):
        p = _sweep(f, out, *extra, env=ray_head.env())
        assert p.returncode == 0, p.stderr[-3000:]
        return _rows(out)

    local = sweep(tmp_path / "local", "--workers", "2")
    remote = sweep(tmp_path / "ray", "--backend", "ray", "--address", ray_head.address)
    shared = sweep(tmp_path / "shared", "--backend", "ray", "--address", ray_head.address, "--shared")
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
            # Where the run's files are in --out, not where they were on the node.
            log = (tmp_path / out / "logs" / f"{rid}.log").read_text()
            assert "testbed-sweep-" not in log and str(folder / "metrics.json") in log, log


@pytest.mark.long
def test_a_refused_token_is_one_line_and_leaves_out_as_it_was_and_the_file_loses_to_a_command_line_set(
        tmp_path, ray_head):
    f = _sweep_file(tmp_path, 1.0, recording=False)
    out = tmp_path / "out"
    cure = "copy the head's (`ray get-auth-token` on the head node) into RAY_AUTH_TOKEN or ~/.ray/auth_token here"

    wrong = _sweep(f, out, "--backend", "ray", "--address", ray_head.address,
                   env=ray_head.env(RAY_AUTH_TOKEN=secrets.token_hex(32)))
    assert wrong.returncode == 3 and wrong.stderr.splitlines() == [
        f"sweep: --address {ray_head.address}: the cluster refused the Ray token in RAY_AUTH_TOKEN (not the head's "
        f"token); {cure}"], wrong.stderr
    assert not out.exists(), "a sweep that never started a run wrote nothing"
    none = _sweep(f, out, "--backend", "ray", "--address", ray_head.address,
                  env=ray_head.env(RAY_AUTH_TOKEN=None, RAY_AUTH_TOKEN_PATH=None, HOME=str(tmp_path / "home")))
    assert none.returncode == 3 and none.stderr.splitlines() == [
        f"sweep: --address {ray_head.address}: the cluster wants a Ray token and this machine has none; {cure}"], none.stderr
    assert not out.exists()

    # The same command with the head's token: not refused as a second sweep in --out. The
    # sweep file says `recording: false`; the command line's --set wins.
    right = _sweep(f, out, "--backend", "ray", "--address", ray_head.address, "--set", "outputs.recording=true",
                   env=ray_head.env())
    assert right.returncode == 0, right.stderr
    assert f"ray backend: the Ray cluster at {ray_head.address} (1 node, 2 CPUs)" in right.stderr
    assert _rows(out)["s1"]["status"] == "ok" and (out / "runs" / "s1" / "recording.rrd").stat().st_size > 0


@pytest.mark.long
@linux
def test_a_sweep_without_address_starts_a_private_ray_beside_a_running_cluster_and_writes_no_token(
        tmp_path, ray_head):
    # The cluster is the machine's current one (its session file is where Ray looks), and this
    # machine has no token: attaching to it would fail; a bare ray.init() with --workers crashed.
    home = tmp_path / "home"
    home.mkdir()
    env = ray_head.env(RAY_TMPDIR=ray_head.tmpdir, RAY_AUTH_TOKEN=None, RAY_AUTH_TOKEN_PATH=None, RAY_ADDRESS=None,
                       HOME=str(home))
    assert (Path(ray_head.tmpdir) / "ray" / "ray_current_cluster").exists()
    p = _sweep(_sweep_file(tmp_path, 1.0, recording=False), tmp_path / "out", "--backend", "ray", "--workers", "1",
               env=env)
    assert p.returncode == 0, p.stderr[-3000:]
    assert "ray backend: a private Ray of 1 CPU for this sweep, started in " in p.stderr, p.stderr
    assert _rows(tmp_path / "out")["s1"]["status"] == "ok"
    assert not (home / ".ray").exists(), "the private Ray's token was written under the user's home"

    def private_ray_processes():
        return [d.name for d in Path("/proc").iterdir() if d.name.isdigit() and _session(d.name) != ray_head.sid
                and any(ray_head.tmpdir in a for a in _cmdline(d.name))]

    wait_for(lambda: not private_ray_processes(), 60, "the private Ray's processes to end with the sweep")


@pytest.mark.long
@linux
def test_a_run_whose_worker_is_killed_is_crashed_on_its_node_its_folder_removed_and_resume_reruns_it(
        tmp_path, ray_head):
    seed = 100_000 + secrets.randbelow(900_000)  # names this run's process among any others
    f = _sweep_file(tmp_path, 200.0, seeds=[seed], recording=False)
    out = tmp_path / "out"
    sweep = _sweep(f, out, "--backend", "ray", "--address", ray_head.address, env=ray_head.env(), wait=False)
    try:
        run, worker, folder = _wait_for_run(ray_head, sweep, f"s{seed}")
        assert _session(worker) == ray_head.sid and "ray::" in " ".join(_cmdline(worker))
        os.kill(worker, signal.SIGKILL)
        _, err = sweep.communicate(timeout=180)
    finally:
        if sweep.poll() is None:
            sweep.kill()
    assert sweep.returncode == 3, err
    row = _rows(out)[f"s{seed}"]
    assert row["status"] == "crashed" and row["node"] not in ("", "ray", "local") and row["wall_s"] == "", row
    assert f"its Ray task failed on {row['node']} (WorkerCrashedError" in row["error"]
    logs = re.search(r"the worker's log: (\S+) on that node", row["error"]).group(1)
    assert logs.startswith(f"{ray_head.tmpdir}/ray/session_") and logs.endswith(f"_{worker}.log")
    assert glob.glob(logs), f"no {logs}: the hint does not say where the worker's log is"
    assert f"run s{seed} crashed" in err
    wait_for(lambda: not _running(run, folder), 60, "the run to end with its worker")
    assert not Path(folder).exists(), f"{folder} was left on the node"

    resumed = _sweep(f, out, "--backend", "ray", "--address", ray_head.address, "--resume", "--set", "duration_s=0.5",
                     env=ray_head.env())
    assert resumed.returncode == 0 and "0 already complete" in resumed.stderr, resumed.stderr
    assert _rows(out)[f"s{seed}"]["status"] == "ok"


@pytest.mark.long
@linux
def test_ctrl_c_ends_a_ray_run_cleanly_and_brings_back_its_interrupted_folder(tmp_path, ray_head):
    # The head's workers inherit SIGINT ignored and Ray blocks it in them: the run must still
    # end as on Ctrl-C, its folder written, and no temporary folder be left on the node.
    seed = 100_000 + secrets.randbelow(900_000)
    f = _sweep_file(tmp_path, 200.0, seeds=[seed], recording=False)
    out = tmp_path / "out"
    sweep = _sweep(f, out, "--backend", "ray", "--address", ray_head.address, env=ray_head.env(), wait=False)
    try:
        run, _, folder = _wait_for_run(ray_head, sweep, f"s{seed}")
        sweep.send_signal(signal.SIGINT)
        _, err = sweep.communicate(timeout=180)
    finally:
        if sweep.poll() is None:
            sweep.kill()
    assert sweep.returncode == 130, err
    row = _rows(out)[f"s{seed}"]
    assert row["status"] == "interrupted" and "exit 130" in row["error"], row
    m = json.loads((out / "runs" / f"s{seed}" / "metrics.json").read_text())
    assert m["interrupted"] is True and 0 < m["sim_time_s"] < 200.0
    assert float(row["robots.r0.distance_travelled_m"]) == m["robots"]["r0"]["distance_travelled_m"]
    assert not _running(run, folder) and not Path(folder).exists(), f"{folder} was left on the node"


def test_an_address_no_cluster_answers_fails_fast_and_names_it(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump({"scenario": str(CALIBRATION), "set": {"duration_s": 0.5}}))
    port = _free_port()  # bound and closed: nothing listens there
    p = subprocess.run([sys.executable, "-m", "testbed", "sweep", str(f), "--out", str(tmp_path / "out"), "--no-progress",
                        "--backend", "ray", "--address", f"127.0.0.1:{port}"], capture_output=True, text=True, cwd=ROOT,
                       timeout=120)
    assert p.returncode == 3 and f"--address 127.0.0.1:{port}: no Ray cluster answers there" in p.stderr, p.stderr
    assert not (tmp_path / "out").exists()
