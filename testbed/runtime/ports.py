"""Choose the UDP ports of a run before its processes start, so endpoints.json is complete
before anyone needs it (an outside program reads it to find the simulator)."""

from __future__ import annotations

import socket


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
