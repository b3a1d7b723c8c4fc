"""Hostile datagrams for testing receivers: every way a datagram of this protocol can be wrong.

Used by the fuzz harness (``tools/fuzz_run.py``) and the tests; also useful to a lab that wants
to check its own outside program against bad traffic. Pure: a seeded generator in, bytes out.

Kinds (``KINDS``), in turn:
    random        random bytes, 0 to 300 of them
    truncated     a valid datagram cut short
    bitflip       a valid datagram with 1 to 3 bits flipped
    wrong_magic / wrong_version / wrong_type / flags   a header field changed
    absurd_count  a count field far beyond its maximum or the datagram's length
    nan_inf       a float field set to NaN, +inf or -inf
    forged        a well-formed message of any type (drive a robot away, end the run, start
                  another run, a teleporting TRUTH, a mocap packet 1e30 m out), unsigned
    forged_key    the same, signed with a key that is not the run's
    replayed      a datagram captured from the run, sent again as it was
"""

from __future__ import annotations

import math
import struct
from collections.abc import Iterator, Sequence

import numpy as np

from testbed.protocol.codec import (
    NO_ROBOT,
    PROTOCOL_VERSION,
    BeaconsMsg,
    ClockMode,
    CommandMsg,
    CoverageMapMsg,
    GoalMsg,
    HaltReason,
    HelloMsg,
    MeasurementMsg,
    Role,
    SensorMsg,
    ShutdownMsg,
    ShutdownReason,
    SlamEstimateMsg,
    StartMsg,
    StateMsg,
    TelemetryMsg,
    TickDoneMsg,
    TrackMsg,
    TruthMsg,
    encode_mocap,
)
from testbed.protocol.signing import Signer

KINDS = ("random", "truncated", "bitflip", "wrong_magic", "wrong_version", "wrong_type", "flags", "absurd_count",
         "nan_inf", "forged", "forged_key", "replayed")
_COV = (0.01, 0.0, 0.0, 0.01, 0.0, 0.001)


def forged_messages(rng: np.random.Generator, n_robots: int, tick: int = 0) -> list[bytes]:
    """Well-formed datagrams of every type and a thesis packet, each meant to do harm if taken."""
    r = int(rng.integers(n_robots))
    far = np.full((n_robots, 3), 1e30)
    far[:, 2] = 0.0
    msgs = [
        CommandMsg(r, tick, 2.0, 3.0), CommandMsg(r, tick + 1, -2.0, 0.0),
        SensorMsg(r, tick, tick / 100, 10**6, -(10**6), (5.0,) * 8),
        MeasurementMsg(r, (r + 1) % n_robots, tick, tick / 100, 0.01, 3.0),
        StateMsg(r, tick / 100, 100.0, -100.0, 1.0, _COV),
        TelemetryMsg(r, tick, tick / 100, 9.0, 9.0, 0.0, _COV, 9.0, 9.0, 0.0, 1.0, 1.0),
        TruthMsg(tick, tick / 100, np.tile([9.0, 9.0, 0.0], (n_robots, 1))),
        GoalMsg(r, tick / 100, 50.0, -50.0),
        CoverageMapMsg.from_levels(r, tick, tick / 100, 40.0, np.full((4, 4), 255, dtype=np.uint8)),
        TrackMsg(0, 1, tick, tick / 100, 9.0, 9.0, 0.0, 0.0, (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 1.0), 0.0),
        BeaconsMsg(r, tick, tick / 100, ((0, 0.01, 3.0), (1, 50.0, -3.0))),
        SlamEstimateMsg(r, tick, tick / 100, 0, (), (9.0, 9.0, 0.0), (1.0, 0.0, 0.0, 1.0, 0.0, 1.0), (3.0,)),
        HelloMsg(Role.AGENT, r, 1, int(rng.integers(2**32))), StartMsg(int(rng.integers(2**32)), ClockMode.REALTIME, n_robots, 0, 0.0, 1.0, 1.0, 1.0, 0.01),
        TickDoneMsg(Role.MOCAP, NO_ROBOT, tick + 5), ShutdownMsg(ShutdownReason.ERROR, tick),
        ShutdownMsg(ShutdownReason.END_OF_RUN, tick), CommandMsg(r, tick, 0.0, 0.0, halt_reason=HaltReason.ERROR),
    ]
    out = [m.encode(int(rng.integers(2**32))) for m in msgs]
    out.append(encode_mocap(far, tick, r))
    return out


def hostile_datagrams(rng: np.random.Generator, n: int, n_robots: int, captured: Sequence[bytes] = (),
                      tick: int = 0) -> Iterator[bytes]:
    """n hostile datagrams, the kinds in turn (``replayed`` only when ``captured`` is given)."""
    wrong = Signer(bytes(rng.integers(0, 256, 32, dtype=np.uint8)), Role.SIM, NO_ROBOT, int(rng.integers(2**32)))
    kinds = [k for k in KINDS if k != "replayed" or captured]
    valid = forged_messages(rng, n_robots, tick)
    for i in range(n):
        kind = kinds[i % len(kinds)]
        base = bytearray(valid[int(rng.integers(len(valid)))])
        project = base[:4] == b"TBED"
        if kind == "random":
            yield rng.bytes(int(rng.integers(0, 301)))
        elif kind == "truncated":
            yield bytes(base[: int(rng.integers(0, len(base)))])
        elif kind == "bitflip":
            for _ in range(int(rng.integers(1, 4))):
                j = int(rng.integers(len(base)))
                base[j] ^= 1 << int(rng.integers(8))
            yield bytes(base)
        elif kind == "wrong_magic":
            base[:4] = b"TBEX"
            yield bytes(base)
        elif kind in ("wrong_version", "wrong_type", "flags") and project:
            if kind == "wrong_version":
                struct.pack_into("<H", base, 4, int(rng.integers(2, 65536)))
            elif kind == "wrong_type":
                base[6] = int(rng.choice([0, 12, 15, 20, 255]))
            else:
                base[7] = int(rng.integers(1, 256))
            yield bytes(base)
        elif kind == "absurd_count":
            yield _absurd(rng)
        elif kind == "nan_inf" and len(base) >= 20:
            j = int(rng.integers(12 if project else 0, len(base) - 7))
            struct.pack_into("<d" if project else "<f", base, j, [math.nan, math.inf, -math.inf][i % 3])
            yield bytes(base)
        elif kind == "forged":
            yield bytes(base)
        elif kind == "forged_key":
            yield wrong.sign(bytes(base), project=project)
        elif kind == "replayed":
            yield captured[int(rng.integers(len(captured)))]
        else:
            yield rng.bytes(int(rng.integers(1, 64)))


def _absurd(rng: np.random.Generator) -> bytes:
    """A header, then a count field far beyond its maximum (or its datagram's length)."""
    hdr = struct.pack("<4sHBBI", b"TBED", PROTOCOL_VERSION, 0, 0, int(rng.integers(2**32)))
    choice = int(rng.integers(3))
    if choice == 0:  # SENSOR claiming 65535 gyro samples
        return hdr[:6] + bytes([1]) + hdr[7:] + struct.pack("<HQdqqH", 0, 1, 0.01, 0, 0, 65535) + rng.bytes(16)
    if choice == 1:  # TRUTH claiming 60000 poses
        return hdr[:6] + bytes([6]) + hdr[7:] + struct.pack("<QdH", 1, 0.01, 60000) + rng.bytes(48)
    # COVERAGE_MAP of 65535 x 65535 cells
    return hdr[:6] + bytes([8]) + hdr[7:] + struct.pack("<HHHQdf", 0, 65535, 65535, 1, 0.01, 40.0) + rng.bytes(32)
