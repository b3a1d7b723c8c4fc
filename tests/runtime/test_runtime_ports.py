"""A spawned child's port is bound by the launcher and handed down (testbed.runtime.ports), so
nothing that binds port 0 meanwhile (another run, another suite) can be given it."""

import os
import socket
import subprocess
import sys

import pytest

from testbed.runtime.ports import CHILD_SOCKET_ENV, reserve
from testbed.transport.udp import Endpoint


def _bindable(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as other:
        try:
            other.bind(("127.0.0.1", port))
        except OSError:
            return False
        return True


def test_a_reserved_port_stays_bound_until_the_child_has_it():
    taken, held = set(), {}
    port = reserve("127.0.0.1", 0, taken, held)
    assert ("127.0.0.1", port) in taken and not _bindable(port)
    with pytest.raises(OSError, match=f"127.0.0.1:{port}"):
        reserve("127.0.0.1", port, taken, {})  # a second process of the run on it: refused, named
    held.pop(("127.0.0.1", port)).close()
    assert _bindable(port)


def test_a_shared_reserved_port_lets_a_multicast_reader_bind_it_too():
    """NatNet's data port with a group: a client on this machine binds it (SO_REUSEADDR) to read
    the group while the launcher holds it; an unshared port stays the run's alone."""
    taken, held = set(), {}
    shared = reserve("127.0.0.1", 0, taken, held, shared=True)
    alone = reserve("127.0.0.1", 0, taken, held)
    try:
        for port, bindable in ((shared, True), (alone, False)):
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as reader:
                reader.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                if bindable:
                    reader.bind(("127.0.0.1", port))
                else:
                    with pytest.raises(OSError):
                        reader.bind(("127.0.0.1", port))
    finally:
        for s in held.values():
            s.close()


def test_the_child_receives_on_the_socket_it_was_handed():
    taken, held = set(), {}
    port = reserve("127.0.0.1", 0, taken, held)
    sock = held.pop(("127.0.0.1", port))
    child = ("import sys\nfrom testbed.runtime.ports import inherited_socket\n"
             "s = inherited_socket()\ns.settimeout(60)\nprint(s.getsockname()[1], s.recvfrom(100)[0].decode(), flush=True)\n")
    proc = subprocess.Popen([sys.executable, "-c", child], env={**os.environ, CHILD_SOCKET_ENV: str(sock.fileno())},
                            pass_fds=(sock.fileno(),), stdout=subprocess.PIPE, text=True)
    sock.close()  # the launcher lets go; the port stays bound, in the child
    try:
        assert not _bindable(port)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
            tx.sendto(b"hello", ("127.0.0.1", port))
        out, _ = proc.communicate(timeout=60)
        assert out.split() == [str(port), "hello"]
    finally:
        proc.kill()
        proc.wait()


def test_an_endpoint_takes_a_bound_socket_and_refuses_one_bound_elsewhere():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    with pytest.raises(ValueError, match="bound to"):
        Endpoint("127.0.0.1", port + 1, sock=s)
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    with Endpoint("127.0.0.1", s.getsockname()[1], sock=s) as ep:
        assert ep._sock is s
