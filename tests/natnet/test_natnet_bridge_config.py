"""`testbed mocap-bridge`'s configuration: the YAML file, a scenario's robots, and bad input."""

import math
import socket
import struct
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from testbed.natnet import packets as nn
from testbed.natnet.bridge_config import BridgeConfigError, from_scenario, load_bridge_file
from testbed.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]

LAB = """
server: 192.168.1.10:1510
local_host: 127.0.0.1
up_axis: z
units: mm
transform: {offset_m: [2.5, 2.5], rotation_rad: 0.5, flip_y: true}
robots:
  - {name: robot1, destination: "127.0.0.1:5005"}
  - {id: 7}
to: ["127.0.0.1:6000"]
"""


def test_a_lab_file_gives_bodies_destinations_axes_and_transform(tmp_path):
    f = tmp_path / "lab.yaml"
    f.write_text(LAB)
    cfg = load_bridge_file(f)
    bc = cfg.bridge_config()
    assert [(b.index, b.name, b.id) for b in bc.bodies] == [(0, "robot1", None), (1, None, 7)]
    assert (bc.up_axis, bc.units) == ("z", "mm")
    assert bc.transform.offset_m == (2.5, 2.5) and bc.transform.flip_y and math.isclose(bc.transform.rotation_rad, 0.5)
    assert cfg.destinations() == {0: [("127.0.0.1", 5005), ("127.0.0.1", 6000)], 1: [("127.0.0.1", 6000)]}


@pytest.mark.parametrize("bad, where", [
    ("robots: []", "robots"),
    ("robots: [{name: a, id: 1}]", "robots.0"),
    ("robots: [{name: a}]\nserver: nowhere", "server"),
    ("robots: [{name: a}]\nup_axis: x", "up_axis"),
    ("robots: [{name: a}]\nextra: 1", "extra"),
    ("robots: [{name: a, destination: 'host'}]", "robots.0.destination"),
])
def test_a_bad_file_names_the_field(tmp_path, bad, where):
    f = tmp_path / "bad.yaml"
    f.write_text(bad)
    with pytest.raises(BridgeConfigError, match=rf"{where}"):
        load_bridge_file(f)


def test_a_scenario_gives_names_in_robot_order_and_its_stream_settings():
    scn = load_scenario(ROOT / "scenarios/runtime/natnet.yaml", ["mocap.natnet.command_port=1510",
                                                                  "robots.r1.agent.port=5005", "mocap.natnet.units=mm"])
    cfg = from_scenario(scn)
    assert [r.name for r in cfg.robots] == ["r0", "r1", "r2"] and cfg.server == "127.0.0.1:1510"
    assert cfg.units == "mm" and cfg.up_axis == "y"
    assert cfg.destinations() == {0: [], 1: [("127.0.0.1", 5005)], 2: []}


def test_the_command_refuses_a_bad_file_with_exit_2(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text("robots: [{name: a}]\nunits: furlong\n")
    p = subprocess.run([sys.executable, "-m", "testbed.cli", "mocap-bridge", "--config", str(f)], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "units" in p.stderr


def test_the_bridge_refuses_a_stream_version_it_does_not_read(tmp_path):
    """A server answering NatNet 2.9 (old Motive): the bridge says so and exits 3, not silently
    dropping every frame as malformed."""
    srv = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    srv.bind(("127.0.0.1", 0))
    srv.settimeout(0.2)
    done = threading.Event()

    def answer():
        while not done.is_set():
            try:
                data, addr = srv.recvfrom(65535)
            except socket.timeout:
                continue
            if struct.unpack_from("<H", data)[0] == nn.NAT_CONNECT:
                srv.sendto(nn.encode_server_info(nn.ServerInfo("Motive", (1, 10, 0, 0), (2, 9), 10**7, 1511, None)), addr)

    t = threading.Thread(target=answer, daemon=True)
    t.start()
    f = tmp_path / "lab.yaml"
    f.write_text(f"server: 127.0.0.1:{srv.getsockname()[1]}\nrobots: [{{name: a}}]\n")
    try:
        p = subprocess.run([sys.executable, "-m", "testbed.cli", "mocap-bridge", "--config", str(f), "--duration", "60"],
                           cwd=ROOT, capture_output=True, text=True, timeout=120)
    finally:
        done.set()
        t.join(timeout=10)
        srv.close()
    assert p.returncode == 3 and "streams NatNet 2.9" in p.stderr


def test_a_natnet_stream_beyond_loopback_is_warned_about():
    from testbed.scenario.checks import advisories
    scn = load_scenario(ROOT / "scenarios/runtime/natnet.yaml")
    assert not [a for a in advisories(scn) if "natnet" in a]
    scn = load_scenario(ROOT / "scenarios/runtime/natnet.yaml", ["mocap.natnet.host=0.0.0.0"])
    assert any("mocap.natnet.host is 0.0.0.0" in a for a in advisories(scn))
