"""A run's datagrams inside one process (``runtime.transport: inprocess``), for sweeps and CI.

The same bytes as over UDP (every message encoded with its sender's seq, every one decoded
through the receiver rules of ``testbed.transport.udp``), carried by queues instead of sockets,
and the mocap and agent nodes run as ``Node`` objects in the simulator's process instead of as
processes. Nothing here knows what a node does: a node is a handler of the datagrams its
endpoint accepted, returning an exit code when it ends.

Scheduling is what makes this deterministic and fast: whenever an endpoint outside the nodes
(the simulator's, the recorder's) waits, the network first runs every node that has datagrams
queued, in the order the nodes were added, until none has; only then is the waiting endpoint
read. Every datagram a lockstep run promises (docs/protocol.md 6.1) is therefore there when it
is promised, and the newer ones that UDP may or may not deliver in time are there too, which
the lockstep rules of the agents already ignore: the run is bit-identical to the UDP one.
"""

from __future__ import annotations

import json
import socket
import time
from collections import deque
from collections.abc import Callable
from pathlib import Path

from .udp import MAX_BATCH, Address, Datagram, Endpoint


class LocalNetwork:
    """The queues of one run, by endpoint address, and the nodes that run on them."""

    def __init__(self) -> None:
        self._endpoints: dict[Address, LocalEndpoint] = {}
        self._nodes: list[Node] = []
        self._resolved: dict[Address, Address] = {}  # each destination's name looked up once, not per datagram

    def attach(self, ep: "LocalEndpoint") -> None:
        if ep.address in self._endpoints:
            raise ValueError(f"LocalNetwork: address {ep.address} is taken")
        self._endpoints[ep.address] = ep

    def detach(self, ep: "LocalEndpoint") -> None:
        self._endpoints.pop(ep.address, None)

    def add(self, node: "Node") -> None:
        self._nodes.append(node)

    def deliver(self, data: bytes, src: Address, dst: Address) -> None:
        # As on UDP: a datagram to an address where nobody listens is sent, and lost.
        key = (dst[0], dst[1])
        to = self._resolved.get(key)
        if to is None:
            to = self._resolved[key] = (socket.gethostbyname(dst[0]), int(dst[1]))
        ep = self._endpoints.get(to)
        if ep is not None:
            ep.queue.append((data, src))

    def run_until_idle(self) -> None:
        """Let every node handle what is queued for it, again and again, until no node has
        anything queued (what they send each other is handled in the same call)."""
        busy = True
        while busy:
            busy = False
            for node in self._nodes:
                if node.returncode is None and node.endpoint.queue:
                    busy = True
                    node.step()


class LocalEndpoint(Endpoint):
    """An ``Endpoint`` on a ``LocalNetwork``: the same send, receive rules and counters, no socket."""

    def __init__(self, network: LocalNetwork, host: str, port: int, **rules) -> None:
        self._init_rules(**rules)  # Endpoint's keywords; an unknown one is a TypeError, as there
        if self._signer is not None:
            raise ValueError("LocalEndpoint: an in-process run has no datagrams on a wire to sign")
        self.network = network
        self.queue: deque[tuple[bytes, Address]] = deque()
        self.rcvbuf_bytes_actual = 0
        self._address = (socket.gethostbyname(host), int(port))
        self._closed = False
        network.attach(self)

    def fileno(self) -> int:
        raise OSError("LocalEndpoint: no socket (an in-process run)")

    def _transmit(self, data: bytes, addr: Address) -> None:
        self.network.deliver(data, self._address, addr)

    def recv_all(self, max_batch: int = MAX_BATCH) -> list[Datagram]:
        if self._closed:
            return []
        out: list[Datagram] = []
        now = time.monotonic()
        q = self.queue
        for _ in range(min(max_batch, len(q))):
            data, addr = q.popleft()
            d = self._decode(data, addr, now)
            if d is not None:
                out.append(d)
        return out

    def poll(self, timeout_s: float) -> list[Datagram]:
        """Run the nodes until idle, then read; when nothing came, nothing can come before the
        timeout either (only this process sends), so the timeout passes as it would on UDP."""
        if self._closed:
            return []
        self.network.run_until_idle()
        out = self.recv_all()
        if not out and timeout_s > 0:
            time.sleep(timeout_s)
        return out

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self.network.detach(self)


class Node:
    """A node of the run inside this process, in the place of its process: ``handler`` gets the
    datagrams its endpoint accepted and returns None, or the exit code when the node ends (as
    its process's main loop would). It looks like a ``subprocess.Popen`` to the simulator
    (``poll``, ``wait``, ``returncode``), so a node that ends or fails is noticed by the same
    code that notices a process that exits. ``counters_file``: where its endpoint's counters
    go when it ends (as a child process writes them)."""

    def __init__(self, network: LocalNetwork, endpoint: LocalEndpoint, handler: Callable[[list[Datagram]], int | None],
                 counters_file: Path | None = None, log_file: Path | None = None) -> None:
        self.network, self.endpoint, self.handler = network, endpoint, handler
        self.counters_file, self.log_file = counters_file, log_file
        self.returncode: int | None = None
        self.error: BaseException | None = None
        network.add(self)

    def step(self) -> None:
        try:
            rc = self.handler(self.endpoint.recv_all())
        except Exception as exc:  # noqa: BLE001 - a failing node ends like a crashed process: exit code 1
            self.error = exc
            self.log(f"{type(exc).__name__}: {exc}")
            rc = 1
        if rc is not None:
            self.end(rc)

    def end(self, rc: int) -> None:
        if self.returncode is not None:
            return
        self.returncode = rc
        if self.counters_file is not None:
            self.counters_file.write_text(json.dumps(self.endpoint.counters))
        self.endpoint.close()

    def log(self, line: str) -> None:
        if self.log_file is not None:
            with open(self.log_file, "a") as f:
                f.write(line + "\n")

    # ----------------------------------------------------------- what the simulator asks a process
    def poll(self) -> int | None:
        return self.returncode

    def wait(self, timeout: float | None = None) -> int:
        """Run the network (a SHUTDOWN queued for this node is handled now); a node that is still
        running after that is ended as a terminated process would be."""
        self.network.run_until_idle()
        if self.returncode is None:
            self.end(-15)
        return self.returncode

    def terminate(self) -> None:
        self.end(-15)

    def kill(self) -> None:
        self.end(-9)
