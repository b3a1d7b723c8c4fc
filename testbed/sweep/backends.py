"""Where a sweep's runs execute: this machine's cores (`local`) or a Ray cluster (`ray`).

Either way a run is an ordinary `testbed run` child process of its own, given the resolved
scenario, so one that crashes cannot take the sweep down and its folder is what `testbed run`
writes. Ports never collide between concurrent runs because every run binds ephemeral ports
and publishes them in its own endpoints.json.

The Ray backend is Ray's scheduler, not ours: each run is a task declaring the CPUs it keeps
busy (capped at the largest node's, or it would never be placed), and its folder comes back to
the driver as a tar archive (or is written in place when the output folder is shared by every
node).
"""

from __future__ import annotations

import io
import shutil
import signal
import subprocess
import tarfile
import tempfile
import time
from pathlib import Path
from typing import Callable

from ..batch import Job, run_jobs, testbed_run_argv
from .plan import PlannedRun

# on_done(run, returncode or None when it never ended, wall_s or None when unknown, log text, where it ran,
# stopped: the sweep's Ctrl-C ended it); wall_s is the `testbed run` child's own wall time, start to exit.
OnDone = Callable[[PlannedRun, "int | None", "float | None", str, str, bool], None]


def scenario_path(out: Path, run: PlannedRun) -> Path:
    """Where the sweep keeps a run's resolved scenario (written before anything runs)."""
    return out / "scenarios" / f"{run.run_id}.yaml"


def run_local(runs: list[PlannedRun], out: Path, budget: float, on_done: OnDone) -> None:
    """Run on this machine, at most `budget` cores' worth at once (batch.run_jobs). Ctrl-C ends
    the running children cleanly, reports each of them, and raises KeyboardInterrupt."""
    by_job = {}
    jobs = []
    for r in runs:
        job = Job(r.run_id, testbed_run_argv(scenario_path(out, r), out / "runs" / r.run_id, []), r.cost,
                  out / "logs" / f"{r.run_id}.log")
        by_job[id(job)] = r
        jobs.append(job)

    reported = set()

    def done(job: Job, stopped: bool = False) -> None:
        reported.add(id(job))
        log = job.log.read_text(errors="replace") if job.log.exists() else ""
        on_done(by_job[id(job)], job.returncode, job.wall_s, log, "local", stopped)

    try:
        run_jobs(jobs, budget, on_done=done)
    except KeyboardInterrupt:
        # The runs under way ended on the interrupt and wrote their folders: they are
        # interrupted runs, not runs that never started.
        for job in jobs:
            if job.returncode is not None and id(job) not in reported:
                done(job, stopped=True)
        raise


def _ray_run(scenario_text: str, run_id: str, shared_out: str | None) -> dict:
    """The Ray task: one `testbed run` on whichever node Ray chose."""
    import ray

    with tempfile.TemporaryDirectory(prefix="testbed-sweep-") as tmp:
        f = Path(tmp) / f"{run_id}.yaml"
        f.write_text(scenario_text)
        out = Path(shared_out) / "runs" / run_id if shared_out else Path(tmp) / "run"
        t0 = time.perf_counter()
        proc = subprocess.Popen(testbed_run_argv(f, out, []), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL)
        try:
            log, _ = proc.communicate()
        except KeyboardInterrupt:  # ray.cancel: the run ends cleanly, as on Ctrl-C
            proc.send_signal(signal.SIGINT)
            try:
                proc.communicate(timeout=60)
            except subprocess.TimeoutExpired:
                proc.kill()
            raise
        wall = time.perf_counter() - t0
        archive = None
        if not shared_out and out.is_dir():
            buf = io.BytesIO()
            with tarfile.open(fileobj=buf, mode="w") as tar:
                tar.add(out, arcname=".")
            archive = buf.getvalue()
        return {"returncode": proc.returncode, "wall_s": wall, "log": log.decode(errors="replace"),
                "archive": archive, "node_id": ray.get_runtime_context().get_node_id()}


def _reachable(address: str, timeout_s: float = 15.0) -> None:
    """Fail fast on a cluster address nobody answers: ray.init retries it for minutes."""
    import socket
    host, sep, port = address.rpartition(":")
    if not sep or not port.isdigit() or "://" in address:
        return  # `auto`, `ray://...`: Ray's own forms, left to Ray
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as exc:
        raise RuntimeError(f"--address {address}: no Ray cluster answers there ({exc.strerror or exc}); "
                           "`ray start --head` prints the address to give") from None


def run_ray(runs: list[PlannedRun], out: Path, address: str | None, shared: bool, on_done: OnDone,
            budget: float | None = None) -> None:
    """Run as Ray tasks on the cluster at `address` (None: a local Ray started for this sweep,
    with `budget` CPUs). Every node needs this project installed (the same version)."""
    try:
        import ray
    except ImportError:
        raise RuntimeError("the ray backend needs Ray: pip install -e '.[ray]'") from None
    if address:
        _reachable(address)
        ray.init(address=address, log_to_driver=False, configure_logging=False)
    else:
        ray.init(num_cpus=int(budget) if budget else None, include_dashboard=False, log_to_driver=False,
                 configure_logging=False)
    try:
        nodes = [n for n in ray.nodes() if n["Alive"]]
        largest = max(float(n["Resources"].get("CPU", 0)) for n in nodes)
        address_of = {n["NodeID"]: n["NodeManagerAddress"] for n in nodes}  # the address the node was started with
        task = ray.remote(max_retries=0)(_ray_run)
        pending = {}
        for r in runs:
            ref = task.options(num_cpus=min(r.cost, largest), name=f"testbed-{r.run_id}").remote(
                r.scenario_text, r.run_id, str(out.resolve()) if shared else None)
            pending[ref] = r
        try:
            while pending:
                ready, _ = ray.wait(list(pending), num_returns=1)
                r = pending.pop(ready[0])
                try:
                    res = ray.get(ready[0])
                except Exception as exc:  # noqa: BLE001  the task itself failed: that run's error, not the sweep's
                    on_done(r, None, None, f"ray task failed: {exc}", "ray", False)
                    continue
                if res["archive"] is not None:
                    dest = out / "runs" / r.run_id
                    if dest.exists():
                        shutil.rmtree(dest)
                    dest.mkdir(parents=True)
                    with tarfile.open(fileobj=io.BytesIO(res["archive"])) as tar:
                        tar.extractall(dest, filter="data")
                on_done(r, res["returncode"], res["wall_s"], res["log"], address_of.get(res["node_id"], res["node_id"]), False)
        except KeyboardInterrupt:
            for ref in pending:
                ray.cancel(ref)
            raise
    finally:
        ray.shutdown()
