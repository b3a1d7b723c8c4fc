"""NatNet clients for the tests: OptiTrack's own sample client (natnetsdk), wrapped so that a test
always shuts it down, and a bare-socket probe that waits for a run's NatNet server."""

import json
import socket
import struct
import threading
import time

from natnetsdk.NatNetClient import NatNetClient

NAT_CONNECT, NAT_SERVERINFO, NAT_DISCONNECT, NAT_KEEPALIVE = 0, 1, 9, 10


def natnet_where(run_dir) -> dict:
    """endpoints.json's "natnet" entry: host, command_port, data_port, multicast_group, version."""
    return json.loads((run_dir / "endpoints.json").read_text())["natnet"]


def wait_for_server(host: str, command_port: int, timeout_s: float = 60.0) -> bytes:
    """Send NAT_CONNECT until a NAT_SERVERINFO comes back (the mocap process answers once it
    runs, a while after endpoints.json is written); returns its payload. Says NAT_DISCONNECT after, so
    the probe is not left among the server's clients."""
    deadline = time.monotonic() + timeout_s
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        s.settimeout(0.2)
        while time.monotonic() < deadline:
            s.sendto(struct.pack("<HH", NAT_CONNECT, 0), (host, command_port))
            try:
                data, _ = s.recvfrom(65535)
            except (socket.timeout, ConnectionRefusedError):
                continue
            if struct.unpack_from("<H", data)[0] == NAT_SERVERINFO:
                s.sendto(struct.pack("<HH", NAT_DISCONNECT, 0), (host, command_port))
                return data[4:]
    raise AssertionError(f"no NatNet server answered at {host}:{command_port} within {timeout_s} s")


class SdkClient:
    """natnetsdk's NatNetClient in unicast mode against (host, command_port), collecting every
    frame as (frame number, timestamp, [(id, position, quaternion, valid)]) and the model
    definitions it decodes. Use it in a with-block: its threads block in recvfrom and closing
    their sockets does not wake them, so on exit it sends each socket a datagram first."""

    def __init__(self, host: str, command_port: int):
        c = NatNetClient()
        c.set_server_address(host)
        c.set_client_address("127.0.0.1")
        c.set_use_multicast(False)
        c.command_port = command_port
        # Unicast: with the default group the client would also join 239.255.42.99 on loopback.
        c.multicast_address = "255.255.255.255"
        c.set_print_level(0)
        self.client, self.frames, self.model_defs = c, [], []
        self._bodies, self._lock = [], threading.Lock()
        c.rigid_body_listener = lambda i, pos, rot: None
        c.new_frame_listener = self._on_frame
        unpack_rb = c._NatNetClient__unpack_rigid_body
        unpack_dd = c._NatNetClient__unpack_data_descriptions

        def rigid_body(*args):  # the listener does not get the valid flag: read it from the body
            offset, rb = unpack_rb(*args)
            self._bodies.append((rb.id_num, tuple(rb.pos), tuple(rb.rot), rb.tracking_valid, rb.error))
            return offset, rb

        def descriptions(*args):
            out = unpack_dd(*args)
            self.model_defs.append(out[1])
            return out

        c._NatNetClient__unpack_rigid_body = rigid_body
        c._NatNetClient__unpack_data_descriptions = descriptions

    def _on_frame(self, d: dict) -> None:
        with self._lock:
            self.frames.append((d["frame_number"], d["timestamp"], self._bodies))
        self._bodies = []

    def request_model_def(self) -> None:
        c = self.client
        c.send_request(c.command_socket, c.NAT_REQUEST_MODELDEF, "", (c.server_ip_address, c.command_port))

    def __enter__(self) -> "SdkClient":
        assert self.client.run(), "natnetsdk client did not start"
        return self

    def __exit__(self, *exc) -> None:
        c = self.client
        c.stop_threads = True
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as w:
            for s in (c.data_socket, c.command_socket):
                w.sendto(struct.pack("<HH", NAT_KEEPALIVE, 0), ("127.0.0.1", s.getsockname()[1]))
        # Its threads end before their sockets close: shutdown() alone closes them under a thread
        # that may be sending a keep-alive (EBADF in that thread, seen on a loaded machine).
        for t in (c.command_thread, c.data_thread):
            t.join(timeout=30)
        c.shutdown()
