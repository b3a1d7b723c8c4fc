"""docs/protocol.md section 5.1 (who may send what) and the socket layer's order of rules, over
real loopback sockets where a socket is involved."""

from __future__ import annotations

import time

import numpy as np
import pytest

from testbed.protocol import (
    NO_ROBOT,
    BeaconsMsg,
    CommandMsg,
    GoalMsg,
    HelloMsg,
    MeasurementMsg,
    Role,
    SensorMsg,
    ShutdownMsg,
    ShutdownReason,
    SlamEstimateMsg,
    StartMsg,
    ClockMode,
    StateMsg,
    TickDoneMsg,
    TruthMsg,
    encode_mocap,
)
from testbed.protocol.acceptance import ACCEPTS, Peer, refusal
from testbed.protocol.signing import Signer, Signing
from testbed.transport import Endpoint
from testbed.transport.udp import DROP_KINDS

SIM, MOCAP, REC = Peer(Role.SIM), Peer(Role.MOCAP), Peer(Role.RECORDER)
A0, A1, A2 = Peer(Role.AGENT, 0), Peer(Role.AGENT, 1), Peer(Role.AGENT, 2)
COV = (0.01, 0.0, 0.0, 0.01, 0.0, 0.001)
START = StartMsg(7, ClockMode.LOCKSTEP, 3, 0, 0.0, 100.0, 1000.0, 100.0, 1.0)


def state(i):
    return StateMsg(i, 1.0, 0.0, 0.0, 0.0, COV, False, False)


def slam_estimate(i):
    return SlamEstimateMsg(i, 5, 0.05, 0, (), (1.0, 1.0, 0.0), (1e-4, 0.0, 0.0, 1e-4, 0.0, 1e-5))


def mocap(receiver):
    from testbed.protocol import decode_mocap
    return decode_mocap(encode_mocap(np.zeros((3, 3)) + 0.5, 1, receiver))


# (receiver, sender, message, allowed?) — one row per rule of the table, and its breach.
CASES = [
    (SIM, A1, CommandMsg(1, 5, 0.1, 0.0), True),
    (SIM, A1, CommandMsg(2, 5, 0.1, 0.0), False),          # own index only
    (SIM, MOCAP, CommandMsg(1, 5, 0.1, 0.0), False),
    (SIM, MOCAP, TickDoneMsg(Role.MOCAP, NO_ROBOT, 4), True),
    (SIM, MOCAP, TickDoneMsg(Role.RECORDER, NO_ROBOT, 4), False),  # role field = sender's role
    (SIM, A1, TickDoneMsg(Role.AGENT, 1, 4), False),
    (SIM, A1, HelloMsg(Role.AGENT, 1, 0), True),
    (SIM, A1, HelloMsg(Role.AGENT, 2, 0), False),
    (SIM, A1, ShutdownMsg(ShutdownReason.ERROR, 3), True),
    (SIM, SIM, ShutdownMsg(ShutdownReason.ERROR, 3), False),
    (A1, SIM, SensorMsg(1, 5, 0.05, 0, 0, ()), True),
    (A1, SIM, SensorMsg(2, 5, 0.05, 0, 0, ()), False),     # another robot's SENSOR
    (A1, A2, SensorMsg(1, 5, 0.05, 0, 0, ()), False),
    (A1, SIM, START, True),
    (A1, A2, START, False),
    (A1, A2, ShutdownMsg(ShutdownReason.END_OF_RUN, 3), False),
    (MOCAP, A2, ShutdownMsg(ShutdownReason.END_OF_RUN, 3), False),
    (A1, A2, state(2), True),
    (A1, A2, state(0), False),                              # a STATE about someone else
    (A1, A1, state(1), False),                              # about itself
    (A1, A0, GoalMsg(1, 1.0, 1.0, 1.0), True),              # A0 is the fusion centre below
    (A1, A2, GoalMsg(1, 1.0, 1.0, 1.0), False),
    (A1, A0, GoalMsg(2, 1.0, 1.0, 1.0), False),
    (A1, SIM, MeasurementMsg(1, 2, 5, 0.5, 1.0, None), True),
    (A0, SIM, MeasurementMsg(1, 2, 5, 0.5, 1.0, None), True),    # the fusion centre takes every sensor's
    (A2, SIM, MeasurementMsg(1, 2, 5, 0.5, 1.0, None), False),
    (A1, MOCAP, mocap(1), True),
    (A1, MOCAP, mocap(2), False),
    (A1, A2, mocap(1), False),
    (MOCAP, SIM, TruthMsg(3, 0.03, ((1.0, 1.0, 0.0),) * 3), True),
    (MOCAP, A1, TruthMsg(3, 0.03, ((1.0, 1.0, 0.0),) * 3), False),
    (A1, SIM, TruthMsg(3, 0.03, ((1.0, 1.0, 0.0),) * 3), False),  # an agent takes no TRUTH
    (A1, A2, CommandMsg(2, 5, 0.1, 0.0), False),                 # nor a COMMAND
    (REC, A1, state(1), False),
    (A1, SIM, BeaconsMsg(1, 5, 0.05, ((0, 1.0, 0.2),)), True),     # the SLAM robot's beacons
    (A1, SIM, BeaconsMsg(2, 5, 0.05, ((0, 1.0, 0.2),)), False),    # another robot's
    (A1, A2, BeaconsMsg(1, 5, 0.05, ((0, 1.0, 0.2),)), False),     # only the simulator measures
    (REC, A1, slam_estimate(1), True),
    (REC, A1, slam_estimate(2), False),                            # own index only
    (REC, SIM, slam_estimate(1), False),
    (SIM, A1, slam_estimate(1), False),                            # the simulator takes none
    (A2, A1, slam_estimate(1), False),
]


@pytest.mark.parametrize("receiver, sender, msg, ok", CASES, ids=[f"{c[0]}<-{c[1]}:{type(c[2]).__name__}:{c[3]}" for c in CASES])
def test_each_process_takes_each_message_only_from_whom_the_table_says(receiver, sender, msg, ok):
    why = refusal(receiver, sender, msg, fusion_index=0, sender_port=40000)
    assert (why is None) == ok, why


def test_a_hello_listen_port_is_zero_or_the_port_it_was_sent_from():
    assert refusal(SIM, A1, HelloMsg(Role.AGENT, 1, 40000), sender_port=40000) is None
    assert "listen port" in refusal(SIM, A1, HelloMsg(Role.AGENT, 1, 40001), sender_port=40000)


def test_the_table_covers_every_receiver_role():
    assert set(ACCEPTS) == set(Role)


# ---------------------------------------------------------------- the socket layer


def _drain(ep, want, timeout_s=10.0):
    got, deadline = [], time.monotonic() + timeout_s
    while ep.counters["received"] < want and time.monotonic() < deadline:
        got += ep.poll(0.05)
    return got + ep.recv_all()


class _Run:
    """A simulator endpoint and two agent endpoints of one run, with endpoints.json's peers."""

    def __init__(self, signing=None, sim_host="127.0.0.1"):
        self.a1 = Endpoint(me=A1, peers={}, signing=signing) if signing else Endpoint()
        self.a2 = Endpoint(me=A2, peers={}, signing=signing) if signing else Endpoint()
        self.peers = {self.a1.address: A1, self.a2.address: A2}
        self.sim = Endpoint(sim_host, me=SIM, peers=self.peers, n_robots=3, signing=signing)

    def close(self):
        for e in (self.a1, self.a2, self.sim):
            e.close()


def test_a_run_endpoint_drops_what_its_sender_may_not_send_as_role_and_takes_the_rest():
    run = _Run()
    try:
        run.a1.send(CommandMsg(1, 5, 0.1, 0.0), run.sim.address)
        run.a1.send(CommandMsg(2, 5, 9.9, 0.0), run.sim.address)  # robot 1's agent driving robot 2
        run.a2.send(state(2), run.sim.address)                     # nothing the simulator takes
        got = _drain(run.sim, 3)
        assert [d.message for d in got] == [CommandMsg(1, 5, 0.1, 0.0)] and got[0].sender == A1
        c = run.sim.counters
        assert c["role"] == 2 and c["accepted"] == 1
    finally:
        run.close()


def test_a_datagram_replayed_from_earlier_in_the_run_is_dropped_by_its_seq():
    run = _Run()
    try:
        first = CommandMsg(1, 5, 0.1, 0.0).encode(10)
        run.a1.send(first, run.sim.address)
        run.a1.send(CommandMsg(1, 6, 0.1, 0.0).encode(11), run.sim.address)
        run.a1.send(first, run.sim.address)                                   # replayed
        run.a1.send(CommandMsg(1, 7, 0.1, 0.0).encode(11), run.sim.address)   # same seq: not newer
        got = _drain(run.sim, 4)
        assert [d.message.tick for d in got] == [5, 6]
        assert run.sim.counters["replay"] == 2
    finally:
        run.close()


def test_a_hello_restarts_the_seq_count_of_a_restarted_sender():
    run = _Run()
    try:
        run.a1.send(CommandMsg(1, 5, 0.1, 0.0).encode(1000), run.sim.address)
        run.a1.send(HelloMsg(Role.AGENT, 1, 0).encode(0), run.sim.address)     # restarted: seq from 0
        run.a1.send(CommandMsg(1, 6, 0.1, 0.0).encode(1), run.sim.address)
        got = _drain(run.sim, 3)
        assert [type(d.message).__name__ for d in got] == ["CommandMsg", "HelloMsg", "CommandMsg"]
    finally:
        run.close()


def test_accepted_means_used_a_discarded_message_moves_to_its_kind():
    run = _Run()
    try:
        run.a1.send(CommandMsg(1, 5, 0.1, 0.0), run.sim.address)
        _drain(run.sim, 1)
        run.sim.discard()
        c = run.sim.counters
        assert c["accepted"] == 0 and c["unused"] == 1
        assert c["received"] == c["accepted"] + sum(c[k] for k in DROP_KINDS)
        with pytest.raises(ValueError, match="not one of"):
            run.sim.discard("whatever")
    finally:
        run.close()


def test_a_peer_bound_to_every_interface_is_matched_on_its_port():
    with Endpoint("0.0.0.0") as tx:
        with Endpoint(me=SIM, peers={("0.0.0.0", tx.port): A1}) as rx:
            tx.send(CommandMsg(1, 5, 0.1, 0.0), ("127.0.0.1", rx.port))
            got = _drain(rx, 1)
            assert got and got[0].sender == A1


def test_with_signing_the_address_is_not_enough():
    key = bytes(range(32))
    run = _Run(signing=Signing(key, 7))
    try:
        run.a1.send(CommandMsg(1, 5, 0.1, 0.0), run.sim.address)                        # signed: taken
        run.a1.send(CommandMsg(1, 6, 0.1, 0.0).encode(50), run.sim.address, sign=False)  # right address, unsigned
        wrong_key = Signer(b"x" * 32, Role.AGENT, 1, 7).sign(CommandMsg(1, 7, 0.1, 0.0).encode(60), project=True)
        run.a1.send(wrong_key, run.sim.address, sign=False)                             # right address, wrong key
        got = _drain(run.sim, 3)
        assert [d.message.tick for d in got] == [5]
        c = run.sim.counters
        assert (c["unsigned"], c["signature"], c["accepted"]) == (1, 1, 1)
    finally:
        run.close()


def test_with_signing_a_datagram_signed_as_one_process_from_anothers_address_is_role():
    key = bytes(range(32))
    run = _Run(signing=Signing(key, 7))
    try:
        as_agent1 = Signer(key, Role.AGENT, 1, 7).sign(CommandMsg(1, 5, 0.1, 0.0).encode(5), project=True)
        run.a2.send(as_agent1, run.sim.address, sign=False)
        _drain(run.sim, 1)
        assert run.sim.counters["role"] == 1 and run.sim.counters["accepted"] == 0
    finally:
        run.close()


def _flip_last(data: bytes) -> bytes:
    # Flipped, not zeroed: the tag covers a timestamp, so its last byte is 0 one run in 256.
    return data[:-1] + bytes([data[-1] ^ 0xFF])


def _first_kind(rx, tx, data):
    before = rx.counters
    tx.send(data, rx.address, sign=False)
    deadline = time.monotonic() + 10
    while rx.counters["received"] == before["received"] and time.monotonic() < deadline:
        rx.poll(0.05)
    after = rx.counters
    changed = [k for k in after if after[k] != before[k] and k != "received"]
    assert len(changed) == 1, changed
    return changed[0]


def test_a_datagram_breaking_two_rules_is_counted_under_the_first_in_section_5s_order():
    key = bytes(range(32))
    cmd = CommandMsg(1, 5, 0.1, 0.0).encode(1)
    sign = Signer(key, Role.AGENT, 1, 7).sign
    with Endpoint() as stranger, Endpoint(me=A1, peers={}) as tx, Endpoint(me=A2, peers={}) as other:
        with Endpoint(me=SIM, peers={tx.address: A1, other.address: A2}, n_robots=2, signing=Signing(key, 7)) as rx:
            wrong_version = cmd[:4] + b"\x07\x00" + cmd[6:]
            cases = [
                (stranger, b"junk", "foreign"),                                   # 1 before everything
                (tx, b"TBEX" + wrong_version[4:-3], "magic"),                     # 2 before length
                (tx, cmd[:10], "length"),                                         # 3
                (tx, wrong_version[:-3], "version"),                              # 4 before the type's length
                (tx, cmd[:6] + b"\x63" + cmd[7:], "type"),                        # 5
                (tx, cmd[:7] + b"\x02" + cmd[8:-1], "value"),                     # 6 (flags) before length
                (tx, cmd[:-1], "unsigned"),                                       # 7 before the type's length
                (tx, _flip_last(sign(cmd[:-1], project=True)), "signature"),      # 7
                (tx, sign(cmd[:-1], project=True), "length"),                     # 8
                (tx, sign(CommandMsg(1, 5, 0.1, 0.0).encode(2)[:-1] + b"\x09", project=True), "value"),  # 11
                (tx, sign(StateMsg(1, 1.0, 0, 0, 0, COV).encode(3), project=True), "role"),            # 14
                (other, sign(CommandMsg(1, 5, 0.1, 0.0).encode(4), project=True), "role"),  # signed as A1, sent by A2
                # seq 3 again: the role-refused one above moved no count (5.2), so this one is taken...
                (tx, sign(CommandMsg(1, 5, 0.1, 0.0).encode(3), project=True), "accepted"),
                (tx, sign(CommandMsg(1, 5, 0.1, 0.0).encode(3), project=True), "replay"),   # 13: ...and this replays it
            ]
            for i, (src, data, kind) in enumerate(cases):
                assert _first_kind(rx, src, data) == kind, (i, kind)
            assert _first_kind(rx, tx, sign(CommandMsg(1, 6, 0.1, 0.0).encode(9), project=True)) == "accepted"
