"""Measure the NatNet stream's rate with several clients connected, in realtime mode.

Runs `scenarios/runtime/natnet.yaml` (three robots, the mocap at 100 Hz) as a `testbed run`
process in realtime mode, connects `--clients` NatNet clients (testbed.natnet.client, unicast,
one socket each, all read by this process) as soon as the server answers, and counts, per
client, the frames received and their rate over the wall time between its first and last
frame, and the frame numbers missing in that span (frames the stream sent but the client
lost; the mocap drops none by default). Prints JSON.

    python tools/bench_natnet.py                      # 4 clients, 20 s run
    python tools/bench_natnet.py --clients 8 --duration 30 --version 4.1
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from testbed.natnet.client import NatNetClient  # noqa: E402
from testbed.natnet.packets import parse_version  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--clients", type=int, default=4)
    ap.add_argument("--duration", type=float, default=20.0, help="sim (= wall, realtime) seconds of the run")
    ap.add_argument("--version", default="3.1", help="NatNet version the server streams")
    args = ap.parse_args()
    parse_version(args.version)  # refuse an unsupported version before starting a run
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        proc = subprocess.Popen(
            [sys.executable, "-m", "testbed.cli", "run", str(ROOT / "scenarios/runtime/natnet.yaml"), "--out", str(out),
             "--no-progress", "--duration", str(args.duration), "--set", "runtime.clock=realtime",
             "--set", f"mocap.natnet.version={args.version}"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        try:
            deadline = time.monotonic() + 120
            while not (out / "endpoints.json").exists():
                if time.monotonic() > deadline or proc.poll() is not None:
                    raise SystemExit(f"the run did not start: {proc.stderr.read().decode()[-2000:]}")
                time.sleep(0.05)
            where = json.loads((out / "endpoints.json").read_text())["natnet"]
            server = (where["host"], where["command_port"])
            clients = [NatNetClient(server) for _ in range(args.clients)]
            seen: list[list[tuple[float, int]]] = [[] for _ in clients]
            while proc.poll() is None:
                for c, got in zip(clients, seen):
                    now = time.monotonic()
                    got += [(now, f.frame) for f in c.poll(0.0)]
                time.sleep(0.001)
            counters = [c.counters for c in clients]
            for c in clients:
                c.close()
        finally:
            if proc.poll() is None:
                proc.kill()
            proc.wait()
        metrics = json.loads((out / "metrics.json").read_text())
    per_client = []
    for got, counts in zip(seen, counters):
        if len(got) < 2:
            per_client.append({"frames": len(got)})
            continue
        (t0, f0), (t1, f1) = got[0], got[-1]
        per_client.append({"frames": len(got), "frames_per_s": round((len(got) - 1) / (t1 - t0), 2),
                           "span_s": round(t1 - t0, 2), "missing_in_span": (f1 - f0 + 1) - len({f for _, f in got}),
                           "malformed": counts["malformed"]})
    rates = [c["frames_per_s"] for c in per_client if "frames_per_s" in c]
    print(json.dumps({"clients": args.clients, "natnet_version": args.version, "mocap_hz": 100.0,
                      "run_real_time_factor": metrics.get("real_time_factor"),
                      "min_frames_per_s": min(rates) if rates else None, "per_client": per_client}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
