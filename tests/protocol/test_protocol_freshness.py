"""docs/protocol.md 5.2 and 9: sequence and frame numbers must be fresh, a replayed HELLO reopens
nothing, one forged far-future number locks nobody out, and another version's datagrams are
counted with the version they speak. The pure rules, then the same through real UDP sockets."""

from __future__ import annotations

import struct
import time

import numpy as np
import pytest

from testbed.mocap.packet import encode as encode_mocap
from testbed.natnet.bridge import RESTART_FRAMES, BodyMap, Bridge, BridgeConfig
from testbed.natnet.packets import Frame
from testbed.protocol import PROTOCOL_VERSION, CommandMsg, HelloMsg, Role
from testbed.protocol.acceptance import Peer
from testbed.protocol.freshness import SEQ_WINDOW, FrameRule, SequenceRule
from testbed.run_warnings import run_warnings
from testbed.transport import Endpoint

SRC = ("127.0.0.1", 1)


def _take(rule, *args):
    verdict = rule.judge(SRC, *args)
    if verdict is not None:
        rule.take(verdict)
    return verdict is not None


def test_one_far_future_seq_does_not_lock_the_real_sender_out():
    rule = SequenceRule()
    assert all(_take(rule, s) for s in range(10))
    assert _take(rule, 9 + SEQ_WINDOW - 1)          # a forgery: taken (nothing tells it apart) ...
    assert _take(rule, 10) and _take(rule, 11)       # ... but the sender's next ones are taken too
    assert not _take(rule, 9 + SEQ_WINDOW - 1)       # and the forgery is not taken again
    assert not _take(rule, 11 + SEQ_WINDOW)          # a jump no sender makes: refused outright
    assert _take(rule, 12)


@pytest.mark.parametrize("seed", range(5))
def test_a_real_datagram_is_never_taken_twice_and_a_lone_forgery_costs_the_sender_nothing(seed):
    # The real sender's stream with replays of it and lone forgeries (never two in a row: a
    # consistent run of forgeries is what signing is for) mixed in, far more than a run sees.
    rng = np.random.default_rng(seed)
    rule, real_taken, real, forged_last = SequenceRule(), [0], 0, False
    assert _take(rule, 0)
    for _ in range(5000):
        u = rng.random()
        if u < 0.6 or forged_last:
            real += int(rng.integers(1, 40))
            assert _take(rule, real % 2**32), real
            real_taken.append(real % 2**32)
            forged_last = False
        elif u < 0.9:
            assert not _take(rule, real_taken[int(rng.integers(len(real_taken)))])  # a replay
        else:
            s = real + int(rng.integers(1, SEQ_WINDOW)) if rng.random() < 0.5 else int(rng.integers(2**32))
            forged_last = _take(rule, s % 2**32)


def test_a_forgery_replayed_after_the_step_back_is_not_taken_again():
    rule = SequenceRule()
    assert _take(rule, 0) and _take(rule, 1)
    for k in range(2, 40):
        assert _take(rule, 1000 * k) and _take(rule, k)  # a forgery, then the sender's next one
    assert not any(_take(rule, 1000 * k) for k in range(2, 40))


def test_frames_are_never_taken_twice_either():
    rule = FrameRule()
    assert all(_take(rule, f) for f in range(1, 50))
    assert _take(rule, 10**6) and _take(rule, 50)   # a far-future frame, then the real next one
    assert not _take(rule, 10**6) and not _take(rule, 50) and _take(rule, 51)


def test_a_hello_of_a_new_session_restarts_the_count_and_a_replayed_one_reopens_nothing():
    rule = SequenceRule()
    assert _take(rule, 0, 0xAAAA) and all(_take(rule, s) for s in range(1, 50))
    assert not _take(rule, 0, 0xAAAA)     # the first HELLO again: its session is known, seq 0 is old
    assert not _take(rule, 7)             # so the old flow stays closed
    assert _take(rule, 0, 0xBBBB)         # a restarted process: a new session, seq from 0 again
    assert _take(rule, 1) and not _take(rule, 0, 0xAAAA) and not _take(rule, 1)


def test_frames_must_be_newer_and_one_far_future_frame_is_undone_by_the_next_real_one():
    rule = FrameRule()
    assert all(_take(rule, f) for f in range(1, 200))
    assert not any(_take(rule, f) for f in (150, 151, 199))  # captured earlier, replayed
    assert _take(rule, 2**24 - 1) and _take(rule, 200) and _take(rule, 201)
    assert not _take(rule, 200)


# ---------------------------------------------------------------------- through sockets

SIM, A0, MOCAP = Peer(Role.SIM), Peer(Role.AGENT, 0), Peer(Role.MOCAP)


def _drain(rx, want_received, timeout_s=10.0):
    deadline = time.monotonic() + timeout_s
    got = []
    while rx.counters["received"] < want_received and time.monotonic() < deadline:
        got += rx.poll(0.05)
    got += rx.recv_all()
    return got


def test_thesis_packets_replayed_from_the_mocaps_address_are_dropped_as_replay():
    with Endpoint(me=MOCAP, peers={}) as mocap:
        with Endpoint(me=A0, peers={mocap.address: MOCAP}, accept_mocap=True, n_trackables=2) as agent:
            poses = np.array([[1.0, 1.0, 0.5], [2.0, 2.0, 0.0]])
            packets = [encode_mocap(poses + 0.01 * f, f, 0) for f in range(1, 21)]
            for p in packets:
                mocap.send(p, agent.address, sign=False)
            for p in packets[5:15]:  # captured, played back from the same address
                mocap.send(p, agent.address, sign=False)
            got = _drain(agent, 30)
            assert [d.message.frame for d in got] == list(range(1, 21))
            assert agent.counters["replay"] == 10


def test_a_replayed_hello_does_not_reopen_the_senders_old_sequence_numbers():
    with Endpoint(me=A0, peers={}) as tx:
        with Endpoint(me=SIM, peers={tx.address: A0}, n_robots=1) as sim:
            hello = HelloMsg(Role.AGENT, 0, tx.port, 0x1234).encode(0)
            old = [CommandMsg(0, k, 0.1, 0.0).encode(k) for k in range(1, 6)]
            for data in (hello, *old):
                tx.send(data, sim.address, sign=False)
            assert len(_drain(sim, 6)) == 6
            for data in (hello, *old):  # all of it again, the HELLO first
                tx.send(data, sim.address, sign=False)
            assert _drain(sim, 12) == [] and sim.counters["replay"] == 6
            # A restarted agent (a new session, seq from 0) is taken: the documented re-join.
            for k, data in enumerate((HelloMsg(Role.AGENT, 0, tx.port, 0x5678).encode(0),
                                      CommandMsg(0, 9, 0.1, 0.0).encode(1))):
                tx.send(data, sim.address, sign=False)
            assert len(_drain(sim, 14)) == 2


def test_one_forged_far_future_command_does_not_lock_the_real_agent_out():
    with Endpoint(me=A0, peers={}) as tx:
        with Endpoint(me=SIM, peers={tx.address: A0}, n_robots=1) as sim:
            for k in range(5):
                tx.send(CommandMsg(0, k, 0.1, 0.0).encode(k), sim.address, sign=False)
            tx.send(CommandMsg(0, 99, 0.5, 0.0).encode(2**24 - 10), sim.address, sign=False)  # forged, same address
            for k in range(5, 10):
                tx.send(CommandMsg(0, k, 0.1, 0.0).encode(k), sim.address, sign=False)
            got = _drain(sim, 11)
            assert [d.message.tick for d in got] == [0, 1, 2, 3, 4, 99, 5, 6, 7, 8, 9]
            assert sim.counters["replay"] == 0


def test_another_versions_datagram_is_counted_with_the_version_and_the_warning_names_both():
    with Endpoint(me=A0, peers={}) as tx:
        with Endpoint(me=SIM, peers={tx.address: A0}, n_robots=1) as sim:
            data = CommandMsg(0, 1, 0.1, 0.0).encode(0)
            old = data[:4] + struct.pack("<H", PROTOCOL_VERSION - 1) + data[6:]
            for _ in range(3):
                tx.send(old, sim.address, sign=False)
            _drain(sim, 3)
            assert sim.counters["version"] == 3 and sim.other_versions == {PROTOCOL_VERSION - 1: 3}
    warnings = run_warnings({"other_protocol_versions": {"sim": {str(PROTOCOL_VERSION - 1): 3}}})
    assert warnings == [f"sim: 3 datagrams of protocol version {PROTOCOL_VERSION - 1} dropped (kind version): their "
                        f"sender speaks version {PROTOCOL_VERSION - 1}, this run version {PROTOCOL_VERSION} "
                        f"(docs/protocol.md, section Versions)"]


@pytest.mark.parametrize("back", [1, 2, 999, 5000])
def test_the_bridge_keeps_frame_numbers_increasing_when_motive_restarts(back):
    bridge = Bridge(BridgeConfig((BodyMap(0, name="r1"),)))

    def number(n):
        return int(struct.unpack("<f", bridge.packets(Frame(frame=n, bodies=(), timestamp_s=0.0))[0][-8:-4])[0])

    assert [number(n) for n in (5000, 5001, 5002)] == [5000, 5001, 5002]
    if back > RESTART_FRAMES:  # Motive restarted: the packets' numbers go on from where they were
        assert [number(n) for n in (5002 - back, 5003 - back)] == [5003, 5004] and bridge.restarts == 1
    else:  # a datagram overtaken on the network: passed on as it is (the agents drop it, 5.2)
        assert number(5002 - back) == 5002 - back and number(5003) == 5003 and bridge.restarts == 0
