"""Signed datagrams (docs/protocol.md section 3.1), each test named for the rule it checks.

The outside-program side is written here from the document alone (hmac, hashlib, struct), not
with testbed.protocol.signing, so the document and the code are held to each other.
"""

from __future__ import annotations

import hashlib
import hmac
import struct

import numpy as np
import pytest

from testbed.protocol import NO_ROBOT, CommandMsg, Role, ShutdownMsg, ShutdownReason, decode, encode_mocap
from testbed.protocol.errors import FieldValueError
from testbed.protocol.signing import (
    ReplayError,
    SignatureError,
    Signer,
    Signing,
    UnsignedError,
    Verifier,
    parse_key,
)

from test_protocol_doc import EXAMPLE_SEQ, _doc_examples

KEY = bytes(range(32))
RUN = 7
T0_US = 1_700_000_000_000_000


def doc_sign(data: bytes, role: int, robot: int, run_id: int, ts_us: int, key: bytes = KEY, project: bool = True) -> bytes:
    """Section 3.1, as an outside program reads it."""
    if project:
        data = data[:7] + bytes([data[7] | 0x01]) + data[8:]
    body = data + struct.pack("<BHIQ", role, robot, run_id, ts_us)
    return body + hmac.new(key, body, hashlib.sha256).digest()[:16]


def clock(t_us: int):
    now = [t_us]
    return now, (lambda: now[0])


def test_the_documented_signed_example_is_what_the_document_describes_and_the_signer_makes():
    doc = _doc_examples()["SHUTDOWN_SIGNED"]
    plain = ShutdownMsg(ShutdownReason.END_OF_RUN, 1000).encode(EXAMPLE_SEQ)
    assert doc == doc_sign(plain, Role.SIM, NO_ROBOT, RUN, T0_US)
    assert doc == Signer(KEY, Role.SIM, NO_ROBOT, RUN, clock_us=lambda: T0_US).sign(plain, project=True)
    assert len(doc) == len(plain) + 31 and doc[7] == 0x01


def test_a_datagram_signed_from_the_document_is_accepted_and_restored():
    plain = CommandMsg(1, 250, 0.25, -0.5).encode(3)
    _, now = clock(T0_US)
    out, who = Verifier(KEY, RUN, clock_us=now).check(doc_sign(plain, Role.AGENT, 1, RUN, T0_US), project=True)
    assert out == plain and decode(out) == CommandMsg(1, 250, 0.25, -0.5)
    assert (who.role, who.robot_index, who.timestamp_us) == (Role.AGENT, 1, T0_US)


def test_an_unsigned_datagram_is_dropped_as_unsigned():
    _, now = clock(T0_US)
    with pytest.raises(UnsignedError):
        Verifier(KEY, RUN, clock_us=now).check(CommandMsg(1, 2, 0.0, 0.0).encode(0), project=True)


@pytest.mark.parametrize("where", [0, 12, 20, 39, 40, 41, 47, 60, 70])
def test_any_byte_changed_fails_the_signature(where):
    signed = bytearray(doc_sign(CommandMsg(1, 2, 0.1, 0.0).encode(0), Role.AGENT, 1, RUN, T0_US))
    signed[where] ^= 0x10
    _, now = clock(T0_US)
    with pytest.raises(SignatureError):
        Verifier(KEY, RUN, clock_us=now).check(bytes(signed), project=True)


def test_another_key_fails_the_signature():
    signed = doc_sign(CommandMsg(1, 2, 0.1, 0.0).encode(0), Role.AGENT, 1, RUN, T0_US, key=b"k" * 32)
    _, now = clock(T0_US)
    with pytest.raises(SignatureError):
        Verifier(KEY, RUN, clock_us=now).check(signed, project=True)


def test_the_same_datagram_twice_is_a_replay():
    signed = doc_sign(CommandMsg(1, 2, 0.1, 0.0).encode(0), Role.AGENT, 1, RUN, T0_US)
    _, now = clock(T0_US)
    v = Verifier(KEY, RUN, clock_us=now)
    v.check(signed, project=True)
    with pytest.raises(ReplayError, match="not newer"):
        v.check(signed, project=True)


def test_a_timestamp_must_grow_per_sender_not_across_senders():
    _, now = clock(T0_US)
    v = Verifier(KEY, RUN, clock_us=now)
    msg = CommandMsg(1, 2, 0.1, 0.0).encode(0)
    v.check(doc_sign(msg, Role.AGENT, 1, RUN, T0_US + 10), project=True)
    v.check(doc_sign(CommandMsg(2, 2, 0.1, 0.0).encode(0), Role.AGENT, 2, RUN, T0_US + 5), project=True)  # another stream
    with pytest.raises(ReplayError):
        v.check(doc_sign(msg, Role.AGENT, 1, RUN, T0_US + 9), project=True)  # older, same stream
    v.check(doc_sign(msg, Role.AGENT, 1, RUN, T0_US + 11), project=True)


def test_a_datagram_of_another_run_is_a_replay():
    _, now = clock(T0_US)
    with pytest.raises(ReplayError, match="run 8"):
        Verifier(KEY, RUN, clock_us=now).check(doc_sign(CommandMsg(1, 2, 0.1, 0.0).encode(0), Role.AGENT, 1, 8, T0_US),
                                               project=True)


def test_a_new_senders_first_timestamp_may_be_at_most_the_window_old():
    t, now = clock(T0_US)
    v = Verifier(KEY, RUN, window_s=60.0, clock_us=now)
    old = doc_sign(CommandMsg(1, 2, 0.1, 0.0).encode(0), Role.AGENT, 1, RUN, T0_US - 61_000_000)
    with pytest.raises(ReplayError, match="60 s old"):
        v.check(old, project=True)
    v.check(doc_sign(CommandMsg(1, 2, 0.1, 0.0).encode(0), Role.AGENT, 1, RUN, T0_US - 59_000_000), project=True)


def test_only_a_datagram_that_passed_every_check_moves_the_replay_state():
    _, now = clock(T0_US)
    v = Verifier(KEY, RUN, clock_us=now)
    msg = CommandMsg(1, 2, 0.1, 0.0).encode(0)
    forged = bytearray(doc_sign(msg, Role.AGENT, 1, RUN, T0_US + 1000))
    forged[-1] ^= 1  # a forger's far-future timestamp with a bad tag
    with pytest.raises(SignatureError):
        v.check(bytes(forged), project=True)
    v.check(doc_sign(msg, Role.AGENT, 1, RUN, T0_US + 1), project=True)  # not locked out by it


def test_the_signer_never_repeats_or_goes_back_even_when_its_clock_does():
    t, now = clock(T0_US)
    s = Signer(KEY, Role.SIM, NO_ROBOT, RUN, clock_us=now)
    stamps = []
    for step in (0, 0, 0, -5_000_000, 10):
        t[0] += step
        data = s.sign(ShutdownMsg(ShutdownReason.END_OF_RUN, 1).encode(0), project=True)
        stamps.append(struct.unpack_from("<Q", data, len(data) - 31 + 7)[0])
    assert all(b > a for a, b in zip(stamps, stamps[1:])), stamps


def test_a_signed_thesis_packet_is_the_packet_then_the_trailer_and_a_plain_one_is_unsigned():
    pkt = encode_mocap(np.array([[1.0, -0.5, 0.3], [0.2, 0.4, 0.1]]), frame=7, receiver_id=1)
    signed = doc_sign(pkt, Role.MOCAP, NO_ROBOT, RUN, T0_US, project=False)
    assert len(signed) == 4 * (3 * 2 + 2) + 31 and len(signed) % 4 != 0
    _, now = clock(T0_US)
    v = Verifier(KEY, RUN, clock_us=now)
    assert v.check(signed, project=False)[0] == pkt
    with pytest.raises(UnsignedError):
        v.check(pkt, project=False)


def test_a_receiver_that_does_not_verify_rejects_a_signed_datagram():
    signed = doc_sign(CommandMsg(1, 2, 0.1, 0.0).encode(0), Role.AGENT, 1, RUN, T0_US)
    with pytest.raises(FieldValueError, match="reserved byte is 1"):
        decode(signed)


def test_keys_are_hex_of_at_least_16_bytes_and_never_printed():
    assert parse_key(KEY.hex() + "\n", "file") == KEY
    with pytest.raises(ValueError, match="at least 16 bytes"):
        parse_key("00ff", "file")
    with pytest.raises(ValueError, match="hexadecimal"):
        parse_key("xyz" * 20, "env TESTBED_SIGNING_KEY")
    assert KEY.hex() not in repr(Signing(KEY, RUN))
