"""Where a sweep's runs execute: this machine's cores (`local`) or a Ray cluster (`ray`).

Either way a run is an ordinary `testbed run` child process of its own, given the resolved
scenario, so one that crashes cannot take the sweep down and its folder is what `testbed run`
writes. Ports never collide between concurrent runs because every run binds ephemeral ports
and publishes them in its own endpoints.json.

The Ray backend is Ray's scheduler, not ours: each run is a task declaring the CPUs it keeps
busy (capped at the largest node's, or it would never be placed), and its folder comes back to
the driver as a tar archive (or is written in place when the output folder is shared by every
node). Without an address the sweep starts a private Ray of its own, never a cluster that
happens to run on this machine. A task reports its run's node, worker and temporary folder as
the run starts, so a run whose worker dies is reported as crashed there, and its folder removed.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import secrets
import shutil
import signal
import subprocess
import sys
import tarfile
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from .. import exit_codes
from ..batch import Job, run_jobs, testbed_run_argv
from .plan import PlannedRun

# on_done(run, returncode or None when it never ended, wall_s or None when unknown, log text, where it ran,
# stopped: the sweep's Ctrl-C ended it, lost: why the backend lost the run (its Ray worker died) or None);
# wall_s is the `testbed run` child's own wall time, start to exit.
OnDone = Callable[[PlannedRun, "int | None", "float | None", str, str, bool, "str | None"], None]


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


class BackendError(RuntimeError):
    """The backend could not start (Ray missing, no cluster at the address, a refused token):
    no run has started, and the sweep has written nothing."""


def _ray_run(scenario_text: str, run_id: str, shared_out: str | None):
    """The Ray task: one `testbed run` on whichever node Ray chose. A generator: it reports
    where the run is as soon as it has started, then the run's result, so that a run whose
    worker dies, or that the sweep's Ctrl-C stops, is still known by its node, its worker and
    its temporary folder (which `_ray_clear` then removes)."""
    import ray

    tmp = tempfile.mkdtemp(prefix=f"testbed-sweep-{run_id}-")
    proc = None
    # ray.cancel reaches a task as a SIGINT, which a node started in the background (`ray start`
    # from a script) hands its workers ignored: the sweep's Ctrl-C would then not end the run,
    # and the end of the sweep's job would kill it outright, its folder half written.
    sigint = _sigint_handled()
    try:
        f = Path(tmp) / f"{run_id}.yaml"
        f.write_text(scenario_text)
        out = Path(shared_out) / "runs" / run_id if shared_out else Path(tmp) / "run"
        # Into a file, not this worker's pipe: should the worker die, what the run printed is
        # still on the node for `_ray_clear` to send back.
        log = Path(tmp) / "run.log"
        with open(log, "wb") as log_file:
            t0 = time.perf_counter()
            proc = subprocess.Popen(testbed_run_argv(f, out, []), stdout=log_file, stderr=subprocess.STDOUT,
                                    stdin=subprocess.DEVNULL)
        yield {"node_id": ray.get_runtime_context().get_node_id(), "worker_pid": os.getpid(), "run_pid": proc.pid,
               "tmp": tmp}
        while proc.poll() is None:
            # In slices: ray.cancel raises its KeyboardInterrupt between Python bytecodes, never
            # inside a wait that blocks in C.
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(timeout=1.0)
    except KeyboardInterrupt:
        # ray.cancel, on the sweep's Ctrl-C. The run is told to end as on Ctrl-C and this task
        # ends at once (a cancelled task's later reports never reach the sweep), leaving the
        # folder to the `_ray_clear` that the sweep sends to wait for the run's end and take the
        # folder back. SIGTERM, which `testbed run` takes for Ctrl-C: a Ray worker blocks SIGINT,
        # and the run inherited the block.
        if proc is not None:
            proc.terminate()
        else:
            shutil.rmtree(tmp, ignore_errors=True)
        raise
    except BaseException:
        if proc is not None:
            proc.terminate()
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    finally:
        if sigint is not None:
            signal.signal(signal.SIGINT, sigint)  # the worker runs other tasks after this one
    wall = time.perf_counter() - t0
    archive = _archive(out) if not shared_out else None
    text = log.read_text(errors="replace")
    shutil.rmtree(tmp, ignore_errors=True)
    yield {"returncode": proc.returncode, "wall_s": wall, "log": text, "archive": archive}


def _sigint_handled():
    """SIGINT raises KeyboardInterrupt from here on; returns the handler it had (None: left alone)."""
    try:
        return signal.signal(signal.SIGINT, signal.default_int_handler)
    except ValueError:  # not the main thread: Ray's cancel cannot reach it either way
        return None


def _archive(folder: Path) -> bytes | None:
    if not folder.is_dir():
        return None
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w") as tar:
        tar.add(folder, arcname=".")
    return buf.getvalue()


def _ray_clear(tmp: str, run_pid: int, grace_s: float, folder: bool) -> dict:
    """On the node of a task that ended without reporting its run (its worker died, or the
    sweep's Ctrl-C cancelled it): wait up to `grace_s` for that task's `testbed run` to end on
    its own, then end it (SIGTERM, so that it ends its own processes as on Ctrl-C), and remove
    the task's temporary folder, which nothing else would. Returns what the run printed and,
    with `folder`, its run folder as an archive."""
    deadline = time.monotonic() + grace_s
    while _runs_in(run_pid, tmp) and time.monotonic() < deadline:
        time.sleep(0.1)  # not our child: nothing to wait on but its entry in /proc
    if _runs_in(run_pid, tmp):
        with contextlib.suppress(ProcessLookupError):
            os.kill(run_pid, signal.SIGTERM)
        deadline = time.monotonic() + 30.0
        while _runs_in(run_pid, tmp) and time.monotonic() < deadline:
            time.sleep(0.1)
        if _runs_in(run_pid, tmp):
            with contextlib.suppress(ProcessLookupError):
                os.kill(run_pid, signal.SIGKILL)
    log = Path(tmp) / "run.log"
    back = {"found": Path(tmp).is_dir(), "log": log.read_text(errors="replace") if log.exists() else "",
            "archive": _archive(Path(tmp) / "run") if folder else None}
    shutil.rmtree(tmp, ignore_errors=True)
    return back


def _runs_in(pid: int, tmp: str) -> bool:
    """Whether process `pid` is still the run started in folder `tmp` (an exited run's zombie,
    or another process given its pid since, is not)."""
    try:
        return tmp.encode() in Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        if Path("/proc/self").exists():
            return False
    try:  # no /proc (macOS): the pid alone
        os.kill(pid, 0)
    except OSError:
        return False
    return True


def _reachable(address: str, timeout_s: float = 15.0) -> None:
    """Fail fast on a cluster address nobody answers: ray.init retries it for minutes."""
    import socket
    host, sep, port = address.rpartition(":")
    if not sep or not port.isdigit() or "://" in address:
        return  # `auto`, `ray://...`: Ray's own forms, left to Ray
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as exc:
        raise BackendError(f"--address {address}: no Ray cluster answers there ({exc.strerror or exc}); "
                           "`ray start --head` prints the address to give") from None


def _token_source() -> str | None:
    """Where Ray on this machine takes its token from, in Ray's order (None: nowhere)."""
    if os.environ.get("RAY_AUTH_TOKEN"):
        return "RAY_AUTH_TOKEN"
    if os.environ.get("RAY_AUTH_TOKEN_PATH"):
        return f"RAY_AUTH_TOKEN_PATH ({os.environ['RAY_AUTH_TOKEN_PATH']})"
    home = Path.home() / ".ray" / "auth_token"
    return str(home) if home.exists() else None


_TOKEN_FIX = "copy the head's (`ray get-auth-token` on the head node) into RAY_AUTH_TOKEN or ~/.ray/auth_token here"


def _join_failed(address: str, exc: Exception) -> str:
    """Why ray.init could not join the cluster, in one line with its cure."""
    text = str(exc).strip()
    source = _token_source()
    if type(exc).__name__ == "AuthenticationError":  # Ray 2.5x and later: token authentication
        if "InvalidAuthToken" in text:
            return (f"--address {address}: the cluster refused the Ray token in {source} (not the head's token); "
                    f"{_TOKEN_FIX}")
        if source is None:
            return f"--address {address}: the cluster wants a Ray token and this machine has none; {_TOKEN_FIX}"
        return (f"--address {address}: this machine sends a Ray token (in {source}) and the cluster has token "
                "authentication off; set RAY_AUTH_MODE=disabled for the sweep, or start the cluster with a token")
    first = text.splitlines()[0] if text else ""
    return f"--address {address}: could not join the Ray cluster ({type(exc).__name__}: {first})"


@contextlib.contextmanager
def _ray_stderr_held():
    """Ray's core writes its own warnings straight to file descriptor 2 while it connects (a
    refused token: a C++ log line, then the exception). Held back here, they are passed on
    only when it connected, so that a sweep that could not is told in the sweep's one line."""
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as held:
        os.dup2(held.fileno(), 2)
        connected = False
        try:
            yield
            connected = True
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            if connected:
                held.seek(0)
                sys.stderr.write(held.read().decode(errors="replace"))


@dataclass
class RaySession:
    """The sweep's connection to Ray: `what` it is (for the sweep's first line); `close()` ends it,
    and a private Ray with it."""

    what: str
    _own_token: bool = False

    def close(self) -> None:
        import ray
        ray.shutdown()
        if self._own_token:
            os.environ.pop("RAY_AUTH_TOKEN", None)


def connect_ray(address: str | None, cpus: float | None) -> RaySession:
    """Join the cluster at `address`, or (None) start a private Ray of `cpus` CPUs (default:
    this machine's) for this sweep. BackendError, in one line, when neither can be done."""
    try:
        import ray
    except ImportError:
        raise BackendError("the ray backend needs Ray: pip install -e '.[ray]'") from None
    if address:
        _reachable(address)
        try:
            with _ray_stderr_held():
                ray.init(address=address, log_to_driver=False, configure_logging=False)
        except KeyboardInterrupt:
            ray.shutdown()
            raise
        except Exception as exc:  # noqa: BLE001  whatever Ray raised, it is the cluster's answer: said in one line
            raise BackendError(_join_failed(address, exc)) from None
        nodes = [n for n in ray.nodes() if n["Alive"]]
        n_cpus = sum(float(n["Resources"].get("CPU", 0)) for n in nodes)
        return RaySession(f"the Ray cluster at {address} ({_count(len(nodes), 'node')}, {_count(n_cpus, 'CPU')})")
    # A private Ray even when a cluster runs on this machine: a bare ray.init() would join that
    # one (found through its session file), refuse --workers for it, and run the sweep on
    # someone else's cluster unasked; `--address auto` joins it on purpose.
    own_token = _give_private_token()
    t0 = time.perf_counter()
    try:
        ray.init(address="local", num_cpus=max(1, int(cpus)) if cpus else None, include_dashboard=False,
                 log_to_driver=False, configure_logging=False)
    except BaseException as exc:
        ray.shutdown()  # what of it had started (Ctrl-C while it started)
        if own_token:
            os.environ.pop("RAY_AUTH_TOKEN", None)
        if not isinstance(exc, Exception):
            raise
        first = (str(exc).strip().splitlines() or [""])[0]
        raise BackendError(f"could not start a private Ray for the sweep ({type(exc).__name__}: {first})") from None
    n_cpus = sum(float(n["Resources"].get("CPU", 0)) for n in ray.nodes() if n["Alive"])
    return RaySession(f"a private Ray of {_count(n_cpus, 'CPU')} for this sweep, started in "
                      f"{time.perf_counter() - t0:.1f} s", own_token)


def _count(n: float, what: str) -> str:
    return f"{n:g} {what}{'s' * (n != 1)}"


def _give_private_token() -> bool:
    """A private Ray under token authentication (Ray 2.5x and later) needs a token, and with
    none on this machine Ray writes one to ~/.ray/auth_token: a file of the user's that
    outlives the sweep and that every later `ray start` here takes for the lab's. The sweep
    gives its own Ray a throwaway token in its environment instead (nothing is written);
    True when it did."""
    if os.environ.get("RAY_AUTH_MODE", "").lower() == "disabled" or _token_source() is not None:
        return False
    os.environ["RAY_AUTH_TOKEN"] = secrets.token_hex(32)
    return True


def _logs_dir(node: dict) -> str:
    """A node's Ray log folder: `logs` in its session folder, where its raylet's socket is."""
    sock = Path(node.get("RayletSocketName") or "")
    if sock.parent.name == "sockets":
        return str(sock.parent.parent / "logs")
    return "<the node's Ray temp folder>/session_latest/logs"


def _as_in_out(log: str, tmp: str, out: Path, r: PlannedRun, folder_back: bool) -> str:
    """A Ray run's output with the node's temporary paths given as where those files are in
    --out (its scenario; its run folder when that came back)."""
    log = log.replace(f"{tmp}/{r.run_id}.yaml", str(scenario_path(out, r)))
    if folder_back:
        folder = str(out / "runs" / r.run_id)
        log = re.sub(re.escape(f"{tmp}/run") + r"(?![\w.-])", lambda _: folder, log)
    return log


def run_ray(runs: list[PlannedRun], out: Path, shared: bool, on_done: OnDone) -> None:
    """Run as Ray tasks on the cluster `connect_ray` joined. Every node needs this project
    installed (the same version). Ctrl-C cancels the tasks, waits for their runs to end
    cleanly, reports those (their folders back), and raises KeyboardInterrupt."""
    import ray

    nodes = {n["NodeID"]: n for n in ray.nodes() if n["Alive"]}

    def node(node_id: str) -> dict:
        if node_id not in nodes:  # a node that joined since
            nodes.update({n["NodeID"]: n for n in ray.nodes()})
        return nodes.get(node_id, {})

    largest = max(float(n["Resources"].get("CPU", 0)) for n in nodes.values())
    task = ray.remote(max_retries=0, num_returns="streaming")(_ray_run)
    pending, started = {}, {}
    for r in runs:
        gen = task.options(num_cpus=min(r.cost, largest), name=f"testbed-{r.run_id}").remote(
            r.scenario_text, r.run_id, str(out.resolve()) if shared else None)
        pending[gen] = r

    def take(gen) -> None:
        """The task's next report: its start, or its end (the run reported and no longer pending)."""
        r = pending[gen]
        try:
            msg = ray.get(next(gen))
        except Exception as exc:  # noqa: BLE001  the task failed: that run's error, not the sweep's
            del pending[gen]
            _report_lost(r, started.get(r.run_id), exc, node, out, on_done)
            return
        if "returncode" not in msg:
            started[r.run_id] = msg
            return
        del pending[gen]
        if msg["archive"] is not None:
            _unpack(msg["archive"], out / "runs" / r.run_id)
        start = started[r.run_id]
        log = _as_in_out(msg["log"], start["tmp"], out, r, folder_back=not shared)
        where = node(start["node_id"]).get("NodeManagerAddress", "ray")
        on_done(r, msg["returncode"], msg["wall_s"], log, where, False)

    try:
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            take(ready[0])
    except KeyboardInterrupt:
        # The reports already there first: a run that started since the last one was read
        # would otherwise be cancelled unknown, its folder left behind.
        ready, _ = ray.wait(list(pending), num_returns=len(pending), timeout=0) if pending else ([], [])
        for gen in ready:
            with contextlib.suppress(Exception):
                take(gen)
        for gen in pending:
            ray.cancel(gen)
        _settle([(r, started[r.run_id]) for r in pending.values() if r.run_id in started], node, out, shared, on_done)
        raise


def _unpack(archive: bytes, dest: Path) -> None:
    if dest.exists():
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(dest, filter="data")


def _clear(start: dict, grace_s: float, folder: bool):
    """`_ray_clear` on the run's own node; its object ref."""
    import ray
    from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

    return ray.remote(_ray_clear).options(
        num_cpus=0, max_retries=0, name="testbed-clear",
        scheduling_strategy=NodeAffinitySchedulingStrategy(start["node_id"], soft=False),
    ).remote(start["tmp"], start["run_pid"], grace_s, folder)


def _cleared(ref, timeout_s: float) -> dict | None:
    """What `_ray_clear` sent back, or None when its node did not answer (gone, or too busy)."""
    import ray

    ready, _ = ray.wait([ref], timeout=timeout_s)
    if not ready:
        ray.cancel(ref, force=True)
        return None
    try:
        return ray.get(ref)
    except Exception:  # noqa: BLE001  its node died meanwhile: the folder is left, and the report says so
        return None


def _settle(stopped: list[tuple[PlannedRun, dict]], node: Callable[[str], dict], out: Path, shared: bool,
            on_done: OnDone) -> None:
    """After the sweep's Ctrl-C cancelled these started runs: each run ends as on Ctrl-C and
    writes its folder (interrupted part way), which comes back, and its temporary folder goes."""
    refs = [(r, start, _clear(start, 90.0, folder=not shared)) for r, start in stopped]
    for r, start, ref in refs:
        back = _cleared(ref, 150.0)
        if back is None or not back["found"]:
            # Its node did not answer, or the task had ended and its report was cancelled with
            # it: the row stays not_run, and --resume runs it again.
            continue
        if back["archive"] is not None:
            _unpack(back["archive"], out / "runs" / r.run_id)
        log = _as_in_out(back["log"], start["tmp"], out, r, folder_back=not shared)
        try:
            code = exit_codes.of_run(json.loads((out / "runs" / r.run_id / "metrics.json").read_text()))
        except (OSError, ValueError, KeyError):
            code = None
        on_done(r, code, None, log, node(start["node_id"]).get("NodeManagerAddress", "ray"), True)


def _report_lost(r: PlannedRun, start: dict | None, exc: Exception, node: Callable[[str], dict], out: Path,
                 on_done: OnDone) -> None:
    """A run whose Ray task failed (its worker killed, out of memory, its node lost): reported
    as crashed, on its node, with where that worker's log is; its temporary folder removed on
    the node, or named when it could not be."""
    import ray

    text = str(exc).strip()
    what = (text.splitlines() or [""])[-1 if isinstance(exc, ray.exceptions.RayTaskError) else 0]
    what = what.replace(" Check python-core-worker-*.log files for more information.", "")
    if start is None:
        reason = f"its Ray task failed before the run started ({type(exc).__name__}: {what})"
        on_done(r, None, None, reason + "\n", "ray", False, reason)
        return
    n = node(start["node_id"])
    where = n.get("NodeManagerAddress", start["node_id"])
    reason = (f"its Ray task failed on {where} ({type(exc).__name__}: {what}); the worker's log: "
              f"{_logs_dir(n)}/python-core-worker-*_{start['worker_pid']}.log on that node")
    back = _cleared(_clear(start, 0.0, folder=False), 120.0)
    if back is None:
        reason += f"; its temporary folder {start['tmp']} may be left there (--resume does not need it)"
        note = ""
    else:
        note = f"its temporary folder there, {start['tmp']}, was removed; --resume runs it again\n"
    printed = _as_in_out(back["log"], start["tmp"], out, r, folder_back=False) if back else ""
    log = reason + "\n" + note + (f"what the run printed up to then:\n{printed}" if printed.strip() else "")
    on_done(r, None, None, log, where, False, reason)
