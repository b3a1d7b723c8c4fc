"""Choose the UDP ports of a run before its processes start, so endpoints.json is complete
before anyone needs it (an outside program reads it to find the simulator).

A port chosen by probing is free only while nobody else binds it. The run's own children start
seconds later (longer on a busy machine), and any process binding port 0 meanwhile may be given
the same port: two test suites at once did hit it. So the ports of the children the run spawns
are bound here, by the launcher, and the bound socket is handed to the child (``reserve``,
``CHILD_SOCKET_ENV``): there is no window. The mocap's NatNet ports are bound here too and
handed down the same way (``NATNET_SOCKETS_ENV``): a NatNet client connects the moment
endpoints.json names them, and its one NAT_CONNECT must wait in the socket until the mocap
answers, not be lost to a port nobody has bound yet. Ports that outside programs bind (external
agents) can only be probed."""

from __future__ import annotations

import os
import socket

#: The environment variable that gives a spawned child the file descriptor of its bound socket.
CHILD_SOCKET_ENV = "TESTBED_SOCKET_FD"
#: The same for the mocap's NatNet sockets: "COMMAND_FD,DATA_FD".
NATNET_SOCKETS_ENV = "TESTBED_NATNET_FDS"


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


def reserve(host: str, port: int, taken: set[tuple[str, int]], held: dict[tuple[str, int], socket.socket],
            shared: bool = False) -> int:
    """Like ``resolve``, for a port a child of this run will use: bound now, and the socket kept
    in ``held`` (by address) until it is handed to the child; returns the port. shared: others
    on this machine may bind the port too (SO_REUSEADDR, as a NatNet client does to read a
    multicast group from the data port)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        if shared:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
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


def inherited_natnet_sockets() -> tuple[socket.socket, socket.socket] | None:
    """In the mocap process: the NatNet (command, data) sockets its launcher bound, or None."""
    fds = os.environ.get(NATNET_SOCKETS_ENV)
    if fds is None:
        return None
    command, data = (socket.socket(fileno=int(fd)) for fd in fds.split(","))
    return command, data
