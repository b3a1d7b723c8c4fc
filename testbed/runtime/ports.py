"""Choose the UDP ports of a run before its processes start, so endpoints.json is complete
before anyone needs it (an outside program reads it to find the simulator).

A port chosen by probing is free only while nobody else binds it. The run's own children start
seconds later (longer on a busy machine), and any process binding port 0 meanwhile may be given
the same port: two test suites at once did hit it. So the ports of the children the run spawns
are bound here, by the launcher, and the bound socket is handed to the child (``reserve``,
``CHILD_SOCKET_ENV``): there is no window. Ports that outside programs bind (external agents,
NatNet) can only be probed."""

from __future__ import annotations

import os
import socket

#: The environment variable that gives a spawned child the file descriptor of its bound socket.
CHILD_SOCKET_ENV = "TESTBED_SOCKET_FD"


def free_udp_port(host: str) -> int:
    """A port the OS considers free right now on host (there is a small window before the
    process that will use it binds it; on a test machine's loopback that is harmless)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind((host, 0))
        return s.getsockname()[1]


def resolve(host: str, port: int, taken: set[tuple[str, int]]) -> int:
    if port:
        if (host, port) in taken:
            raise ValueError(f"port {host}:{port} is configured twice")
        taken.add((host, port))
        return port
    while True:
        p = free_udp_port(host)
        if (host, p) not in taken:
            taken.add((host, p))
            return p


def reserve(host: str, port: int, taken: set[tuple[str, int]], held: dict[tuple[str, int], socket.socket]) -> int:
    """Like ``resolve``, for a port a child of this run will use: bound now, and the socket kept
    in ``held`` (by address) until it is handed to the child; returns the port."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.bind((host, port))
    except OSError as e:
        sock.close()
        raise OSError(e.errno, f"cannot bind {host}:{port} for a process of the run: {e.strerror}") from None
    p = sock.getsockname()[1]
    if (host, p) in taken:
        sock.close()
        raise ValueError(f"port {host}:{p} is configured twice")
    taken.add((host, p))
    held[(host, p)] = sock
    return p


def inherited_socket() -> socket.socket | None:
    """In a spawned child: the socket its launcher bound for it, or None (started otherwise)."""
    fd = os.environ.get(CHILD_SOCKET_ENV)
    return None if fd is None else socket.socket(fileno=int(fd))
