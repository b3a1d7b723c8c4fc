"""The simulated mocap's NatNet stream read by a client nobody here wrote: OptiTrack's own NatNet
sample client (the natnetsdk package), in unicast mode, against a running scenario."""

import json
import math
import threading

import numpy as np
import pytest

from natnet_helpers import SdkClient, natnet_where, wait_for_server
from runtime_helpers import SCENARIOS, wait_for
from testbed.expectations.catalogue import metric_paths
from testbed.mocap.camera import CameraConfig, OverheadCamera
from testbed.natnet.server import NatNetServer
from testbed.natnet.stream import StreamConfig
from testbed.recording.readback import transforms
from testbed.scenario import load_scenario


def _camera_accuracy_m() -> float:
    """The default camera's size of one pixel on the plate (about 3.2 mm): its corner noise
    (0.3 px) and rounding (1 px) put the plate centre well within one pixel."""
    return OverheadCamera(CameraConfig()).metres_per_pixel


def test_natnet_sample_client_reads_model_defs_and_frames_matching_the_truth(launch):
    proc, out = launch(SCENARIOS / "natnet.yaml", "--duration", "2",
                       "--set", "mocap.trackable_dropout_prob=0.05")
    wait_for(lambda: (out / "endpoints.json").exists() or proc.poll() is not None, 60, "endpoints.json")
    where = natnet_where(out)
    assert where["version"] == "3.1" and where["multicast_group"] is None
    wait_for_server(where["host"], where["command_port"])
    with SdkClient(where["host"], where["command_port"]) as client:
        wait_for(lambda: client.client.connected(), 30, "the sample client's NAT_SERVERINFO")
        client.request_model_def()
        wait_for(lambda: client.model_defs, 30, "the model definitions")
        assert proc.wait(timeout=120) == 0, proc.stderr.read().decode()[-3000:]
        frames = list(client.frames)
    assert client.client.get_application_name() == "testbed"
    assert client.client.get_nat_net_version_server()[:2] == [3, 1]
    bodies = {b.id_num: b.sz_name.decode() for b in client.model_defs[0].rigid_body_list}
    assert bodies == {1: "r0", 2: "r1", 3: "r2"}
    assert len(frames) >= 100, f"only {len(frames)} frames"

    # Frame numbers count camera frames and timestamps follow the sim clock (100 Hz).
    numbers = [f[0] for f in frames]
    assert numbers == sorted(numbers) and len(set(numbers)) == len(numbers)
    for number, timestamp, _ in frames:
        assert math.isclose(timestamp, number / 100.0, abs_tol=1e-9)

    offset = json.loads((out / "endpoints.json").read_text())["mocap_to_arena"]
    assert offset["rotation_rad"] == 0.0 and not offset["flip_y"]
    ox, oy = offset["offset_m"]
    tol_m, compared, invalid = _camera_accuracy_m(), 0, 0
    truth = {rid: transforms(out / "recording.rrd", f"/world/robots/{rid}") for rid in bodies.values()}
    for number, timestamp, rbs in frames:
        assert [b[0] for b in rbs] == [1, 2, 3]
        for body_id, pos, rot, valid, error in rbs:
            if not valid:
                invalid += 1
                assert pos == (0.0, 0.0, 0.0) and rot == (0.0, 0.0, 0.0, 1.0)
                continue
            assert 0.0 < error < tol_m  # mean marker error: the camera's expected corner error
            t, xyz, quat = truth[bodies[body_id]]
            k = np.searchsorted(t, timestamp - 1e-9)
            if k == len(t) or abs(t[k] - timestamp) > 1e-9:
                continue  # the recording keeps every other tick
            # Y-up as Motive streams it: (x, height, -y) in the mocap frame, rotation about +Y.
            x, y = pos[0] + ox, -pos[2] + oy
            assert abs(pos[1] - 0.15) < 1e-6  # the fiducial plate's height
            assert rot[0] == 0.0 and rot[2] == 0.0
            yaw = 2 * math.atan2(rot[1], rot[3])
            yaw_true = 2 * math.atan2(quat[k, 2], quat[k, 3])
            assert math.hypot(x - xyz[k, 0], y - xyz[k, 1]) < tol_m, (number, body_id, (x, y), xyz[k])
            assert abs(math.remainder(yaw - yaw_true, 2 * math.pi)) < math.radians(1.0)
            compared += 1
    assert compared >= 100, compared
    assert invalid > 0, "the 5 % trackable dropout should mark some bodies invalid"
    counters = json.loads((out / "metrics.json").read_text())["datagram_counters"]["natnet"]
    assert counters["malformed"] == 0 and counters["accepted"] > 0
    # What the run reports of the server is what expectations may name.
    paths = metric_paths(load_scenario(out / "scenario.resolved.yaml"))
    assert {f"datagram_counters.natnet.{k}" for k in counters} <= paths


def test_a_client_that_connects_the_moment_endpoints_json_names_the_port_is_answered(launch):
    """The sample client sends NAT_CONNECT once, never again. Sent as soon as endpoints.json
    exists (the mocap process not yet started), it must still be answered, and before the first
    frame: the client then reads the stream from frame 0."""
    proc, out = launch(SCENARIOS / "natnet.yaml", "--duration", "2")
    wait_for(lambda: (out / "endpoints.json").exists() or proc.poll() is not None, 60, "endpoints.json")
    where = natnet_where(out)
    with SdkClient(where["host"], where["command_port"]) as client:
        wait_for(lambda: client.client.connected() or proc.poll() is not None, 60,
                 "the answer to the one NAT_CONNECT")
        assert client.client.connected(), "the run ended and the first NAT_CONNECT was never answered"
        assert proc.wait(timeout=120) == 0, proc.stderr.read().decode()[-3000:]
        frames = list(client.frames)
    assert frames and frames[0][0] == 0, frames[:1]


class ServedInThread:
    """A NatNetServer (the mocap process's) on its own thread: it answers requests and publishes
    the frames given to ``frame`` at about 100 Hz until closed."""

    def __init__(self, version):
        self.server = NatNetServer(StreamConfig(("r0", "r1"), 0.15, 0.0017), version=version)
        self.poses = np.array([[0.4, -1.2, 2.0], [np.nan] * 3])
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self):
        k = 0
        while not self._stop.wait(0.01):
            self.server.service()
            self.server.publish(self.server.stream.frame(k, k / 100, k / 100, self.poses))
            k += 1

    def close(self):
        self._stop.set()
        self._thread.join(timeout=30)
        self.server.close()


def _check_bodies(frames):
    """Every frame decoded as the server meant it: r0 at (0.4, -1.2) yaw 2.0 Y-up, r1 invalid."""
    assert len(frames) >= 10
    for _, _, rbs in frames:
        (id0, pos0, rot0, valid0, _), (id1, _, _, valid1, _) = rbs
        assert (id0, valid0, id1, valid1) == (1, True, 2, False)
        np.testing.assert_allclose(pos0, (0.4, 0.15, 1.2), rtol=1e-6)
        assert math.isclose(2 * math.atan2(rot0[1], rot0[3]), 2.0, rel_tol=1e-6)



@pytest.mark.parametrize("version", [(3, 0), (3, 1), (4, 0), (4, 1)])
def test_sample_client_decodes_every_version_the_server_streams(version):
    served = ServedInThread(version)
    try:
        with SdkClient(*served.server.command_address) as client:
            wait_for(lambda: len(client.frames) >= 20, 30, "20 frames")
            frames = list(client.frames)
            assert client.client.get_nat_net_version_server()[:2] == list(version)
    finally:
        served.close()
    _check_bodies(frames)


def test_sample_client_asks_for_another_version_and_gets_it():
    """natnetsdk may change the bitstream of a 4.x server in unicast: it sends 'Bitstream,3.1',
    then decodes every frame as 3.1 (a 4.1 frame read as 3.1 would not give these values)."""
    served = ServedInThread((4, 1))
    try:
        with SdkClient(*served.server.command_address) as client:
            wait_for(lambda: len(client.frames) >= 5, 30, "5 frames")
            assert client.client.can_change_bitstream_version()
            assert client.client.set_nat_net_version(3, 1) >= 0
            n = len(client.frames)
            wait_for(lambda: len(client.frames) >= n + 20, 30, "20 frames in 3.1")
            frames = list(client.frames)[n:]
            assert (client.client.get_major(), client.client.get_minor()) == (3, 1)
            assert [c.version for c in served.server.clients.values()] == [(3, 1)]
    finally:
        served.close()
    _check_bodies(frames)
