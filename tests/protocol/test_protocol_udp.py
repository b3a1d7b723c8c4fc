"""UDP layer over real loopback sockets, and the fuzz test: hostile datagrams never raise."""

from __future__ import annotations

import math
import struct
import time

import numpy as np
import pytest

from testbed.protocol import (
    ERROR_KINDS,
    CommandMsg,
    ProtocolError,
    SensorMsg,
    StateMsg,
    TelemetryMsg,
    TruthMsg,
    decode,
    decode_datagram,
    encode_mocap,
)
from testbed.transport import Endpoint, EndpointInfo, read_endpoints, write_endpoints
from testbed.protocol import PROTOCOL_VERSION, Role

COV = (0.01, 0.0, 0.0, 0.01, 0.0, 0.001)


def _drain(ep: Endpoint, want: int, timeout_s: float = 2.0) -> list:
    got, deadline = [], time.monotonic() + timeout_s
    while len(got) < want and time.monotonic() < deadline:
        got += ep.poll(deadline - time.monotonic())
    return got


def test_endpoint_binds_sends_receives_and_counts():
    with Endpoint() as rx, Endpoint() as tx:
        assert rx.port > 0 and rx.address[0] == "127.0.0.1"
        assert rx.rcvbuf_bytes_actual >= 256 * 1024
        msg = CommandMsg(1, 7, 0.2, -0.1)
        assert tx.send(msg, rx.address) and tx.send(msg, rx.address)
        got = _drain(rx, 2)
        assert [d.message for d in got] == [msg, msg]
        assert [d.seq for d in got] == [0, 1] and got[0].addr == tx.address
        c = rx.counters
        assert c["received"] == c["accepted"] == 2 and tx.counters["sent"] == 2


def test_poll_times_out_without_spinning():
    with Endpoint() as rx:
        t0, c0 = time.monotonic(), time.process_time()
        assert rx.poll(0.2) == []
        wall, cpu = time.monotonic() - t0, time.process_time() - c0
        assert 0.19 <= wall < 0.5
        assert cpu < 0.05, f"poll used {cpu:.3f} s of CPU in {wall:.3f} s: busy waiting"


def test_allow_list_counts_foreign():
    with Endpoint() as friend, Endpoint() as stranger, Endpoint(allow=[friend.address]) as rx:
        friend.send(CommandMsg(0, 1, 0.0, 0.0), rx.address)
        stranger.send(CommandMsg(0, 1, 0.0, 0.0), rx.address)
        friend.send(CommandMsg(0, 2, 0.0, 0.0), rx.address)
        got = _drain(rx, 2)
        assert [d.message.tick for d in got] == [1, 2]
        assert rx.counters["foreign"] == 1 and rx.dropped() == 1
    with Endpoint() as a, Endpoint(allow=["127.0.0.1"]) as rx:  # host only: any port
        a.send(CommandMsg(0, 1, 0.0, 0.0), rx.address)
        assert len(_drain(rx, 1)) == 1


def test_mocap_and_project_datagrams_on_one_port():
    with Endpoint() as tx, Endpoint(accept_mocap=True, n_trackables=2, n_robots=2) as rx:
        tx.send(encode_mocap(np.array([[1.0, 2.0, 0.3], [np.nan] * 3]), 5, 1), rx.address)
        tx.send(SensorMsg(1, 5, 0.05, 10, 12, (0.1,)), rx.address)
        tx.send(SensorMsg(2, 5, 0.05, 10, 12), rx.address)  # robot 2 of a 2-robot run
        tx.send(encode_mocap(np.zeros((3, 3)), 5, 1), rx.address)  # 3 trackables
        got = _drain(rx, 2)
        deadline = time.monotonic() + 30  # until all four were read, however busy the machine
        while rx.counters["received"] < 4 and time.monotonic() < deadline:
            got += rx.poll(0.1)
        assert got[0].message.frame == 5 and got[0].seq is None
        assert got[1].message.robot_index == 1 and len(got) == 2
        assert rx.counters["value"] == 1 and rx.counters["mocap"] == 1


def test_close_is_idempotent_and_closed_endpoint_is_inert():
    ep = Endpoint()
    ep.close()
    ep.close()
    assert ep.closed and ep.recv_all() == [] and ep.poll(0.01) == []
    with pytest.raises(RuntimeError, match="send on a closed endpoint"):
        ep.send(b"x", ("127.0.0.1", 9))


def test_send_error_is_counted_not_raised():
    with Endpoint() as tx:
        assert not tx.send(b"\0" * 70000, ("127.0.0.1", tx.port))  # larger than any UDP datagram
        assert tx.counters["send_errors"] == 1


def test_endpoints_json_round_trip(tmp_path):
    infos = [EndpointInfo(Role.SIM, None, "127.0.0.1", 40000), EndpointInfo(Role.AGENT, 0, "127.0.0.1", 40001)]
    write_endpoints(tmp_path / "endpoints.json", infos)
    assert read_endpoints(tmp_path / "endpoints.json") == infos
    with pytest.raises(ValueError, match="robot_id must be set for agents only"):
        EndpointInfo(Role.AGENT, None, "127.0.0.1", 1)
    (tmp_path / "bad.json").write_text(f'{{"protocol_version": {PROTOCOL_VERSION}, "endpoints": [{{"role": "x"}}]}}')
    with pytest.raises(ValueError, match=r"endpoints\[0\]"):
        read_endpoints(tmp_path / "bad.json")


# ------------------------------------------------------------------ fuzz


def _valid_packets(rng: np.random.Generator) -> list[bytes]:
    return [
        CommandMsg(1, 3, 0.25, -0.5).encode(seq=1),
        SensorMsg(0, 9, 0.09, 100, 101, tuple(rng.normal(size=10))).encode(seq=2),
        StateMsg(2, 1.0, 1.0, 2.0, 0.5, COV).encode(seq=3),
        TelemetryMsg(0, 1, 0.01, 1, 2, 3, COV, math.nan, math.nan, math.nan, 0.0, 0.0).encode(),
        TruthMsg(4, 0.04, rng.normal(size=(3, 3))).encode(),
        encode_mocap(rng.normal(size=(3, 3)), 17, 2),
    ]


def _mutants(rng: np.random.Generator, valid: list[bytes], n: int) -> list[bytes]:
    """n hostile datagrams: random bytes, truncations, bit flips, wrong magic/version, NaN/inf."""
    out = []
    for i in range(n):
        base = bytearray(valid[rng.integers(len(valid))])
        k = i % 7
        if k == 0:
            out.append(rng.bytes(int(rng.integers(0, 300))))
        elif k == 1:
            out.append(bytes(base[: int(rng.integers(0, len(base)))]))
        elif k == 2:
            for _ in range(int(rng.integers(1, 4))):
                j = int(rng.integers(len(base)))
                base[j] ^= 1 << int(rng.integers(8))
            out.append(bytes(base))
        elif k == 3:
            base[:4] = rng.bytes(4)
            out.append(bytes(base))
        elif k == 4:
            struct.pack_into("<H", base, 4, int(rng.integers(2, 65536)) if base[:4] == b"TBED" else 0)
            out.append(bytes(base))
        elif k == 5 and len(base) >= 20:
            j = int(rng.integers(12, len(base) - 7))
            struct.pack_into("<d", base, j, [math.nan, math.inf, -math.inf][i % 3])
            out.append(bytes(base))
        else:
            out.append(bytes(base) + rng.bytes(int(rng.integers(1, 9))))
    return out


def test_fuzz_decoder_never_raises_anything_but_protocol_errors():
    rng = np.random.default_rng(1234)
    valid = _valid_packets(rng)
    kinds = dict.fromkeys(ERROR_KINDS, 0)
    ok = 0
    for i, data in enumerate(_mutants(rng, valid, 30000)):
        try:
            decode_datagram(data, accept_mocap=i % 2 == 0, n_robots=3, n_trackables=3 if i % 4 else None)
            ok += 1  # a bit flip in a float or a seq can leave a valid datagram
        except ProtocolError as e:
            kinds[e.kind] += 1
    assert sum(kinds.values()) + ok == 30000
    assert all(kinds[k] > 0 for k in ERROR_KINDS), kinds
    for data in valid:
        decode_datagram(data, accept_mocap=True)


def test_fuzz_live_endpoint_over_loopback():
    rng = np.random.default_rng(99)
    valid = _valid_packets(rng)
    hostile = _mutants(rng, valid, 12000)
    marker_every = 10
    t0 = time.monotonic()
    with Endpoint() as tx, Endpoint() as stranger, Endpoint(accept_mocap=True, allow=[tx.address]) as rx:
        sent_markers = 0
        got = []
        for i, data in enumerate(hostile):
            tx.send(data, rx.address)
            if i % marker_every == 0:  # a known-good datagram interleaved
                tx.send(CommandMsg(0, sent_markers, 0.1, 0.0), rx.address)
                sent_markers += 1
                stranger.send(CommandMsg(0, 0, 0.1, 0.0), rx.address)  # foreign
            if i % 500 == 0:
                got += rx.recv_all()  # keep the kernel buffer from overflowing
        deadline = time.monotonic() + 3.0
        while rx.counters["received"] < tx.counters["sent"] + stranger.counters["sent"] and time.monotonic() < deadline:
            got += rx.poll(0.05)
        got += rx.recv_all()
        c = rx.counters
        assert tx.counters["send_errors"] == 0
        assert c["received"] == tx.counters["sent"] + stranger.counters["sent"], c  # nothing lost on loopback
        assert c["received"] == c["accepted"] + c["foreign"] + sum(c[k] for k in ERROR_KINDS) == len(got) + rx.dropped()
        assert c["foreign"] == stranger.counters["sent"]
        markers = [d.message.tick for d in got if isinstance(d.message, CommandMsg) and d.message.v_mps == 0.1
                   and d.message.robot_index == 0 and d.addr == tx.address]
        assert markers == list(range(sent_markers))
        # every hostile datagram the decoder accepts (harmless mutants) is what the endpoint accepted
        expected_ok = 0
        for data in hostile:
            try:
                decode_datagram(data, accept_mocap=True)
                expected_ok += 1
            except ProtocolError:
                pass
        assert c["accepted"] == expected_ok + sent_markers
    assert time.monotonic() - t0 < 10.0
