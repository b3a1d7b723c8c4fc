"""A NatNet client's socket side, written from the NatNet format (``testbed.natnet.packets``):
connect to a Motive (or the simulated mocap's) command port, keep the connection alive, fetch
the model definitions, and hand over every frame. Unicast frames arrive on the command socket
(the address the server saw the connect from); with a multicast group the frames are read from
the group on the data port as well.

Malformed datagrams and datagrams from hosts other than the server's are counted and dropped.
"""

from __future__ import annotations

import selectors
import socket
import struct
import time

from . import packets as nn
from .packets import Frame, NatNetError, RigidBodyDef, ServerInfo

class NatNetJoinError(OSError):
    """The multicast group cannot be joined (a setting to fix, not a datagram to drop)."""


COUNTER_KINDS = ("received", "accepted", "sent", "malformed", "foreign", "unexpected", "recv_errors", "send_errors")


class NatNetClient:
    """server: (host, command port); local_host: the address to bind; version: the bitstream to
    ask for ('Bitstream,X.Y', unicast only) or None to take what the server streams;
    multicast_group: also read frames from this group on the server's data port
    (data_port: that port, when not the one the server info gives); the connect and the model
    request are repeated every ``retry_s`` until answered, keep-alives sent every ``keepalive_s``."""

    def __init__(self, server: tuple[str, int], local_host: str = "127.0.0.1", version: tuple[int, int] | None = None,
                 multicast_group: str | None = None, data_port: int | None = None, retry_s: float = 0.5,
                 keepalive_s: float = 1.0):
        self.server = (socket.gethostbyname(server[0]), int(server[1]))
        self.wanted_version, self.multicast_group, self.data_port = version, multicast_group, data_port
        self.retry_s, self.keepalive_s = retry_s, keepalive_s
        self.counters = dict.fromkeys(COUNTER_KINDS, 0)
        self.info: ServerInfo | None = None
        self.version: tuple[int, int] | None = None
        self.model: list[RigidBodyDef] | None = None
        self._sel = selectors.DefaultSelector()
        self._cmd = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._cmd.bind((local_host, 0))
        self._cmd.setblocking(False)
        self._sel.register(self._cmd, selectors.EVENT_READ)
        self._local_host = local_host
        self._mcast: socket.socket | None = None
        self._next_connect = self._next_model = self._next_keepalive = 0.0
        self._version_asked = False

    @property
    def connected(self) -> bool:
        return self.version is not None

    def _send(self, data: bytes) -> None:
        try:
            self._cmd.sendto(data, self.server)
            self.counters["sent"] += 1
        except OSError:
            self.counters["send_errors"] += 1

    def _housekeeping(self, now: float) -> None:
        if self.info is None:
            if now >= self._next_connect:
                self._send(nn.encode_connect(self.wanted_version or (3, 1)))
                self._next_connect = now + self.retry_s
            return
        if self.model is None and now >= self._next_model:
            self._send(nn.pack(nn.NAT_REQUEST_MODELDEF))
            self._next_model = now + self.retry_s
        if now >= self._next_keepalive:
            self._send(nn.pack(nn.NAT_KEEPALIVE))
            self._next_keepalive = now + self.keepalive_s

    def _on_server_info(self, info: ServerInfo) -> None:
        self.info = info
        if self.version is None:
            self.version = info.natnet_version
        if self.wanted_version and self.wanted_version != info.natnet_version and not self._version_asked:
            self._send(nn.encode_request(f"Bitstream,{self.wanted_version[0]}.{self.wanted_version[1]}"))
            self._version_asked = True
        if self.multicast_group and self._mcast is None:
            self._join(self.data_port or info.data_port)

    def _join(self, port: int) -> None:
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            s.bind(("", port))
            s.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP,
                         socket.inet_aton(self.multicast_group) + socket.inet_aton(self._local_host))
        except OSError as exc:
            s.close()
            raise NatNetJoinError(f"NatNet client: cannot read the multicast group {self.multicast_group} on port "
                                  f"{port} from {self._local_host}: {exc}") from None
        s.setblocking(False)
        self._sel.register(s, selectors.EVENT_READ)
        self._mcast = s

    def poll(self, timeout_s: float) -> list[Frame]:
        """Wait up to ``timeout_s`` for datagrams; returns the frames received (the answers to
        the connect, the model request and commands are taken in passing)."""
        now = time.monotonic()
        self._housekeeping(now)
        frames: list[Frame] = []
        for key, _ in self._sel.select(max(0.0, timeout_s)):
            sock = key.fileobj
            for _ in range(256):
                try:
                    data, addr = sock.recvfrom(65535)
                except (BlockingIOError, InterruptedError):
                    break
                except OSError:  # the server's port is closed (ICMP): it may come back
                    self.counters["recv_errors"] += 1
                    break
                self.counters["received"] += 1
                if addr[0] != self.server[0]:
                    self.counters["foreign"] += 1
                    continue
                try:
                    frame = self._handle(data)
                except (NatNetError, struct.error, UnicodeDecodeError):
                    self.counters["malformed"] += 1
                    continue
                if frame is not None:
                    frames.append(frame)
        return frames

    def _handle(self, data: bytes) -> Frame | None:
        message_id, payload = nn.unpack(data)
        if message_id == nn.NAT_FRAMEOFDATA and self.version is not None:
            frame = nn.decode_frame(payload, self.version)
            self.counters["accepted"] += 1
            if frame.params & nn.MODELS_CHANGED and self.model is not None:
                self.model, self._next_model = None, 0.0  # Motive's bodies changed: ask again
            return frame
        if message_id == nn.NAT_SERVERINFO:
            self._on_server_info(nn.decode_server_info(payload))
        elif message_id == nn.NAT_MODELDEF and self.version is not None:
            self.model = nn.decode_model_def(payload, self.version)
        elif message_id == nn.NAT_RESPONSE:
            answer = nn.decode_response(payload)
            if answer == 0 and self._version_asked and self.wanted_version:
                self.version = self.wanted_version
        else:
            self.counters["unexpected"] += 1
            return None
        self.counters["accepted"] += 1
        return None

    def close(self) -> None:
        if self.info is not None:
            self._send(nn.pack(nn.NAT_DISCONNECT))
        self._sel.close()
        self._cmd.close()
        if self._mcast is not None:
            self._mcast.close()

    def __enter__(self) -> "NatNetClient":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
