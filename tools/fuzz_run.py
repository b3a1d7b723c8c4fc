"""Fuzz a whole lockstep run and check that hostile traffic changed nothing.

Runs `scenarios/runtime/fuzz_target.yaml` twice as separate `testbed run` processes, signing on.
In both, this program is robot r3's outside agent (docs/protocol.md: HELLO, a signed halted-in-
place COMMAND per SENSOR). In the second, it also sends `--datagrams` hostile datagrams
(`testbed.protocol.hostile`: random, truncated, bit flips, wrong magic / version / type / flags,
absurd counts, NaN/inf, forged valid messages unsigned and with a wrong key, replays of signed
datagrams captured from the run) spread over the run's ticks, at every endpoint of the run, half
from r3's own address (an insider's address, past the foreign check) and half from a stranger's
socket. It then compares the two runs' trajectories, which must be bit-identical, and prints
every process's drop counters.

    python tools/fuzz_run.py                          # 100 000 datagrams, 10 s run
    python tools/fuzz_run.py --datagrams 5000 --duration 3 --json out.json

Exit status 0 when the runs are bit-identical and no process of the fuzzed run died, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import socket
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from testbed.protocol.codec import (  # noqa: E402
    MAGIC, CommandMsg, HaltReason, HelloMsg, Role, SensorMsg, ShutdownMsg, StartMsg, decode_with_header)
from testbed.protocol.hostile import hostile_datagrams  # noqa: E402
from testbed.protocol.signing import Signer, Verifier, parse_key  # noqa: E402
from testbed.runtime.ports import free_udp_port  # noqa: E402
from testbed.transport.endpoints import read_run_info  # noqa: E402

SCENARIO = ROOT / "scenarios" / "runtime" / "fuzz_target.yaml"
ROBOT = 3  # r3: the outside robot this program drives


def _wait_file(path: Path, proc: subprocess.Popen, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while not path.exists():
        if proc.poll() is not None:
            raise RuntimeError(f"testbed run exited with {proc.returncode} before writing {path}")
        if time.monotonic() > deadline:
            raise RuntimeError(f"{path} not written within {timeout_s} s")
        time.sleep(0.05)


def one_run(out: Path, duration_s: float, n_hostile: int, seed: int) -> dict:
    """One run with this program as r3's agent; returns what it sent and the run's metrics."""
    port = free_udp_port("127.0.0.1")
    proc = subprocess.Popen([sys.executable, "-m", "testbed.cli", "run", str(SCENARIO), "--out", str(out), "--no-progress",
                             "--duration", str(duration_s), "--set", f"robots.r3.agent.port={port}"],
                            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    sent: Counter = Counter()
    try:
        _wait_file(out / "endpoints.json", proc, 120)
        info = read_run_info(out / "endpoints.json")
        key = parse_key((out / info.signing["key_file"]).read_text(), "signing.key")
        signer, verifier = Signer(key, Role.AGENT, ROBOT, info.run_id), Verifier(key, info.run_id)
        sim = info.find(Role.SIM).address
        targets = [e.address for e in info.endpoints if not (e.role == Role.AGENT and e.robot_id == ROBOT)]
        n_ticks = int(round(duration_s * 100))
        per_tick = -(-n_hostile // max(1, n_ticks - 1)) if n_hostile else 0
        rng = np.random.default_rng(seed)
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.bind(("127.0.0.1", port))
        sock.settimeout(0.2)
        stranger = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        seq, captured, started, left = 0, [], False, n_hostile
        session = int(rng.integers(2**32))
        deadline = time.monotonic() + 60 + 30 * duration_s

        def send(msg) -> None:
            nonlocal seq
            sock.sendto(signer.sign(msg.encode(seq), project=True), sim)
            seq += 1

        while time.monotonic() < deadline:
            if not started:
                send(HelloMsg(Role.AGENT, ROBOT, port, session))
            try:
                data, _ = sock.recvfrom(65536)
            except socket.timeout:
                continue
            captured = (captured + [data])[-256:]
            try:
                plain, _ = verifier.check(data, project=data[:4] == MAGIC)
            except ValueError:
                continue
            if plain[:4] != MAGIC:
                continue  # a thesis packet: this agent holds still and needs no pose
            _, msg = decode_with_header(plain)
            if isinstance(msg, StartMsg):
                started = True
            elif isinstance(msg, ShutdownMsg):
                send(CommandMsg(ROBOT, 0, 0.0, 0.0, halt_reason=HaltReason.SHUTDOWN))
                break
            elif isinstance(msg, SensorMsg):
                started = True
                send(CommandMsg(ROBOT, msg.tick, 0.0, 0.0))
                if left > 0 and msg.tick > 0:
                    k = min(per_tick, left)
                    # Kinds come in turn: who sends and to whom is drawn, so every kind reaches
                    # every endpoint from both addresses.
                    who = rng.integers(2, size=k)
                    to = rng.integers(len(targets), size=k)
                    for bad, w, t in zip(hostile_datagrams(rng, k, 4, captured, tick=msg.tick), who, to):
                        (sock if w else stranger).sendto(bad, targets[t])
                    sent["insider"] += int(who.sum())
                    sent["stranger"] += int(k - who.sum())
                    left -= k
        sock.close()
        stranger.close()
        _, err = proc.communicate(timeout=120)
        if proc.returncode != 0:
            raise RuntimeError(f"testbed run exited with {proc.returncode}: {err.decode()[-1500:]}")
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return {"sent": dict(sent), "metrics": json.loads((out / "metrics.json").read_text())}


def trajectory_figures(m: dict) -> dict:
    """What must not change: every robot's final pose, path length, speeds, estimation error."""
    out = {"final_poses": m["final_poses"]}
    for rid, r in m["robots"].items():
        a = r.get("agent") or {}
        out[rid] = [r["distance_travelled_m"], r["peak_speed_mps"], a.get("estimation_rms_position_m"),
                    a.get("estimation_rms_yaw_rad"), a.get("commands_received")]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--datagrams", type=int, default=100_000, help="hostile datagrams to send (default 100000)")
    ap.add_argument("--duration", type=float, default=10.0, help="sim seconds per run (default 10)")
    ap.add_argument("--seed", type=int, default=1, help="seed of the hostile stream")
    ap.add_argument("--json", type=Path, help="write the report here too")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        clean = one_run(Path(tmp) / "clean", args.duration, 0, args.seed)
        t1 = time.perf_counter()
        fuzzed = one_run(Path(tmp) / "fuzzed", args.duration, args.datagrams, args.seed)
        t2 = time.perf_counter()
    same = trajectory_figures(clean["metrics"]) == trajectory_figures(fuzzed["metrics"])
    m = fuzzed["metrics"]
    drops = {who: {k: v for k, v in c.items() if v and k not in ("received", "accepted", "sent")}
             for who, c in m["datagram_counters"].items()}
    report = {
        "datagrams_sent": sum(fuzzed["sent"].values()), "from": fuzzed["sent"], "duration_s": args.duration,
        "bit_identical": same, "process_events": m["process_events"], "error": m["error"],
        "deadline_misses": {rid: r["agent"]["deadline_misses"] for rid, r in m["robots"].items() if r.get("agent")},
        "received": {who: c["received"] for who, c in m["datagram_counters"].items()},
        "accepted": {who: c["accepted"] for who, c in m["datagram_counters"].items()},
        "dropped": drops, "wall_s": {"clean": round(t1 - t0, 1), "fuzzed": round(t2 - t1, 1)},
    }
    text = json.dumps(report, indent=2)
    print(text)
    if args.json:
        args.json.write_text(text + "\n")
    ok = same and not m["process_events"] and m["error"] is None
    print(f"{report['datagrams_sent']} hostile datagrams: trajectories "
          f"{'bit-identical' if same else 'DIFFER'} to the clean run", file=sys.stderr)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
