"""docs/protocol.md section 8 (NatNet): each example decodes to the values the doc states and the
codec encodes it back, and each rule of the section has a test here (the server's and the
bridge's socket rules over real UDP on loopback)."""

from __future__ import annotations

import math
import random
import re
import select
import socket
import struct
import time
from pathlib import Path

import numpy as np
import pytest

from testbed.natnet import packets as nn
from testbed.natnet.axes import from_natnet, to_natnet
from testbed.natnet.bridge import BodyMap, Bridge, BridgeConfig
from testbed.natnet.client import NatNetClient
from testbed.natnet.server import NatNetServer
from testbed.natnet.stream import StreamConfig, mean_marker_error_m

DOC = Path(__file__).resolve().parents[2] / "docs" / "protocol.md"
_BLOCK = re.compile(r"^```hex natnet=(\w+)\n(.*?)^```", re.S | re.M)
STREAM = StreamConfig(("r0", "r1"), height_m=0.15, mean_error_m=0.0015)
# The doc's frame: r0 at (1.0 m, -0.5 m) of the mocap frame, yaw 90 deg; r1 untracked.
POSES = np.array([[1.0, -0.5, math.pi / 2], [np.nan, np.nan, np.nan]])


def examples() -> dict[str, bytes]:
    found = {}
    for name, body in _BLOCK.findall(DOC.read_text(encoding="utf-8")):
        assert name not in found, name
        found[name] = bytes.fromhex("".join(body.split()))
    return found


def test_doc_examples_are_all_there():
    assert set(examples()) == {"BITSTREAM_REQUEST", "SERVERINFO_31", "MODELDEF_31", "MODELDEF_41", "FRAME_31",
                               "FRAME_41"}


def test_doc_request_example():
    data = examples()["BITSTREAM_REQUEST"]
    assert data == nn.encode_request("Bitstream,4.1") and len(data) == 18
    message_id, payload = nn.unpack(data)
    assert message_id == nn.NAT_REQUEST and nn.decode_command(payload) == "Bitstream,4.1"


def test_doc_server_info_example():
    data = examples()["SERVERINFO_31"]
    assert len(data) == 283
    message_id, payload = nn.unpack(data)
    assert message_id == nn.NAT_SERVERINFO and len(payload) == 279
    info = nn.decode_server_info(payload)
    assert info == nn.ServerInfo("testbed", (1, 0, 0, 0), (3, 1), 1_000_000_000, 1511, None)
    assert nn.encode_server_info(info) == data


@pytest.mark.parametrize("name, version, size", [("MODELDEF_31", (3, 1), 39), ("MODELDEF_41", (4, 1), 43)])
def test_doc_model_def_examples(name, version, size):
    data = examples()[name]
    assert len(data) == size
    message_id, payload = nn.unpack(data)
    assert message_id == nn.NAT_MODELDEF
    assert nn.decode_model_def(payload, version) == [nn.RigidBodyDef(1, "r0")]
    assert nn.encode_model_def(STREAM.model_defs()[:1], version) == data


@pytest.mark.parametrize("name, version, size", [("FRAME_31", (3, 1), 158), ("FRAME_41", (4, 1), 202)])
def test_doc_frame_examples(name, version, size):
    data = examples()[name]
    assert len(data) == size
    assert STREAM.model_defs() == [nn.RigidBodyDef(1, "r0"), nn.RigidBodyDef(2, "r1")]
    assert nn.encode_frame(STREAM.frame(250, 2.5, 2.5, POSES), version) == data
    message_id, payload = nn.unpack(data)
    assert message_id == nn.NAT_FRAMEOFDATA
    f = nn.decode_frame(payload, version)
    assert f.frame == 250 and f.timestamp_s == 2.5 and f.stamps == (2_500_000_000,) * 3 and f.params == 0
    r0, r1 = f.bodies
    assert r0.id == 1 and r0.valid and r1.id == 2 and not r1.valid
    np.testing.assert_allclose(r0.position, (1.0, 0.15, 0.5), rtol=1e-6)  # Y-up: (x, h, -y)
    np.testing.assert_allclose(r0.quaternion, (0.0, math.sin(math.pi / 4), 0.0, math.cos(math.pi / 4)), rtol=1e-6)
    assert math.isclose(r0.mean_error_m, 0.0015, rel_tol=1e-6)
    assert r1.position == (0.0, 0.0, 0.0) and r1.quaternion == (0.0, 0.0, 0.0, 1.0) and r1.mean_error_m == 0.0


# ---------------------------------------------------------------------------- 8.2 header

def test_bytes_after_the_declared_payload_are_ignored_and_short_datagrams_refused():
    assert nn.unpack(struct.pack("<HH", nn.NAT_KEEPALIVE, 0) + b"\0") == (nn.NAT_KEEPALIVE, b"")
    for bad in (b"", b"\x0a\x00", struct.pack("<HH", nn.NAT_REQUEST, 5) + b"abc"):
        with pytest.raises(nn.NatNetError):
            nn.unpack(bad)


def test_versions_covered():
    assert nn.SUPPORTED_VERSIONS == ((3, 0), (3, 1), (4, 0), (4, 1))
    assert nn.parse_version("4.1") == (4, 1)
    for bad in ("2.9", "5.0", "x", ""):
        with pytest.raises(nn.NatNetError):
            nn.parse_version(bad)


@pytest.mark.parametrize("version", nn.SUPPORTED_VERSIONS)
def test_every_version_round_trips_and_differs_where_the_doc_says(version):
    f = STREAM.frame(7, 0.07, 0.08, np.array([[0.3, 0.2, -1.0], [1.0, -2.0, 3.0]]))
    data = nn.encode_frame(f, version)
    back = nn.decode_frame(nn.unpack(data)[1], version)
    assert back.frame == 7 and back.stamps == (70_000_000, 70_000_000, 80_000_000)
    assert [b.id for b in back.bodies] == [1, 2] and all(b.valid for b in back.bodies)
    # 4.0 adds the precision timestamp (8 bytes); 4.1 the asset count and a size after each of the 8 counts.
    base = len(nn.encode_frame(f, (3, 0)))
    assert len(data) - base == {(3, 0): 0, (3, 1): 0, (4, 0): 8, (4, 1): 8 + 4 + 4 * 8}[version]


def test_frame_decoder_walks_motive_sections_it_does_not_stream():
    """A 3.1 frame as Motive sends it with a marker set, an unlabeled marker, a skeleton, a labeled
    marker, a force plate and a device: the rigid body after the marker sections still decodes."""
    body = struct.pack("<i3f4ffh", 5, 1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0, 0.001, 1)
    parts = [struct.pack("<i", 9),
             struct.pack("<i", 1), b"all\0", struct.pack("<i3f", 1, 0.1, 0.2, 0.3),
             struct.pack("<i3f", 1, 0.4, 0.5, 0.6),
             struct.pack("<i", 1), body,
             struct.pack("<iii", 1, 3, 1), body,
             struct.pack("<i", 1), struct.pack("<i3ffhf", 7, 0.0, 0.0, 0.0, 0.01, 0, 0.0),
             struct.pack("<iiiif", 1, 2, 1, 1, 9.8),
             struct.pack("<iiiif", 1, 4, 1, 1, 0.5),
             struct.pack("<iidQQQhi", 0, 0, 0.09, 1, 2, 3, 0, 0)]
    f = nn.decode_frame(b"".join(parts), (3, 1))
    assert f.frame == 9 and [b.id for b in f.bodies] == [5] and f.bodies[0].position == (1.0, 2.0, 3.0)


def test_malformed_frames_raise_natnet_errors_only():
    rng = random.Random(0)
    good = nn.unpack(nn.encode_frame(STREAM.frame(3, 0.03, 0.03, POSES), (4, 1)))[1]
    for cut in range(len(good) - 4):  # every truncation before the (optional) end-of-data tag
        with pytest.raises(nn.NatNetError):
            nn.decode_frame(good[:cut], (4, 1))
    wrong_size = bytearray(good)
    wrong_size[24:28] = struct.pack("<i", 77)  # the rigid body section's size
    with pytest.raises(nn.NatNetError, match="size"):
        nn.decode_frame(bytes(wrong_size), (4, 1))
    for _ in range(500):
        junk = bytes(rng.randrange(256) for _ in range(rng.randrange(0, 300)))
        try:
            nn.decode_frame(junk, rng.choice(nn.SUPPORTED_VERSIONS))
        except nn.NatNetError:
            pass


def test_absurd_counts_long_names_and_bad_timestamps_are_refused():
    head = struct.pack("<iii", 1, 0, 0)  # frame 1, no marker sets, no legacy markers (3.1)
    for count in (-1, 100_001):
        with pytest.raises(nn.NatNetError, match="count"):
            nn.decode_frame(head + struct.pack("<i", count), (3, 1))
    with pytest.raises(nn.NatNetError, match="NUL"):
        nn.decode_frame(struct.pack("<ii", 1, 1) + b"x" * 300, (3, 1))
    nan_time = nn.unpack(nn.encode_frame(nn.Frame(1, (), math.nan), (3, 1)))[1]
    with pytest.raises(nn.NatNetError, match="timestamp"):
        nn.decode_frame(nan_time, (3, 1))


# ---------------------------------------------------------------------------- 8.6 axes

@pytest.mark.parametrize("up_axis", ["y", "z"])
@pytest.mark.parametrize("units", ["m", "mm"])
def test_axes_round_trip_and_match_the_doc(up_axis, units):
    pos, quat = to_natnet(1.0, -0.5, math.pi / 2, 0.15, up_axis, units)
    s = 1000.0 if units == "mm" else 1.0
    assert pos == ((s * 1.0, s * 0.15, s * 0.5) if up_axis == "y" else (s * 1.0, -s * 0.5, s * 0.15))
    for yaw in np.linspace(-3.1, 3.1, 13):
        pos, quat = to_natnet(0.3, 0.7, yaw, 0.15, up_axis, units)
        x, y, back = from_natnet(pos, quat, up_axis, units)
        assert math.isclose(x, 0.3) and math.isclose(y, 0.7) and abs(math.remainder(back - yaw, 2 * math.pi)) < 1e-12


def test_mean_marker_error_is_the_camera_models():
    from testbed.mocap.camera import OverheadCamera
    mpp = OverheadCamera().metres_per_pixel
    err = mean_marker_error_m(0.3, 1.0, mpp)
    assert math.isclose(err, math.sqrt(0.09 + 1 / 12) * mpp * math.sqrt(math.pi / 2))
    assert 0.0015 < err < 0.0018  # "about 1.7 mm with the default camera"


# ---------------------------------------------------------------------------- 8.1 / 8.7 server

class Raw:
    """A bare UDP client of the server (bound on loopback)."""

    def __init__(self):
        self.s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.s.bind(("127.0.0.1", 0))
        self.s.setblocking(False)

    def send(self, data, addr):
        self.s.sendto(data, addr)

    def recv(self, server: NatNetServer, timeout_s: float = 30.0, want: int | None = None):
        """Service the server until a datagram (of message id ``want``) comes back."""
        deadline = time.monotonic() + timeout_s
        while (left := deadline - time.monotonic()) > 0:
            server.service()
            # Wake when a request reaches the server or an answer reaches this client.
            select.select([self.s, server], [], [], left)
            try:
                data, addr = self.s.recvfrom(65535)
            except BlockingIOError:
                continue
            if want is None or nn.unpack(data)[0] == want:
                return data, addr
        return None

    def close(self):
        self.s.close()


@pytest.fixture
def server():
    with NatNetServer(STREAM, max_clients=2) as s:
        yield s


@pytest.fixture
def raw():
    clients = []

    def make():
        clients.append(Raw())
        return clients[-1]
    yield make
    for c in clients:
        c.close()


def test_unicast_frames_go_to_the_connect_address_from_the_data_port(server, raw):
    c = raw()
    c.send(nn.encode_connect(), server.command_address)
    data, addr = c.recv(server, want=nn.NAT_SERVERINFO)
    assert addr == server.command_address
    info = nn.decode_server_info(nn.unpack(data)[1])
    assert info.natnet_version == (3, 1) and info.data_port == server.data_address[1] and info.multicast_group is None
    server.publish(STREAM.frame(1, 0.01, 0.01, POSES))
    data, addr = c.recv(server, want=nn.NAT_FRAMEOFDATA)
    assert addr == server.data_address and nn.decode_frame(nn.unpack(data)[1], (3, 1)).frame == 1


def test_model_def_and_latest_frame_on_request(server, raw):
    c = raw()
    c.send(nn.pack(nn.NAT_REQUEST_MODELDEF) + b"\0", server.command_address)
    data, _ = c.recv(server, want=nn.NAT_MODELDEF)
    assert nn.decode_model_def(nn.unpack(data)[1], (3, 1)) == STREAM.model_defs()
    server.publish(STREAM.frame(4, 0.04, 0.04, POSES))
    c.send(nn.pack(nn.NAT_REQUEST_FRAMEOFDATA), server.command_address)
    data, _ = c.recv(server, want=nn.NAT_FRAMEOFDATA)
    assert nn.decode_frame(nn.unpack(data)[1], (3, 1)).frame == 4


def test_bitstream_request_switches_only_that_client(server, raw):
    a, b = raw(), raw()
    for c in (a, b):
        c.send(nn.encode_connect(), server.command_address)
        assert c.recv(server, want=nn.NAT_SERVERINFO)
    a.send(nn.encode_request("Bitstream,4.1"), server.command_address)
    assert nn.decode_response(nn.unpack(a.recv(server, want=nn.NAT_RESPONSE)[0])[1]) == 0
    a.send(nn.encode_request("Bitstream"), server.command_address)
    assert nn.decode_response(nn.unpack(a.recv(server, want=nn.NAT_RESPONSE)[0])[1]) == "Bitstream,4.1"
    a.send(nn.encode_request("Bitstream,2.9"), server.command_address)
    assert nn.decode_response(nn.unpack(a.recv(server, want=nn.NAT_RESPONSE)[0])[1]) == -1
    a.send(nn.encode_request("TimelinePlay"), server.command_address)
    assert nn.decode_response(nn.unpack(a.recv(server, want=nn.NAT_RESPONSE)[0])[1]) == -1
    frame = STREAM.frame(2, 0.02, 0.02, POSES)
    server.publish(frame)
    assert a.recv(server, want=nn.NAT_FRAMEOFDATA)[0] == nn.encode_frame(frame, (4, 1))
    assert b.recv(server, want=nn.NAT_FRAMEOFDATA)[0] == nn.encode_frame(frame, (3, 1))


def test_clients_beyond_the_limit_are_refused_and_disconnect_ends_a_client(server, raw):
    a, b, c = raw(), raw(), raw()
    for x in (a, b):
        x.send(nn.encode_connect(), server.command_address)
        assert x.recv(server, want=nn.NAT_SERVERINFO)
    c.send(nn.encode_connect(), server.command_address)
    assert c.recv(server, timeout_s=0.5) is None and server.counters["refused"] == 1
    a.send(nn.pack(nn.NAT_DISCONNECT), server.command_address)
    deadline = time.monotonic() + 30
    while len(server.clients) != 1 and time.monotonic() < deadline:
        server.service()
    assert len(server.clients) == 1


def test_silent_clients_get_no_more_frames():
    now = [100.0]  # the server's clock, moved by hand: no waiting for a timeout to pass
    with NatNetServer(STREAM, client_timeout_s=0.2, clock=lambda: now[0]) as server:
        c = Raw()
        try:
            c.send(nn.encode_connect(), server.command_address)
            assert c.recv(server, want=nn.NAT_SERVERINFO)
            now[0] += 0.15
            server.publish(STREAM.frame(1, 0.01, 0.01, POSES))
            assert len(server.clients) == 1, "heard 0.15 s ago: not yet silent"
            assert c.recv(server, want=nn.NAT_FRAMEOFDATA)
            now[0] += 0.1  # 0.25 s since it was last heard
            server.publish(STREAM.frame(2, 0.02, 0.02, POSES))
            assert server.clients == {} and c.recv(server, timeout_s=0.3) is None
        finally:
            c.close()


def test_garbage_on_the_command_port_is_counted_and_never_answered(server, raw):
    c = raw()
    rng = random.Random(1)
    junk = [b"", b"\x01", b"\x00\x00\x10\x00", struct.pack("<HH", nn.NAT_REQUEST, 3) + b"\xff\xfe\0"]
    junk += [bytes(rng.randrange(256) for _ in range(rng.randrange(1, 4))) for _ in range(50)]
    for j in junk:
        c.send(j, server.command_address)
    c.send(struct.pack("<HH", 77, 0), server.command_address)  # a consistent header, unknown id
    data, _ = c.recv(server, want=nn.NAT_UNRECOGNIZED_REQUEST)
    assert c.recv(server, timeout_s=0.3) is None  # nothing else came back
    assert server.counters["malformed"] == len(junk) and server.counters["unknown_request"] == 1


def test_multicast_frames_go_to_the_group_on_the_data_port():
    """A client that reads only the group (the server has no unicast client) gets the frames."""
    group = "239.255.42.99"
    with NatNetServer(STREAM, multicast_group=group) as server, \
            NatNetClient(server.command_address, multicast_group=group, retry_s=0.05) as client:
        deadline = time.monotonic() + 30
        while client.info is None and time.monotonic() < deadline:
            server.service()
            client.poll(0.01)
        assert client.info.multicast_group == group and client.info.data_port == server.data_address[1]
        server.clients.clear()  # only the group is left
        got, k = [], 0
        while not got and time.monotonic() < deadline:
            server.publish(STREAM.frame(k, k / 100, k / 100, POSES))
            if server.counters["send_errors"]:
                pytest.skip("this machine routes no multicast on loopback")
            got += client.poll(0.05)
            k += 1
        assert got and got[0].bodies[0].valid


# ---------------------------------------------------------------------------- 8.8 bridge

def test_bridge_maps_bodies_by_name_or_id_and_marks_untracked_nan():
    b = Bridge(BridgeConfig((BodyMap(0, name="r1"), BodyMap(1, id=1))))
    assert b.needs_model
    assert b.set_model([nn.RigidBodyDef(1, "r0"), nn.RigidBodyDef(2, "r1")]) == []
    frame = STREAM.frame(12, 0.12, 0.12, np.array([[1.0, -0.5, 0.5], [np.nan] * 3]))
    packets = b.packets(frame)
    vals = np.frombuffer(packets[1], dtype="<f4")
    assert np.isnan(vals[:3]).all()  # robot 0 is body "r1": untracked
    np.testing.assert_allclose(vals[3:6], [1.0, -0.5, math.degrees(0.5)], rtol=1e-6)  # robot 1 is id 1
    assert vals[6:].tolist() == [12.0, 1.0]
    assert b.packets(nn.Frame(2**24 + 1, (), 0.0)) is None and b.refused_frames == 1


def test_bridge_config_needs_one_of_name_or_id_and_indices_0_to_n():
    with pytest.raises(ValueError, match="exactly one"):
        BodyMap(0)
    with pytest.raises(ValueError, match="0 ... N - 1"):
        BridgeConfig((BodyMap(1, name="a"),))


def test_bridge_client_drops_foreign_and_garbage_frames_and_keeps_good_ones():
    """The test is the server here: it answers the client's connect and model request by hand,
    then sends garbage, a frame from another host address and good frames."""
    srv = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    srv.bind(("127.0.0.1", 0))
    srv.settimeout(30)
    stranger = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    stranger.bind(("127.0.0.2", 0))
    try:
        with NatNetClient(srv.getsockname(), retry_s=0.05) as client:
            frames, addr = [], None
            deadline = time.monotonic() + 30
            while client.model is None and time.monotonic() < deadline:
                client.poll(0.01)
                try:
                    srv.settimeout(0.01)
                    data, addr = srv.recvfrom(65535)
                except socket.timeout:
                    continue
                kind = nn.unpack(data)[0]
                if kind == nn.NAT_CONNECT:
                    srv.sendto(nn.encode_server_info(nn.ServerInfo("Motive", (3, 1, 0, 0), (3, 1), 10**7, 1511, None)), addr)
                elif kind == nn.NAT_REQUEST_MODELDEF:
                    srv.sendto(nn.encode_model_def(STREAM.model_defs(), (3, 1)), addr)
            assert client.model == STREAM.model_defs() and client.version == (3, 1)
            good = nn.encode_frame(STREAM.frame(5, 0.05, 0.05, POSES), (3, 1))
            garbage = [good[:40], good[:4] + b"\xff" * 20, b"\x07", struct.pack("<HH", 7, 8) + b"\xff" * 8]
            for g in garbage:
                srv.sendto(g, addr)
            stranger.sendto(good, addr)
            srv.sendto(good, addr)
            deadline = time.monotonic() + 30
            while not frames and time.monotonic() < deadline:
                frames += client.poll(0.05)
            assert [f.frame for f in frames] == [5]
            assert client.counters["malformed"] == len(garbage) and client.counters["foreign"] == 1
            # A frame saying the tracked models changed: the client asks for them again.
            changed = nn.Frame(6, (), 0.06, params=nn.MODELS_CHANGED)
            srv.sendto(nn.encode_frame(changed, (3, 1)), addr)
            srv.settimeout(0.05)
            asked = False
            while not asked and time.monotonic() < deadline:
                client.poll(0.01)
                try:
                    asked = nn.unpack(srv.recvfrom(65535)[0])[0] == nn.NAT_REQUEST_MODELDEF
                except socket.timeout:
                    continue
            assert asked and client.model is None
    finally:
        srv.close()
        stranger.close()
