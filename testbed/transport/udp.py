"""The one UDP layer: a non-blocking socket that speaks ``testbed.protocol`` and never raises on
bad input.

An ``Endpoint`` binds one UDP socket (default 127.0.0.1, port 0 = an ephemeral port; ``port``
reports the bound one). ``send`` encodes a message (or sends raw bytes); ``recv_all`` drains what
is queued without blocking; ``poll(timeout_s)`` waits with ``selectors`` (no busy waiting) until at
least one valid datagram arrived or the timeout passed. Every datagram read is decoded with the
codec; a malformed one is dropped and counted under its error kind, one from an address outside
the optional allow-list is dropped and counted as ``"foreign"``. Counters (``counters``):

    received  datagrams read from the socket
    accepted  decoded and returned
    foreign   from an address not in the allow-list (not decoded)
    <kind>    one per ``testbed.protocol.ERROR_KINDS``: malformed, dropped
    sent, send_errors, recv_errors

so ``received == accepted + foreign + sum(kinds)`` always holds.
"""

from __future__ import annotations

import selectors
import socket
import time
from collections.abc import Iterable
from dataclasses import dataclass

from testbed.protocol.codec import Message, MocapPacket, decode_mocap, decode_with_header, MAGIC
from testbed.protocol.errors import ERROR_KINDS, ProtocolError

Address = tuple[str, int]

DEFAULT_HOST = "127.0.0.1"
DEFAULT_RCVBUF_BYTES = 4 * 1024 * 1024
MAX_DATAGRAM_BYTES = 65535  # larger than any IPv4 UDP payload: nothing is ever truncated
MAX_BATCH = 4096  # datagrams read per recv_all call, so one flood cannot starve the caller


@dataclass(frozen=True, slots=True)
class Datagram:
    """One accepted datagram.

    message: the decoded project message or thesis ``MocapPacket``.
    addr: (host, port) it came from. seq: header sequence number (None for a mocap packet).
    t_recv_s: ``time.monotonic()`` when it was read.
    """

    message: Message | MocapPacket
    addr: Address
    seq: int | None
    t_recv_s: float


class Endpoint:
    """A bound, non-blocking UDP socket with the protocol codec in front of it.

    host, port: where to bind (port 0: ephemeral). allow: optional allow-list; each entry a host
    string (any port) or a (host, port) pair; None accepts every sender. accept_mocap: also accept
    thesis mocap packets (datagrams without the magic); n_trackables fixes their N. n_robots:
    robot indices must be below it (see ``testbed.protocol.decode``). rcvbuf_bytes: SO_RCVBUF
    requested (the kernel may cap it; ``rcvbuf_bytes_actual`` says what it granted).
    """

    def __init__(self, host: str = DEFAULT_HOST, port: int = 0, *,
                 allow: Iterable[str | Address] | None = None, accept_mocap: bool = False,
                 n_robots: int | None = None, n_trackables: int | None = None,
                 rcvbuf_bytes: int = DEFAULT_RCVBUF_BYTES) -> None:
        self._accept_mocap = accept_mocap
        self._n_robots = n_robots
        self._n_trackables = n_trackables
        self._allow_hosts: set[str] = set()
        self._allow_addrs: set[Address] = set()
        self._allow_all = allow is None
        for entry in allow or ():
            self.allow(entry)
        self._counters: dict[str, int] = dict.fromkeys(
            ("received", "accepted", "foreign", *ERROR_KINDS, "sent", "send_errors", "recv_errors"), 0)
        self._seq = 0
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf_bytes)
            self._sock.bind((host, port))
            self._sock.setblocking(False)
            self._sel = selectors.DefaultSelector()
            self._sel.register(self._sock, selectors.EVENT_READ)
        except BaseException:
            self._sock.close()
            raise
        self.rcvbuf_bytes_actual = self._sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
        self._address: Address = self._sock.getsockname()[:2]
        self._closed = False

    # ------------------------------------------------------------------ properties

    @property
    def address(self) -> Address:
        """(host, port) the socket is bound to."""
        return self._address

    @property
    def port(self) -> int:
        return self._address[1]

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def counters(self) -> dict[str, int]:
        """A copy of the counters (see the module docstring for the keys)."""
        return dict(self._counters)

    def dropped(self) -> int:
        """Datagrams dropped so far: foreign + every malformed kind."""
        c = self._counters
        return c["foreign"] + sum(c[k] for k in ERROR_KINDS)

    def fileno(self) -> int:
        """The socket's descriptor, for callers that multiplex several endpoints."""
        return self._sock.fileno()

    def allow(self, entry: str | Address) -> None:
        """Add a host (any port) or a (host, port) pair to the allow-list (turns it on)."""
        self._allow_all = False
        if isinstance(entry, str):
            self._allow_hosts.add(socket.gethostbyname(entry))
        else:
            host, port = entry
            self._allow_addrs.add((socket.gethostbyname(host), int(port)))

    # ------------------------------------------------------------------ sending

    def send(self, msg: Message | bytes, addr: Address) -> bool:
        """Send one datagram (a message is encoded with this endpoint's next seq); returns False
        and counts ``send_errors`` when the kernel refuses it (buffer full, no route)."""
        if self._closed:
            raise RuntimeError(f"Endpoint {self._address}: send on a closed endpoint")
        if isinstance(msg, Message):
            data = msg.encode(self._seq)
            self._seq = (self._seq + 1) & 0xFFFFFFFF
        else:
            data = bytes(msg)
        try:
            self._sock.sendto(data, addr)
        except OSError:
            self._counters["send_errors"] += 1
            return False
        self._counters["sent"] += 1
        return True

    # ------------------------------------------------------------------ receiving

    def _allowed(self, addr: Address) -> bool:
        return self._allow_all or addr[0] in self._allow_hosts or (addr[0], addr[1]) in self._allow_addrs

    def _decode(self, data: bytes, addr: Address, now: float) -> Datagram | None:
        c = self._counters
        c["received"] += 1
        if not self._allowed(addr):
            c["foreign"] += 1
            return None
        try:
            if self._accept_mocap and data[:4] != MAGIC:
                out = Datagram(decode_mocap(data, self._n_trackables), addr, None, now)
            else:
                h, msg = decode_with_header(data, n_robots=self._n_robots)
                out = Datagram(msg, addr, h.seq, now)
        except ProtocolError as e:
            c[e.kind if e.kind in c else "value"] += 1
            return None
        except Exception:  # noqa: BLE001 - a bug in a codec path must not kill a receiver
            c["value"] += 1
            return None
        c["accepted"] += 1
        return out

    def recv_all(self, max_batch: int = MAX_BATCH) -> list[Datagram]:
        """Every valid datagram queued now (at most ``max_batch`` read), without blocking."""
        if self._closed:
            return []
        out: list[Datagram] = []
        now = time.monotonic()
        recvfrom = self._sock.recvfrom
        for _ in range(max_batch):
            try:
                data, addr = recvfrom(MAX_DATAGRAM_BYTES)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:  # e.g. ICMP errors reported on the socket: count and stop this batch
                self._counters["recv_errors"] += 1
                break
            d = self._decode(data, addr, now)
            if d is not None:
                out.append(d)
        return out

    def poll(self, timeout_s: float) -> list[Datagram]:
        """Wait (selectors, no spinning) up to ``timeout_s`` for at least one valid datagram, then
        return everything valid queued. [] when the time ran out; dropped datagrams do not end
        the wait early."""
        if self._closed:
            return []
        deadline = time.monotonic() + max(0.0, timeout_s)
        while True:
            out = self.recv_all()
            if out:
                return out
            remaining = deadline - time.monotonic()
            if remaining <= 0.0:
                return []
            self._sel.select(remaining)

    # ------------------------------------------------------------------ lifetime

    def close(self) -> None:
        """Close the socket; calling it again does nothing."""
        if self._closed:
            return
        self._closed = True
        try:
            self._sel.close()
        finally:
            self._sock.close()

    def __enter__(self) -> "Endpoint":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        if not getattr(self, "_closed", True):
            self.close()

    def __repr__(self) -> str:
        state = "closed" if self._closed else "open"
        return f"Endpoint({self._address[0]}:{self._address[1]}, {state})"
