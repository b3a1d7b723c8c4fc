"""The simulated mocap's NatNet stream read by a client nobody here wrote: OptiTrack's own NatNet
sample client (the natnetsdk package), in unicast mode, against a running scenario."""

import json
import math

import numpy as np

from natnet_helpers import SdkClient, natnet_where, wait_for_server
from runtime_helpers import SCENARIOS, wait_for
from testbed.mocap.camera import CameraConfig, OverheadCamera
from testbed.recording.readback import transforms


def _camera_accuracy_m() -> float:
    """The default camera's size of one pixel on the plate (about 3.2 mm): its corner noise
    (0.3 px) and rounding (1 px) put the plate centre well within one pixel."""
    return OverheadCamera(CameraConfig()).metres_per_pixel


def test_natnet_sample_client_reads_model_defs_and_frames_matching_the_truth(launch):
    proc, out = launch(SCENARIOS / "natnet.yaml", "--duration", "3",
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
