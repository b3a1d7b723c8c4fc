"""The one UDP layer: a non-blocking socket that speaks ``testbed.protocol`` and never raises on
bad input.

An ``Endpoint`` binds one UDP socket (default 127.0.0.1, port 0 = an ephemeral port; ``port``
reports the bound one). ``send`` encodes a message (or sends raw bytes), signing it when the run
signs; ``recv_all`` drains what is queued without blocking; ``poll(timeout_s)`` waits with
``selectors`` (no busy waiting) until at least one accepted datagram arrived or the timeout
passed. Every datagram read goes through the receiver rules of ``docs/protocol.md`` section 5,
in this order, and is dropped and counted under the first one it breaks:

    foreign    the source address is not a run endpoint (allow-list or ``peers``)
    <codec>    the header: magic, length, version, type, flags (``testbed.protocol.ERROR_KINDS``)
    unsigned / signature / replay   the signature trailer, when the run signs (``signing.py``)
    <codec>    the body: length, count, field values, robot indices
    replay     (run endpoints) a seq, or a thesis packet's frame number, that is not fresh
               from that address (``testbed.protocol.freshness``)
    role       (run endpoints) a message its sender may not send here (``acceptance.py``)

``accepted`` counts what was returned; a node that then finds an accepted message of no use
(a COMMAND for another tick) calls ``discard(kind)``, so ``accepted`` means used and
``received == accepted + foreign + sum(kinds)`` always holds. Also: sent, send_errors,
recv_errors.
"""

from __future__ import annotations

import selectors
import socket
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from testbed.protocol.acceptance import Peer, refusal
from testbed.protocol.codec import HEADER_SIZE, MAGIC, HelloMsg, Message, MocapPacket, decode_header, decode_mocap, decode_with_header
from testbed.protocol.errors import ERROR_KINDS, FieldValueError, ProtocolError, RoleError, SeqReplayError
from testbed.protocol.freshness import FrameRule, SequenceRule
from testbed.protocol.signing import FLAG_SIGNED, FLAGS_OFFSET, SIGNING_ERROR_KINDS, Signer, Signing, Verifier

Address = tuple[str, int]

DEFAULT_HOST = "127.0.0.1"
DEFAULT_RCVBUF_BYTES = 4 * 1024 * 1024
MAX_DATAGRAM_BYTES = 65535  # larger than any IPv4 UDP payload: nothing is ever truncated
MAX_BATCH = 4096  # datagrams read per recv_all call, so one flood cannot starve the caller
ANY_HOST = "0.0.0.0"  # a peer bound to every interface: its datagrams may come from any of them
#: every drop kind, in a fixed order (``Endpoint.counters`` has one key each)
DROP_KINDS: tuple[str, ...] = ("foreign", *ERROR_KINDS, *SIGNING_ERROR_KINDS, "role", "unused")
# Every endpoint's counters, in the order metrics.json lists them.
COUNTER_KINDS: tuple[str, ...] = ("received", "accepted", *DROP_KINDS, "sent", "send_errors", "recv_errors")


@dataclass(frozen=True, slots=True)
class Datagram:
    """One accepted datagram.

    message: the decoded project message or thesis ``MocapPacket``.
    addr: (host, port) it came from. seq: header sequence number (None for a mocap packet).
    t_recv_s: ``time.monotonic()`` when it was read. sender: the run process it came from (from
    its signature when the run signs, else its address), None on an endpoint without ``peers``.
    """

    message: Message | MocapPacket
    addr: Address
    seq: int | None
    t_recv_s: float
    sender: Peer | None = None


class Endpoint:
    """A bound, non-blocking UDP socket with the protocol codec in front of it.

    host, port: where to bind (port 0: ephemeral). allow: optional allow-list; each entry a host
    string (any port) or a (host, port) pair; None accepts every sender. accept_mocap: also accept
    thesis mocap packets (datagrams without the magic); n_trackables fixes their N. n_robots:
    robot indices must be below it (see ``testbed.protocol.decode``). rcvbuf_bytes: SO_RCVBUF
    requested (the kernel may cap it; ``rcvbuf_bytes_actual`` says what it granted).

    A run endpoint also gets ``me`` (this process) and ``peers`` (address -> process, from
    endpoints.json; a peer whose host is 0.0.0.0 is matched on its port), which turn on the seq
    and role rules (``fusion_index``: the tracking fusion centre's robot, for GOAL and TRACK),
    and ``signing`` when the run signs: then every datagram sent is signed and every one received
    must be.
    """

    def __init__(self, host: str = DEFAULT_HOST, port: int = 0, *,
                 allow: Iterable[str | Address] | None = None, accept_mocap: bool = False,
                 n_robots: int | None = None, n_trackables: int | None = None,
                 rcvbuf_bytes: int = DEFAULT_RCVBUF_BYTES, me: Peer | None = None,
                 peers: Mapping[Address, Peer] | None = None, fusion_index: int | None = None,
                 signing: Signing | None = None, sock: socket.socket | None = None) -> None:
        self._init_rules(allow=allow, accept_mocap=accept_mocap, n_robots=n_robots, n_trackables=n_trackables, me=me,
                         peers=peers, fusion_index=fusion_index, signing=signing)
        # `sock`: a UDP socket already bound to (host, port), e.g. by the process that spawned this one.
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM) if sock is None else sock
        try:
            self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf_bytes)
            if sock is None:
                self._sock.bind((host, port))
            elif self._sock.getsockname() != (host, port):
                raise ValueError(f"Endpoint: the socket given is bound to {self._sock.getsockname()}, not {(host, port)}")
            self._sock.setblocking(False)
            self._sel = selectors.DefaultSelector()
            self._sel.register(self._sock, selectors.EVENT_READ)
        except BaseException:
            self._sock.close()
            raise
        self.rcvbuf_bytes_actual = self._sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
        self._address: Address = self._sock.getsockname()[:2]
        self._closed = False

    def _init_rules(self, *, allow=None, accept_mocap=False, n_robots=None, n_trackables=None, me=None, peers=None,
                    fusion_index=None, signing=None) -> None:
        """The receiver rules and the counters, whatever carries the bytes (a socket here,
        ``testbed.transport.inprocess`` for a run inside one process)."""
        self._accept_mocap = accept_mocap
        self._n_robots = n_robots
        self._n_trackables = n_trackables
        self._allow_hosts: set[str] = set()
        self._allow_addrs: set[Address] = set()
        self._allow_all = allow is None and peers is None
        for entry in allow or ():
            self.allow(entry)
        if (peers is not None or signing is not None) and me is None:
            raise ValueError("Endpoint: a run endpoint (peers or signing) needs me, the process it belongs to")
        self._me = me
        self._fusion_index = fusion_index
        self._peers: dict[Address, Peer] = {}
        self._peers_by_port: dict[int, Peer] = {}
        for (h, p), peer in (peers or {}).items():
            if h == ANY_HOST:
                self._peers_by_port[int(p)] = peer
            else:
                self._peers[(socket.gethostbyname(h), int(p))] = peer
        self._run_rules = peers is not None
        self._seqs = SequenceRule()
        self._frames = FrameRule()
        #: protocol version -> datagrams of it dropped (kind version): what the run's warning names
        self.other_versions: dict[int, int] = {}
        self._signer = None if signing is None else Signer(signing.key, me.role, me.wire_index, signing.run_id)
        self._verifier = None if signing is None else Verifier(signing.key, signing.run_id, signing.window_s)
        self._counters: dict[str, int] = dict.fromkeys(COUNTER_KINDS, 0)
        self._seq = 0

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

    @property
    def signs(self) -> bool:
        """True when this endpoint signs what it sends and requires signatures."""
        return self._signer is not None

    def dropped(self) -> int:
        """Datagrams dropped so far, over every drop kind."""
        c = self._counters
        return sum(c[k] for k in DROP_KINDS)

    def discard(self, kind: str = "unused") -> None:
        """An accepted datagram turned out to be of no use (e.g. a COMMAND for another tick):
        count it under ``kind`` instead of ``accepted``."""
        if kind not in DROP_KINDS:
            raise ValueError(f"Endpoint.discard: kind {kind!r} is not one of {DROP_KINDS}")
        self._counters["accepted"] -= 1
        self._counters[kind] += 1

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

    def send(self, msg: Message | bytes, addr: Address, *, sign: bool = True) -> bool:
        """Send one datagram (a message is encoded with this endpoint's next seq; signed when the
        run signs, unless ``sign`` is False: a thesis packet to a listener outside the run);
        returns False and counts ``send_errors`` when the kernel refuses it (buffer full, no route)."""
        if self._closed:
            raise RuntimeError(f"Endpoint {self._address}: send on a closed endpoint")
        if isinstance(msg, Message):
            data = msg.encode(self._seq)
            self._seq = (self._seq + 1) & 0xFFFFFFFF
        else:
            data = bytes(msg)
        if self._signer is not None and sign:
            data = self._signer.sign(data, project=data[:4] == MAGIC)
        try:
            self._transmit(data, addr)
        except OSError:
            self._counters["send_errors"] += 1
            return False
        self._counters["sent"] += 1
        return True

    def _transmit(self, data: bytes, addr: Address) -> None:
        self._sock.sendto(data, addr)

    # ------------------------------------------------------------------ receiving

    def _allowed(self, addr: Address) -> bool:
        return self._allow_all or addr[0] in self._allow_hosts or (addr[0], addr[1]) in self._allow_addrs

    def _peer(self, addr: Address) -> Peer | None:
        return self._peers.get((addr[0], addr[1])) or self._peers_by_port.get(addr[1])

    def _decode(self, data: bytes, addr: Address, now: float) -> Datagram | None:
        c = self._counters
        c["received"] += 1
        peer = None
        if self._run_rules:
            peer = self._peer(addr)
            if peer is None:
                c["foreign"] += 1
                return None
        elif not self._allowed(addr):
            c["foreign"] += 1
            return None
        try:
            out = self._read(data, addr, now, peer)
        except ProtocolError as e:
            c[e.kind if e.kind in c else "value"] += 1
            version = getattr(e, "version", None)
            if version is not None:
                self.other_versions[version] = self.other_versions.get(version, 0) + 1
            return None
        except Exception:  # noqa: BLE001 - a bug in a codec path must not kill a receiver
            c["value"] += 1
            return None
        c["accepted"] += 1
        return out

    def _read(self, data: bytes, addr: Address, now: float, peer: Peer | None) -> Datagram:
        """Apply the receiver rules after the address (module docstring); raises ProtocolError."""
        project = not self._accept_mocap or data[:4] == MAGIC
        sender = peer
        if self._verifier is not None:
            if project:
                head = bytearray(data[:HEADER_SIZE])
                if len(head) > FLAGS_OFFSET:
                    head[FLAGS_OFFSET] &= ~FLAG_SIGNED & 0xFF
                decode_header(bytes(head))  # header rules come before the signature's
            data, signed_by = self._verifier.check(data, project=project)
            try:
                sender = Peer.from_wire(signed_by.role, signed_by.robot_index)
            except ValueError:
                raise FieldValueError(f"signature trailer: unknown sender role {signed_by.role}") from None
            if peer is not None and sender != peer:
                raise RoleError(f"signed by {sender} but sent from the address of {peer}")
        if not project:
            msg, seq = decode_mocap(data, self._n_trackables), None
        else:
            h, msg = decode_with_header(data, n_robots=self._n_robots)
            seq = h.seq
        if self._run_rules:
            if seq is None:
                rule, verdict = self._frames, self._frames.judge(addr, msg.frame)
            else:
                rule, verdict = self._seqs, self._seqs.judge(addr, seq, msg.session if type(msg) is HelloMsg else None)
            if verdict is None:
                raise SeqReplayError(f"{'mocap frame ' + str(msg.frame) if seq is None else 'seq ' + str(seq)} "
                                     f"from {addr} is not fresh")
            why = refusal(self._me, sender, msg, fusion_index=self._fusion_index, sender_port=addr[1])
            if why is not None:
                raise RoleError(why)
            rule.take(verdict)  # only a datagram taken moves its sender's count
        return Datagram(msg, addr, seq, now, sender)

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
