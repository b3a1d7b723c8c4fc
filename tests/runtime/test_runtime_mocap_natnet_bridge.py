"""End to end: the simulated mocap's NatNet stream -> `testbed mocap-bridge` (its own OS process)
-> thesis packets, equal to the packets the mocap process sends directly, dropouts and a stall
included. Garbage on the NatNet command port meanwhile is counted and dropped."""

import json
import random
import signal
import socket
import struct
import subprocess
import sys
import threading

import numpy as np

from natnet_helpers import natnet_where
from runtime_helpers import ROOT, SCENARIOS, free_port, wait_for


class Listener:
    """A UDP socket on loopback that keeps every datagram (a reader thread, so the kernel buffer
    never overflows during a run)."""

    def __init__(self):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.2)
        self.port = self.sock.getsockname()[1]
        self.got, self.senders, self._stop = [], set(), False
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self):
        while not self._stop:
            try:
                data, addr = self.sock.recvfrom(65535)
                self.got.append(data)
                self.senders.add(addr)
            except socket.timeout:
                continue

    def close(self):
        self._stop = True
        self._thread.join(timeout=10)
        self.sock.close()


def by_frame_and_receiver(datagrams):
    """{(frame, receiver id): float32 array} of thesis packets (SPEC section 4)."""
    out = {}
    for d in datagrams:
        vals = np.frombuffer(d, dtype="<f4")
        out[(int(vals[-2]), int(vals[-1]))] = vals
    return out


def test_bridge_republishes_the_natnet_stream_as_the_thesis_packets(launch, tmp_path):
    direct, bridged = Listener(), Listener()
    bridge = None
    # Fixed (free) NatNet ports, so the bridge can be up and retrying before the run starts:
    # it then has the model before the first frame, and the stall is inside what it forwards.
    server, send_from = ("127.0.0.1", free_port()), ("127.0.0.1", free_port())
    bridge_log = tmp_path / "bridge.log"
    try:
        bridge = subprocess.Popen(
            [sys.executable, "-m", "testbed.cli", "mocap-bridge", "--scenario", str(SCENARIOS / "natnet.yaml"),
             "--server", f"{server[0]}:{server[1]}", "--to", f"127.0.0.1:{bridged.port}",
             "--send-from", f"{send_from[0]}:{send_from[1]}",
             "--stats", str(tmp_path / "bridge.json")], cwd=ROOT, stdout=subprocess.PIPE, stderr=bridge_log.open("wb"))
        wait_for(lambda: "connecting to" in bridge_log.read_text() or bridge.poll() is not None, 60, "the bridge")
        proc, out = launch(SCENARIOS / "natnet.yaml", "--duration", "3",
                           "--set", f"mocap.natnet.command_port={server[1]}",
                           "--set", f"mocap.extra_destinations=['127.0.0.1:{direct.port}']",
                           "--set", "mocap.trackable_dropout_prob=0.1", "--set", "mocap.frame_dropout_prob=0.05",
                           "--set", "mocap.stalls=[{start_s: 1.5, end_s: 1.8}]")
        wait_for(lambda: (out / "endpoints.json").exists() or proc.poll() is not None, 60, "endpoints.json")
        assert natnet_where(out)["command_port"] == server[1]
        # The bridge has the server's model: the server is up (and its robots known).
        wait_for(lambda: "bodies -> robot indices" in bridge_log.read_text() or bridge.poll() is not None, 60,
                 "the bridge to read the model definitions")
        # Hostile requests on the command port while the run goes on: all counted, none answered.
        rng = random.Random(3)
        garbage = [b"", b"\x00", b"\x07\x00\xff\xff", struct.pack("<HH", 2, 60000) + b"x"]
        garbage += [bytes(rng.randrange(256) for _ in range(rng.randrange(1, 3))) for _ in range(20)]
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            for g in garbage:
                s.sendto(g, server)
        assert proc.wait(timeout=120) == 0, proc.stderr.read().decode()[-3000:]
        wait_for(lambda: by_frame_and_receiver(bridged.got), 30, "a packet from the bridge")
        bridge.send_signal(signal.SIGTERM)
        assert bridge.wait(timeout=60) == 0, bridge_log.read_text()[-3000:]
        assert "testbed NatNet 3.1, bodies -> robot indices {'r0': 0, 'r1': 1, 'r2': 2}" in bridge_log.read_text()
    finally:
        direct.close()
        bridged.close()
        if bridge is not None and bridge.poll() is None:
            bridge.kill()
            bridge.wait()

    sent, got = by_frame_and_receiver(direct.got), by_frame_and_receiver(bridged.got)
    assert bridged.senders == {send_from}
    stats = json.loads((tmp_path / "bridge.json").read_text())
    assert stats["client"]["malformed"] == 0 and stats["natnet_version"] == "3.1"
    # The bridge never invents a frame: the frames the mocap dropped or stalled are missing from both.
    assert set(got) <= set(sent)
    first, last = min(f for f, _ in got), max(f for f, _ in got)
    window = {k for k in sent if first <= k[0] <= last}
    assert set(got) == window, f"{len(window - set(got))} packets of the direct stream not bridged"
    frames = sorted({f for f, _ in window})
    assert last - first + 1 > len(frames) + 25, "the 0.3 s stall and the frame dropouts leave gaps"
    assert len(frames) >= 100
    untracked = 0
    for key in sorted(window):
        a, b = sent[key], got[key]
        assert len(a) == len(b) == 3 * 3 + 2
        assert np.array_equal(np.isnan(a), np.isnan(b)), key
        untracked += int(np.isnan(a).sum()) // 3
        ok = ~np.isnan(a)
        xy = np.zeros(len(a), bool)
        xy[[0, 1, 3, 4, 6, 7]] = True
        # x, y travel as float32 both ways; yaw comes back through the quaternion (float32 ulps).
        assert np.array_equal(a[ok & xy], b[ok & xy]), key
        yaw_a, yaw_b = a[2:9:3], b[2:9:3]
        tracked = ~np.isnan(yaw_a)
        diff = np.abs((yaw_a[tracked] - yaw_b[tracked] + 180.0) % 360.0 - 180.0)
        assert np.all(diff < 1e-4), (key, yaw_a, yaw_b)
        assert a[-2:].tolist() == b[-2:].tolist()
    assert untracked > 0, "a 10 % trackable dropout leaves robots untracked (NaN) in some frames"

    counters = json.loads((out / "metrics.json").read_text())["datagram_counters"]["natnet"]
    assert counters["malformed"] == len(garbage)
    assert stats["frames_forwarded"] == len(frames)
