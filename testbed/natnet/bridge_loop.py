"""`testbed mocap-bridge`'s loop: a NatNet client in, thesis packets out, one per robot per
frame, at the stream's rate (every frame is forwarded as it arrives). Runs until SIGINT or
SIGTERM, or for ``duration_s``; returns (and can write) its counters.

Frames that arrive before the model definitions named every configured body are not forwarded
(counted as ``before_model``): a robot would be NaN in them only because its name was not known.
"""

from __future__ import annotations

import json
import signal
import socket
import sys
import time
from pathlib import Path

from .bridge import Bridge
from .bridge_config import BridgeFile, split_address
from .client import NatNetClient
from .packets import SUPPORTED_VERSIONS, parse_version


class UnsupportedStream(RuntimeError):
    """The server streams a NatNet version this bridge does not read (e.g. Motive 1.x's 2.x)."""


def run_bridge(cfg: BridgeFile, duration_s: float | None = None, stats_path: Path | None = None) -> dict:
    bridge = Bridge(cfg.bridge_config())
    destinations = cfg.destinations()
    stopping = []

    def stop(*_):
        stopping.append(True)

    old = {s: signal.signal(s, stop) for s in (signal.SIGINT, signal.SIGTERM)}
    counts = {"frames_in": 0, "frames_forwarded": 0, "before_model": 0, "packets_sent": 0, "send_errors": 0}
    missing_reported = False
    applied = None  # the model definitions the bridge maps bodies by (asked again when Motive's change)
    out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    out.bind(split_address(cfg.send_from) if cfg.send_from else (cfg.local_host, 0))
    t0 = time.monotonic()
    first = last = None
    try:
        # Retries every 0.2 s: a server that comes up (a run starting) is found within that.
        with NatNetClient(split_address(cfg.server), local_host=cfg.local_host,
                          version=parse_version(cfg.version) if cfg.version else None,
                          multicast_group=cfg.multicast_group, retry_s=0.2) as client:
            print(f"mocap-bridge: connecting to {cfg.server}", file=sys.stderr, flush=True)
            while not stopping and (duration_s is None or time.monotonic() - t0 < duration_s):
                frames = client.poll(0.1)
                if client.version is not None and client.version not in SUPPORTED_VERSIONS:
                    raise UnsupportedStream(
                        f"mocap-bridge: {cfg.server} streams NatNet {client.version[0]}.{client.version[1]}; this bridge "
                        f"reads {', '.join(f'{a}.{b}' for a, b in SUPPORTED_VERSIONS)} (set `version:` to ask for one)")
                if client.model is not None and client.model is not applied:
                    applied = client.model
                    missing = bridge.set_model(client.model)
                    if not missing:
                        names = {d.name: bridge.resolved[d.id] for d in client.model if d.id in bridge.resolved}
                        print(f"mocap-bridge: {client.info.app_name} NatNet {client.version[0]}.{client.version[1]}, "
                              f"bodies -> robot indices {names}", file=sys.stderr, flush=True)
                    elif not missing_reported:
                        print(f"mocap-bridge: no rigid body named {missing} in the server's model definitions",
                              file=sys.stderr, flush=True)
                        missing_reported = True
                for frame in frames:
                    counts["frames_in"] += 1
                    if bridge.needs_model:
                        counts["before_model"] += 1
                        continue
                    packets = bridge.packets(frame)
                    if packets is None:
                        continue
                    counts["frames_forwarded"] += 1
                    first = first if first is not None else frame.frame
                    last = frame.frame
                    for i, data in packets.items():
                        for addr in destinations[i]:
                            try:
                                out.sendto(data, addr)
                                counts["packets_sent"] += 1
                            except OSError:
                                counts["send_errors"] += 1
            wall = time.monotonic() - t0
            result = {**counts, "refused_frames": bridge.refused_frames, "first_frame": first, "last_frame": last,
                      "wall_s": round(wall, 3), "natnet_version": ".".join(map(str, client.version or ())),
                      "client": client.counters}
    finally:
        out.close()
        for s, h in old.items():
            signal.signal(s, h)
    if stats_path is not None:
        Path(stats_path).write_text(json.dumps(result, indent=2) + "\n")
    return result
