"""docs/protocol.md's examples decode, with the codec, to the values the doc states."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from testbed.protocol import MESSAGE_CLASSES, decode, decode_mocap, encode_mocap

import math

import numpy as np

from testbed.protocol import (
    BeaconsMsg,
    ClockMode,
    CommandMsg,
    CoverageMapMsg,
    FaultMsg,
    FaultPart,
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
    ValueKind,
    ValuesMsg,
    NO_ROBOT,
)

EXAMPLE_SEQ = 42

_COV = (0.01, 0.001, 0.0, 0.02, 0.0, 0.005)

EXAMPLES = {
    "SENSOR": SensorMsg(robot_index=1, tick=250, time_s=2.5, left_counts=1520, right_counts=-37,
                        gyro_radps=(0.5, -0.25)),
    "MEASUREMENT": MeasurementMsg(sensor_index=1, target_index=0, tick=10, time_s=5.0, range_m=1.5,
                                  bearing_rad=None),
    "COMMAND": CommandMsg(robot_index=1, tick=250, v_mps=0.25, omega_radps=-0.5),
    "COMMAND_HALT": CommandMsg(robot_index=2, tick=251, v_mps=0.0, omega_radps=0.0,
                               halt_reason=HaltReason.MOCAP_STALE),
    "STATE": StateMsg(robot_index=0, time_s=2.5, x_m=1.0, y_m=2.0, yaw_rad=0.5, covariance=_COV,
                      calibrating=False, halted=False),
    "TELEMETRY": TelemetryMsg(robot_index=0, tick=250, time_s=2.5, x_m=1.0, y_m=2.0, yaw_rad=0.5,
                              covariance=_COV, mocap_x_m=math.nan, mocap_y_m=math.nan,
                              mocap_yaw_rad=math.nan, v_mps=0.0, omega_radps=0.0, mocap_received=0,
                              yaw_rejections=0, deadline_misses=3, halts=1, gate_rejections=4, relocks=1, mocap_unusable=2,
                              halt_reason=HaltReason.CALIBRATING, calibrating=True),
    "TRUTH": TruthMsg(tick=250, time_s=2.5, poses=((1.0, 2.0, 0.5), (3.0, 4.0, -1.0))),
    "GOAL": GoalMsg(robot_index=1, time_s=5.0, goal_x_m=2.5, goal_y_m=1.25),
    "COVERAGE_MAP": CoverageMapMsg(robot_index=1, rows=2, cols=3, tick=200, time_s=2.0, full_scale=40.0,
                                   cells=bytes([0, 64, 128, 192, 255, 10])),
    "TRACK": TrackMsg(target_index=0, observations=2, tick=50, time_s=25.0, x_m=1.5, y_m=2.0, vx_mps=0.1,
                      vy_mps=0.0, covariance=(0.01, 0.0, 0.0, 0.0, 0.01, 0.0, 0.0, 0.04, 0.0, 0.04),
                      objective_m2=0.015),
    "BEACONS": BeaconsMsg(robot_index=0, tick=200, time_s=2.0, observations=((0, 2.5, 0.5), (2, 1.25, -1.0))),
    "SLAM_ESTIMATE": SlamEstimateMsg(robot_index=0, tick=300, time_s=3.0, step=1, beacon_ids=(2,),
                                     mean=(3.0, 1.0, 0.5, 3.5, 2.0),
                                     covariance=(0.01, 0.0, 0.0, 0.0, 0.0, 0.01, 0.0, 0.0, 0.0, 0.001, 0.0, 0.0, 0.04, 0.0, 0.04),
                                     planned_turn_rates_radps=(0.3, 0.0), objective=0.0025, plan_time_s=0.004,
                                     dead_reckoning=(3.02, 0.98, 0.49)),
    "VALUES": ValuesMsg(robot_index=1, tick=250, time_s=2.5,
                        items=((ValueKind.SCALAR, "cost", 0.5), (ValueKind.POINTS, "goal", ((1.0, 2.0),)))),
    "FAULT": FaultMsg(robot_index=1, tick=250, time_s=2.5, part=FaultPart.CONTROLLER,
                      text="ZeroDivisionError: x (law.py:12)"),
    "HELLO": HelloMsg(role=Role.AGENT, robot_index=1, listen_port=40125, session=0x5EED1234),
    "START": StartMsg(run_id=7, mode=ClockMode.LOCKSTEP, n_robots=3, first_tick=0, t0_s=0.0,
                      control_hz=100.0, physics_hz=1000.0, mocap_hz=100.0, tick_timeout_s=0.5),
    "TICK_DONE": TickDoneMsg(role=Role.MOCAP, robot_index=NO_ROBOT, tick=250),
    "SHUTDOWN": ShutdownMsg(reason=ShutdownReason.END_OF_RUN, tick=1000),
}

# The thesis mocap packet (no header): 2 trackables, frame 7, addressed to trackable 1;
# trackable 0 at (1.0 m, −0.5 m, 90°), trackable 1 untracked.
MOCAP_EXAMPLE = {"poses": np.array([[1.0, -0.5, math.pi / 2], [np.nan, np.nan, np.nan]]), "frame": 7,
                 "receiver_id": 1}

DOC = Path(__file__).resolve().parents[2] / "docs" / "protocol.md"
_BLOCK = re.compile(r"^```hex example=(\w+)\n(.*?)^```", re.S | re.M)


def _doc_examples() -> dict[str, bytes]:
    found = {}
    for name, body in _BLOCK.findall(DOC.read_text(encoding="utf-8")):
        assert name not in found, f"example {name} appears twice in {DOC}"
        found[name] = bytes.fromhex("".join(body.split()))
    return found


def test_doc_has_an_example_for_every_type():
    names = set(_doc_examples())
    assert names == set(EXAMPLES) | {"MOCAP", "SHUTDOWN_SIGNED"}  # the signed one: test_protocol_signing.py
    types = {type(m) for m in EXAMPLES.values()}
    assert types == set(MESSAGE_CLASSES.values())


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_doc_example_decodes_to_documented_values(name):
    data = _doc_examples()[name]
    assert decode(data) == EXAMPLES[name]
    assert EXAMPLES[name].encode(seq=EXAMPLE_SEQ) == data
    assert int.from_bytes(data[8:12], "little") == EXAMPLE_SEQ


def test_doc_mocap_example_decodes_to_documented_values():
    data = _doc_examples()["MOCAP"]
    pkt = decode_mocap(data, n_trackables=2)
    assert pkt.frame == 7 and pkt.receiver_id == 1
    np.testing.assert_allclose(pkt.poses[0], [1.0, -0.5, math.pi / 2], rtol=1e-6)
    assert np.isnan(pkt.poses[1]).all()
    assert pkt.yaw_deg[0] == 90.0
    assert encode_mocap(**MOCAP_EXAMPLE) == data
    assert data[12:16] == bytes.fromhex("0000c07f")  # canonical quiet NaN


def test_doc_sizes_match_the_codec():
    """Each '### … NAME (type T)' section's 'Size S bytes' is the example's length (fixed types)."""
    text = DOC.read_text(encoding="utf-8")
    sections = re.findall(r"^### [\d.]+ (\w+) \(type (\d+)\).*?\n\nSize ([\d\s+n N]+?) bytes", text, re.S | re.M)
    assert len(sections) == len(MESSAGE_CLASSES)
    examples = _doc_examples()
    for name, type_code, size in sections:
        cls = MESSAGE_CLASSES[int(type_code)]
        assert cls.TYPE.name == name
        data = examples[name]
        assert data[6] == int(type_code)
        if size.strip().isdigit():
            assert len(data) == int(size), name
        else:  # "48 + 4 n" / "30 + 24 N": the fixed part is the struct's size
            assert int(size.split("+")[0]) == cls._S.size, name
