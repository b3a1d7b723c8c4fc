"""The simulated Motive's sockets: a command port that answers NatNet requests, and frames of
data from the data port, unicast to every client that connected (and multicast when a group is
set). A participant of the mocap process: it owns no loop; the process calls ``service`` as
often as it can and ``publish`` once per published mocap frame (docs/protocol.md 8).

A malformed datagram on the command port is counted and dropped, never answered.
"""

from __future__ import annotations

import socket
import time
from dataclasses import dataclass

from . import packets as nn
from .packets import Frame, NatNetError, ServerInfo
from .stream import CLOCK_HZ, StreamConfig

APP_NAME = "testbed"
APP_VERSION = (1, 0, 0, 0)
COUNTER_KINDS = ("received", "accepted", "sent", "malformed", "unknown_request", "refused", "send_errors",
                 "recv_errors")


@dataclass
class _Client:
    version: tuple[int, int]
    last_heard: float


class NatNetServer:
    """host: the address both ports bind; command_port, data_port: 0 picks a free one (see
    ``command_address`` / ``data_address``); version: the bitstream streamed unless a client asks
    for another supported one ('Bitstream,X.Y'); multicast_group: also send every frame there
    (data port, TTL 1), None for unicast only; a client not heard for ``client_timeout_s``
    (keep-alives count) is dropped; at most ``max_clients`` at once (more are refused); clock:
    the time source of that timeout (seconds). sockets: the (command, data) sockets already
    bound (by the run's launcher, so that a request sent before this server existed waits in
    the command socket); the server owns them from then on, and host and ports are theirs."""

    def __init__(self, stream: StreamConfig, host: str = "127.0.0.1", command_port: int = 0, data_port: int = 0,
                 version: tuple[int, int] = (3, 1), multicast_group: str | None = None,
                 client_timeout_s: float = 10.0, max_clients: int = 16, clock=time.monotonic,
                 sockets: tuple[socket.socket, socket.socket] | None = None):
        if version not in nn.SUPPORTED_VERSIONS:
            raise ValueError(f"NatNetServer: version {version} is not one of {nn.SUPPORTED_VERSIONS}")
        self.stream, self.version, self.multicast_group = stream, version, multicast_group
        self.client_timeout_s, self.max_clients = client_timeout_s, max_clients
        self._clock = clock  # wall seconds; a test passes its own to expire a client without waiting
        self.counters = dict.fromkeys(COUNTER_KINDS, 0)
        self.clients: dict[tuple[str, int], _Client] = {}
        self.latest: Frame | None = None
        self.frames_published = 0
        if sockets is not None:
            self._cmd, self._data = sockets
            for s in sockets:
                s.setblocking(False)
        else:
            self._cmd = _bind(host, command_port)
            try:
                # With a group, a client on this machine binds the data port too, to read the group.
                self._data = _bind(host, data_port, shared=bool(multicast_group))
            except BaseException:
                self._cmd.close()
                raise
        if multicast_group:
            self._data.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 1)
            self._data.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton(socket.gethostbyname(host)))
        self._model_defs: dict[tuple[int, int], bytes] = {}

    @property
    def command_address(self) -> tuple[str, int]:
        return self._cmd.getsockname()[:2]

    @property
    def data_address(self) -> tuple[str, int]:
        return self._data.getsockname()[:2]

    def fileno(self) -> int:
        """The command socket, for a caller that waits on several sockets."""
        return self._cmd.fileno()

    def server_info(self, version: tuple[int, int]) -> ServerInfo:
        return ServerInfo(APP_NAME, APP_VERSION, version, CLOCK_HZ, self.data_address[1], self.multicast_group)

    # ------------------------------------------------------------------ requests

    def service(self, max_batch: int = 256) -> None:
        """Answer every request queued on the command port now (without blocking)."""
        now = self._clock()
        for _ in range(max_batch):
            try:
                data, addr = self._cmd.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:  # an ICMP error reported on the socket (a client that went away)
                self.counters["recv_errors"] += 1
                break
            self.counters["received"] += 1
            try:
                self._handle(data, addr[:2], now)
            except NatNetError:
                self.counters["malformed"] += 1

    def _handle(self, data: bytes, addr: tuple[str, int], now: float) -> None:
        message_id, payload = nn.unpack(data)
        client = self.clients.get(addr)
        if client is not None:
            client.last_heard = now
        version = client.version if client else self.version
        if message_id == nn.NAT_CONNECT:
            if client is None and len(self.clients) >= self.max_clients:
                self.counters["refused"] += 1
                return
            self.counters["accepted"] += 1
            if client is None:
                self.clients[addr] = _Client(self.version, now)
            self._reply(nn.encode_server_info(self.server_info(self.clients[addr].version)), addr)
        elif message_id == nn.NAT_KEEPALIVE:
            self.counters["accepted"] += 1
        elif message_id == nn.NAT_DISCONNECT:
            self.counters["accepted"] += 1
            self.clients.pop(addr, None)
        elif message_id == nn.NAT_REQUEST_MODELDEF:
            self.counters["accepted"] += 1
            self._reply(self._model_def(version), addr)
        elif message_id == nn.NAT_REQUEST_FRAMEOFDATA:
            self.counters["accepted"] += 1
            if self.latest is not None:
                self._reply(nn.encode_frame(self.latest, version), addr)
        elif message_id == nn.NAT_REQUEST:
            self.counters["accepted"] += 1
            self._reply(self._command(nn.decode_command(payload), client), addr)
        else:
            self.counters["unknown_request"] += 1
            self._reply(nn.pack(nn.NAT_UNRECOGNIZED_REQUEST), addr)

    def _command(self, command: str, client: _Client | None) -> bytes:
        name, _, arg = command.partition(",")
        if name == "Bitstream" and not arg:
            v = client.version if client else self.version
            return nn.encode_response_text(f"Bitstream,{v[0]}.{v[1]}")
        if name == "Bitstream" and client is not None:
            try:
                client.version = nn.parse_version(arg)
            except NatNetError:
                return nn.encode_response_code(-1)
            return nn.encode_response_code(0)
        # Motive's remote-control commands (recording, timeline, ...) mean nothing to a simulation.
        return nn.encode_response_code(-1)

    def _model_def(self, version: tuple[int, int]) -> bytes:
        if version not in self._model_defs:
            self._model_defs[version] = nn.encode_model_def(self.stream.model_defs(), version)
        return self._model_defs[version]

    def _reply(self, data: bytes, addr: tuple[str, int]) -> None:
        try:
            self._cmd.sendto(data, addr)
            self.counters["sent"] += 1
        except OSError:
            self.counters["send_errors"] += 1

    # ------------------------------------------------------------------ frames

    def publish(self, frame: Frame) -> None:
        """Send one frame to every client (each in its bitstream version) and the group."""
        self.latest = frame
        self.frames_published += 1
        now = self._clock()
        for addr in [a for a, c in self.clients.items() if now - c.last_heard > self.client_timeout_s]:
            del self.clients[addr]
        encoded: dict[tuple[int, int], bytes] = {}
        for addr, c in self.clients.items():
            if c.version not in encoded:
                encoded[c.version] = nn.encode_frame(frame, c.version)
            self._send_data(encoded[c.version], addr)
        if self.multicast_group:
            data = encoded.get(self.version) or nn.encode_frame(frame, self.version)
            self._send_data(data, (self.multicast_group, self.data_address[1]))

    def _send_data(self, data: bytes, addr: tuple[str, int]) -> None:
        try:
            self._data.sendto(data, addr)
            self.counters["sent"] += 1
        except OSError:  # a full buffer or an unreachable client: its frame is lost, not the run
            self.counters["send_errors"] += 1

    def close(self) -> None:
        self._cmd.close()
        self._data.close()

    def __enter__(self) -> "NatNetServer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _bind(host: str, port: int, shared: bool = False) -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        if shared:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind((host, port))
        s.setblocking(False)
    except BaseException:
        s.close()
        raise
    return s
