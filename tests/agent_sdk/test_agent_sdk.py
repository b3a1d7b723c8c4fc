"""testbed.agent_sdk: an outside agent written from docs/protocol.md.

The core is tested with hand-made datagrams (no socket, no run): the handshake, the tick of
section 6.1 (which mocap frames and STATEs it uses, what it sends, in which order), faults of
user code, and hostile datagrams. Three drive a real run's external robot from outside: the
command line (and, for comparison, the run's own agent with the same controller), ``run`` in a
signing run whose controller fails, and the example script.
"""

from __future__ import annotations

import json
import math
import random
import re
import struct
import subprocess
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from sdk_helpers import (MOCAP, RECORDER, RUN_ID, SIM, Constant, Scripted, Source, agent_addr, core, decoded,
                         free_udp_port, mocap_packet, run_info, setup)
from testbed.agent_sdk import AgentCore, CoreConfig, MocapToArena, parse_run_info, run, wait_for_run_info
from testbed.agent_sdk.plugins import build, robot_index
from testbed.agent_sdk.run_info import Signing
from testbed.plugin import Command, Controller, Estimator, PluginError, Pose
from testbed.protocol import (NO_ROBOT, PROTOCOL_VERSION, ClockMode, CommandMsg, FaultMsg, FaultPart, GoalMsg, HaltReason, HelloMsg,
                              Role, SensorMsg, ShutdownMsg, ShutdownReason, StartMsg, StateMsg, TelemetryMsg, ValueKind,
                              ValuesMsg, decode, decode_with_header)
from testbed.protocol.signing import Signer, Verifier
from testbed.scenario import validate_scenario

ROOT = Path(__file__).resolve().parents[2]


def start(c: AgentCore, mode=ClockMode.LOCKSTEP) -> Source:
    sim = Source(SIM)
    assert c.on_datagram(*sim(StartMsg(RUN_ID, mode, c.config.n_robots, 0, 0.0, 100.0, 1000.0, 100.0, 0.5))) == []
    assert c.started
    return sim


def sensor(tick: int, left: int = 0, right: int = 0, gyro=(), robot: int = 0) -> SensorMsg:
    return SensorMsg(robot, tick, tick / 100.0, left, right, gyro)


def command_of(out) -> CommandMsg:
    msgs = decoded(out)
    assert isinstance(msgs[-1][0], CommandMsg) and msgs[-1][1] == SIM, "COMMAND is sent last, to the simulator"
    return msgs[-1][0]


# ---------------------------------------------------------------------- handshake


def test_hello_until_a_start_of_this_run_and_no_sensor_is_answered_before_it():
    c = core()
    data, addr = c.hello()
    assert decode(data) == HelloMsg(Role.AGENT, 0, agent_addr(0)[1], c.session) and addr == SIM
    assert decode(c.hello()[0]).session == c.session  # one session for the program's life (4.11)
    sim = Source(SIM)
    assert c.on_datagram(*sim(sensor(0))) == [] and c.unused == 1
    assert c.on_datagram(*sim(StartMsg(RUN_ID + 1, ClockMode.LOCKSTEP, 2, 0, 0.0, 100.0, 1000.0, 100.0, 0.5))) == []
    assert not c.started and c.receiver.dropped["replay"] == 1
    assert c.on_datagram(*sim(StartMsg(RUN_ID, ClockMode.LOCKSTEP, 2, 0, 0.0, 100.0, 1000.0, 100.0, 0.5))) == []
    assert c.started and c.lockstep
    assert command_of(c.on_datagram(*sim(sensor(0)))).tick == 0


def test_shutdown_stops_the_robot_and_ends_the_agent():
    c = core()
    sim = start(c)
    for k in range(3):
        c.on_datagram(*sim(sensor(k)))
    out = decoded(c.on_datagram(*sim(ShutdownMsg(ShutdownReason.END_OF_RUN, 2))))
    assert out == [(CommandMsg(0, 2, 0.0, 0.0, HaltReason.SHUTDOWN), SIM)]
    assert c.done and c.on_datagram(*sim(sensor(3))) == []
    s = c.summary()
    assert (s.ticks, s.shutdown, s.faults) == (3, ShutdownReason.END_OF_RUN, ())


# ---------------------------------------------------------------------- the tick


def test_a_tick_sends_values_telemetry_state_and_the_command_last_each_datagram_with_the_next_seq():
    c = core(share_to=(1,), telemetry_every=1)
    first = decode_with_header(c.hello()[0])[0].seq
    sim = start(c)
    out = c.on_datagram(*sim(sensor(0)))
    kinds = [(type(m), a) for m, a in decoded(out)]
    assert kinds == [(ValuesMsg, RECORDER), (TelemetryMsg, RECORDER), (StateMsg, agent_addr(1)), (CommandMsg, SIM)]
    values, telemetry, state, command = (m for m, _ in decoded(out))
    assert values.items == ((ValueKind.SCALAR, "cost", 0.5), (ValueKind.POINTS, "goal", ((1.0, 2.0),)))
    assert (command.v_mps, command.omega_radps, command.halt_reason) == (0.2, -0.1, HaltReason.NONE)
    assert (state.x_m, state.y_m, state.robot_index, state.halted) == (1.0, 1.0, 0, False)
    assert (telemetry.v_mps, telemetry.omega_radps) == (0.2, -0.1) and math.isnan(telemetry.mocap_x_m)
    out += c.on_datagram(*sim(sensor(1)))
    assert [decode_with_header(d)[0].seq for d, _ in out] == list(range(first + 1, first + 1 + len(out)))


def test_wheel_speeds_come_from_count_differences_and_the_estimator_runs_predict_correct_estimate():
    est = Scripted()
    c = core(estimator=est)
    sim = start(c)
    c.on_datagram(*sim(sensor(0, 100, 200, (0.5,))))
    c.on_datagram(*mocap_packet([[0.5, 0.5, 0.1], [1.0, 1.0, 0.2]], 0, 0))
    c.on_datagram(*sim(sensor(1, 110, 180, (0.25, -0.25))))
    first, second = est.calls[0][2], est.calls[2][2]
    assert (first.left_mps, first.right_mps, first.gyro_radps) == (0.0, 0.0, (0.5,))
    assert (second.left_counts, second.right_counts) == (110, 180)
    assert second.left_mps == pytest.approx(10 / 1000 / 0.01) and second.right_mps == pytest.approx(-20 / 1000 / 0.01)
    assert [call[0] for call in est.calls] == ["predict", "estimate", "predict", "correct", "estimate"]
    assert est.calls[2][1] == est.calls[3][1] == est.calls[4][1] == 0.01


def test_mocap_frames_before_the_tick_are_used_in_the_arena_frame_and_later_ones_wait():
    transform = MocapToArena((2.5, 2.5), math.pi / 2, True)
    est, ctrl = Scripted(), Constant()
    c = core(ctrl, est, info=run_info(2, transform))
    sim = start(c)
    own, peer = [0.5, -0.25, math.radians(30)], [1.0, 1.0, math.radians(10)]
    for frame in (0, 1):
        c.on_datagram(*mocap_packet([own, peer], frame, 0))
    c.on_datagram(*sim(sensor(1)))
    # S flips y, R(90 deg) turns: (0.5, -0.25) -> (0.5, 0.25) -> (-0.25, 0.5), plus the offset; yaw 90 - 30 deg.
    corrected = [call[2] for call in est.calls if call[0] == "correct"]
    assert len(corrected) == 1, "frame 1 is not due at SENSOR(1)"
    p = corrected[0]
    assert (p.x_m, p.y_m, p.yaw_rad) == pytest.approx((2.25, 3.0, math.radians(60)), abs=1e-6)
    obs = ctrl.seen[-1]
    assert obs.mocap == p
    q = obs.peers[1]
    assert (q.x_m, q.y_m, q.yaw_rad) == pytest.approx((3.5, 3.5, math.radians(80)), abs=1e-6)
    c.on_datagram(*sim(sensor(2)))
    assert len([call for call in est.calls if call[0] == "correct"]) == 2
    assert c.summary().mocap_packets == 2


def test_an_own_entry_the_thesis_receiver_discards_is_a_packet_without_a_pose():
    est, ctrl = Scripted(), Constant()
    c = core(ctrl, est)
    sim = start(c)
    c.on_datagram(*mocap_packet([[np.nan] * 3, [1.0, 1.0, 0.2]], 0, 0))
    c.on_datagram(*mocap_packet([[0.0, 0.3, 0.2], [1.0, 1.0, 0.2]], 1, 0))  # an exact 0.0: dropped (4.1)
    c.on_datagram(*sim(sensor(2)))
    assert [call[2] for call in est.calls if call[0] == "correct"] == [None, None]
    assert ctrl.seen[-1].mocap is None and 1 in ctrl.seen[-1].peers


def test_mocap_latency_and_realtime_change_which_frames_are_due():
    est = Scripted()
    c = core(estimator=est, mocap_latency_frames=2)
    sim = start(c)
    for frame in range(5):
        c.on_datagram(*mocap_packet([[0.5, 0.5, 0.1], [1.0, 1.0, 0.2]], frame, 0))
    c.on_datagram(*sim(sensor(4)))
    assert len([call for call in est.calls if call[0] == "correct"]) == 2  # frames 0 and 1 (< 4 - 2)
    est = Scripted()
    c = core(estimator=est)
    sim = start(c, ClockMode.REALTIME)
    for frame in range(5):
        c.on_datagram(*mocap_packet([[0.5, 0.5, 0.1], [1.0, 1.0, 0.2]], frame, 0))
    c.on_datagram(*sim(sensor(1)))
    assert len([call for call in est.calls if call[0] == "correct"]) == 5


@pytest.mark.parametrize("calibrating, halt, reason", [(True, None, HaltReason.CALIBRATING),
                                                       (False, "mocap_stale", HaltReason.MOCAP_STALE),
                                                       (False, "mocap_lost", HaltReason.MOCAP_LOST)])
def test_the_robot_stands_still_while_the_estimate_says_so(calibrating, halt, reason):
    ctrl = Constant()
    c = core(ctrl, Scripted(calibrating=calibrating, halt=halt), share_to=(1,))
    sim = start(c)
    out = decoded(c.on_datagram(*sim(sensor(0))))
    assert out[-1] == (CommandMsg(0, 0, 0.0, 0.0, reason), SIM)
    state = out[0][0]
    assert isinstance(state, StateMsg) and state.halted and state.calibrating == calibrating
    assert ctrl.seen == []


class _Raises(Controller):
    def __init__(self, params=None, setup=None):
        self.calls = 0

    def step(self, obs, out):
        self.calls += 1
        return Command(1.0 / 0.0, 0.0)


class _NoCommand(Controller):
    def step(self, obs, out):
        return (0.1, 0.2)


def test_a_controller_that_raises_is_reported_once_and_the_robot_held_for_the_rest_of_the_run():
    ctrl, est = _Raises(), Scripted()
    c = core(ctrl, est)
    sim = start(c)
    out = decoded(c.on_datagram(*sim(sensor(5))))
    fault = out[0][0]
    assert isinstance(fault, FaultMsg) and out[0][1] == SIM
    assert (fault.part, fault.tick, fault.time_s) == (FaultPart.CONTROLLER, 5, 0.05)
    line = next(i for i, text in enumerate(Path(__file__).read_text().splitlines(), 1) if "1.0 / 0.0" in text)
    assert fault.text == f"ZeroDivisionError: float division by zero ({__file__}:{line})"
    assert out[-1] == (CommandMsg(0, 5, 0.0, 0.0, HaltReason.USER_CODE), SIM)
    calls = len(est.calls)
    for k in (6, 7):
        out = decoded(c.on_datagram(*sim(sensor(k))))
        assert [type(m) for m, _ in out] == [CommandMsg] and out[-1][0].halt_reason == HaltReason.USER_CODE
    assert ctrl.calls == 1 and len(est.calls) == calls, "no user code runs after a fault"
    assert c.summary().faults == (fault.text,)


def test_a_controller_that_returns_no_command_is_a_fault():
    c = core(_NoCommand(None, None))
    sim = start(c)
    fault, command = (m for m, _ in decoded(c.on_datagram(*sim(sensor(0)))))
    assert fault.part == FaultPart.CONTROLLER and fault.text.startswith("TypeError: _NoCommand.step returned tuple")
    assert command.halt_reason == HaltReason.USER_CODE


class _BadCorrect(Scripted):
    def correct(self, t_s, mocap):
        raise KeyError("lost")


class _NanEstimate(Scripted):
    def __init__(self):
        super().__init__(pose=Pose(math.nan, 1.0, 0.0))


@pytest.mark.parametrize("est, text", [(_BadCorrect(), "KeyError: 'lost' ("),
                                       (_NanEstimate(), "ValueError: estimate() returned an estimate the protocol")])
def test_an_estimator_that_fails_is_a_fault_of_the_estimator(est, text):
    ctrl = Constant()
    c = core(ctrl, est)
    sim = start(c)
    c.on_datagram(*mocap_packet([[0.5, 0.5, 0.1], [1.0, 1.0, 0.2]], 0, 0))
    fault, command = (m for m, _ in decoded(c.on_datagram(*sim(sensor(1)))))
    assert fault.part == FaultPart.ESTIMATOR and fault.text.startswith(text)
    assert command.halt_reason == HaltReason.USER_CODE and ctrl.seen == []


class _Shapes(Controller):
    def step(self, obs, out):
        out.line_strip("path", [(0.0, 0.0), (1.0, 0.5)])
        out.grid("cost", np.arange(6.0).reshape(2, 3), (0.0, 3.0, 0.0, 2.0))
        return Command(0.0, 0.0)


class _TooManyPoints(Controller):
    def step(self, obs, out):
        out.points("cloud", np.zeros((3701, 2)))  # a VALUES item carries at most 3 700
        return Command(0.1, 0.0)


def test_recorded_shapes_become_values_items():
    c = core(_Shapes(None, None))
    sim = start(c)
    values, command = (m for m, _ in decoded(c.on_datagram(*sim(sensor(0)))))
    assert values.items == ((ValueKind.LINE_STRIP, "path", ((0.0, 0.0), (1.0, 0.5))),
                            (ValueKind.GRID, "cost", (2, 3, (0.0, 3.0, 0.0, 2.0), (0.0, 1.0, 2.0, 3.0, 4.0, 5.0))))
    assert command.halt_reason == HaltReason.NONE


def test_a_value_the_protocol_cannot_carry_is_refused_in_the_controllers_own_call():
    c = core(_TooManyPoints(None, None))
    sim = start(c)
    fault, command = (m for m, _ in decoded(c.on_datagram(*sim(sensor(0)))))
    assert fault.part == FaultPart.CONTROLLER and "at most 3700" in fault.text and "test_agent_sdk.py:" in fault.text
    assert command.halt_reason == HaltReason.USER_CODE and command.v_mps == 0.0


class _Peers(Constant):
    uses_peers = True


def test_peer_states_are_used_from_two_ticks_on_and_only_by_a_controller_that_reads_peers():
    ctrl = _Peers()
    c = core(ctrl)
    sim, peer = start(c), Source(agent_addr(1))
    c.on_datagram(*peer(StateMsg(1, 0.0, 3.0, 4.0, 0.5, (0.01, 0, 0, 0.01, 0, 0.01))))
    c.on_datagram(*sim(sensor(0)))
    c.on_datagram(*sim(sensor(1)))
    assert ctrl.seen[-1].peers == {}
    c.on_datagram(*sim(sensor(2)))
    assert ctrl.seen[-1].peers == {1: Pose(3.0, 4.0, 0.5)}
    plain = core(Constant())
    sim, peer = start(plain), Source(agent_addr(1))
    plain.on_datagram(*peer(StateMsg(1, 0.0, 3.0, 4.0, 0.5, (0.01, 0, 0, 0.01, 0, 0.01))))
    assert plain.unused == 1


class _Goals(Constant):
    def set_goal(self, x_m, y_m):
        self.goal = (x_m, y_m)
        return True


def test_a_goal_of_the_fusion_centre_acts_from_the_next_tick():
    ctrl = _Goals()
    c = core(ctrl, fusion_index=1)
    sim, fc = start(c), Source(agent_addr(1))
    c.on_datagram(*sim(sensor(0)))
    c.on_datagram(*fc(GoalMsg(0, 0.01, 2.0, 3.0)))
    c.on_datagram(*sim(sensor(1)))
    assert not hasattr(ctrl, "goal")
    c.on_datagram(*sim(sensor(2)))
    assert ctrl.goal == (2.0, 3.0)


# ---------------------------------------------------------------------- hostile datagrams


def test_malformed_foreign_late_and_misdirected_datagrams_are_counted_and_dropped():
    c = core()
    sim = start(c)
    good = sim(sensor(0))[0]
    bad = [
        (b"", SIM, "mocap"), (b"TB", SIM, "mocap"), (b"TBED" + b"\0" * 4, SIM, "length"),
        (good[:4] + struct.pack("<H", PROTOCOL_VERSION - 1) + good[6:], SIM, "version"),
        (good[:6] + b"\x63" + good[7:], SIM, "type"),
        (good[:7] + b"\x01" + good[8:], SIM, "value"),          # the signed flag in a run that does not sign
        (good[:-1], SIM, "length"),
        (good, ("127.0.0.1", 9), "foreign"),
        (Source(MOCAP)(sensor(0))[0], MOCAP, "role"),            # a SENSOR from the mocap
        (sim(sensor(0, robot=1))[0], SIM, "role"),                # another robot's SENSOR
        (mocap_packet([[0.5, 0.5, 0.1], [1.0, 1.0, 0.2]], 0, 1)[0], MOCAP, "role"),  # addressed to robot 1
        (b"\0" * 30, MOCAP, "mocap"),
        (sim(CommandMsg(0, 0, 0.1, 0.0))[0], SIM, "role"),
        (Source(agent_addr(1))(StateMsg(0, 0.0, 1, 1, 0, (0.01, 0, 0, 0.01, 0, 0.01)))[0], agent_addr(1), "role"),
    ]
    for data, addr, kind in bad:
        before = c.receiver.dropped[kind]
        assert c.on_datagram(data, addr) == [], kind
        assert c.receiver.dropped[kind] == before + 1, (kind, data)
    seq = sim.seq
    assert command_of(c.on_datagram(*sim(sensor(1), seq=seq + 5))).tick == 1
    assert c.on_datagram(*sim(sensor(2), seq=seq + 5)) == [] and c.receiver.dropped["replay"] == 1
    rnd = random.Random(3)
    for _ in range(300):
        n = rnd.choice([0, 3, 12, 20, 48, 52, 200])
        blob = bytes(rnd.randrange(256) for _ in range(n))
        if rnd.random() < 0.5:
            blob = good[:12] + blob
        assert c.on_datagram(blob, rnd.choice([SIM, MOCAP, agent_addr(1)])) == []
    assert command_of(c.on_datagram(*sim(sensor(3), seq=seq + 1000))).tick == 3
    assert c.summary().ticks == 2  # SENSOR(1) and SENSOR(3)


KEY = bytes(range(32))


def test_a_signing_run_gets_signed_datagrams_and_only_signed_ones_from_the_right_sender_are_taken():
    c = core(info=run_info(2, signing=Signing(KEY, 60.0)))
    data, _ = c.hello()
    assert Verifier(KEY, RUN_ID).check(data, project=True)[1].role == Role.AGENT
    sim_signer = Signer(KEY, Role.SIM, NO_ROBOT, RUN_ID)
    start_msg = StartMsg(RUN_ID, ClockMode.LOCKSTEP, 2, 0, 0.0, 100.0, 1000.0, 100.0, 0.5)
    assert c.on_datagram(start_msg.encode(0), SIM) == [] and c.receiver.dropped["unsigned"] == 1
    forged = Signer(KEY, Role.MOCAP, NO_ROBOT, RUN_ID).sign(start_msg.encode(1), project=True)
    assert c.on_datagram(forged, SIM) == [] and c.receiver.dropped["role"] == 1
    wrong_key = Signer(b"\1" * 32, Role.SIM, NO_ROBOT, RUN_ID).sign(start_msg.encode(2), project=True)
    assert c.on_datagram(wrong_key, SIM) == [] and c.receiver.dropped["signature"] == 1
    assert c.on_datagram(sim_signer.sign(start_msg.encode(3), project=True), SIM) == [] and c.started
    packet = mocap_packet([[0.5, 0.5, 0.1], [1.0, 1.0, 0.2]], 0, 0)[0]
    c.on_datagram(Signer(KEY, Role.MOCAP, NO_ROBOT, RUN_ID).sign(packet, project=False), MOCAP)
    c.on_datagram(packet, MOCAP)
    assert c.mocap_packets == 1 and c.receiver.dropped["unsigned"] == 2
    out = c.on_datagram(sim_signer.sign(sensor(1).encode(4), project=True), SIM)
    plain, by = Verifier(KEY, RUN_ID).check(out[-1][0], project=True)
    assert decode(plain).tick == 1 and (by.role, by.robot_index) == (Role.AGENT, 0)


# ---------------------------------------------------------------------- endpoints.json, plug-ins, scenario


def test_endpoints_json_as_section_2_writes_it(tmp_path):
    doc = {"protocol_version": PROTOCOL_VERSION, "run_id": 2917345114, "signing": {"required": True, "key_file": "signing.key",
                                                                       "window_s": 30.0},
           "mocap_to_arena": {"offset_m": [2.5, 2.5], "rotation_rad": 0.0, "flip_y": False},
           "endpoints": [{"role": "sim", "robot_id": None, "host": "127.0.0.1", "port": 40123},
                         {"role": "agent", "robot_id": 0, "host": "0.0.0.0", "port": 40125}]}
    (tmp_path / "signing.key").write_text(KEY.hex() + "\n")
    info = parse_run_info(doc, tmp_path)
    assert info.run_id == 2917345114 and info.signing.key == KEY and info.signing.window_s == 30.0
    assert info.sender(("10.0.0.7", 40125)).robot_index == 0 and info.sender(("10.0.0.7", 40123)) is None
    assert info.mocap_to_arena.to_arena(1.0, -0.5, math.pi / 2) == pytest.approx((3.5, 2.0, math.pi / 2))
    with pytest.raises(ValueError, match="protocol_version"):
        parse_run_info({**doc, "protocol_version": PROTOCOL_VERSION + 1}, tmp_path)
    with pytest.raises(TimeoutError, match="did not appear"):
        wait_for_run_info(tmp_path / "endpoints.json", 0.1)


def _scenario(**r1):
    return validate_scenario({"name": "t", "robots": [
        {"id": "a", "pose": [1, 1, 0], "drive": "external", "agent": {"port": 45000, "share_hz": 20}},
        {"id": "b", "pose": [2, 2, 0], "drive": "agent", **r1},
        {"id": "c", "pose": [3, 3, 0], "drive": "external", "agent": {"port": 45001}}], "duration_s": 3})


def test_the_scenario_says_who_takes_state_how_often_and_which_robot_is_driven_from_outside():
    scn = _scenario()
    cfg = CoreConfig.from_scenario(scn, 0)
    assert (cfg.index, cfg.n_robots, cfg.share_to, cfg.share_every, cfg.telemetry_every, cfg.run_ticks) == \
        (0, 3, (2,), 5, 2, 300)
    assert cfg.counts_per_m == scn.robots[0].model.encoder.counts_per_m
    assert robot_index(scn, "c") == 2 and robot_index(scn, "0") == 0 and robot_index(scn, 2) == 2
    with pytest.raises(ValueError, match="drive: agent"):
        robot_index(scn, "b")
    with pytest.raises(LookupError, match="no robot 'zz'"):
        robot_index(scn, "zz")


class _WithParams(Controller):
    @dataclass
    class Params:
        goal_m: tuple[float, float]
        gain: float = 1.0

    def __init__(self, params, setup):
        self.params, self.setup = params, setup

    def step(self, obs, out):
        return Command(0.0, 0.0)


def test_a_controller_class_gets_its_params_validated_as_a_scenario_would():
    s = setup()
    built = build(Controller, _WithParams, s, {"goal_m": [1, 2]})
    assert built.params.goal_m == (1.0, 2.0) and built.setup is s
    with pytest.raises(PluginError, match="gain"):
        build(Controller, _WithParams, s, {"goal_m": [1, 2], "gain": "fast"})
    with pytest.raises(PluginError, match="unknown key"):
        build(Controller, _WithParams, s, {"goal_m": [1, 2], "speed": 1})
    assert build(Controller, built, s, None) is built
    with pytest.raises(ValueError, match="instance"):
        build(Controller, built, s, {"gain": 2})
    with pytest.raises(TypeError, match="Controller subclass"):
        build(Controller, Scripted, s, None)
    assert isinstance(build(Estimator, Scripted, s, None), Scripted)


# ---------------------------------------------------------------------- a real run


GO_TO_POINT = '''
import math
import os
from dataclasses import dataclass

from testbed.plugin import Command, Controller


class GoToPoint(Controller):
    """Turn towards the goal, drive when facing it, stop within 5 cm."""

    @dataclass
    class Params:
        goal_m: tuple[float, float]

    scalars = ("distance_m",)

    def __init__(self, params, setup):
        self.goal = params.goal_m

    def step(self, obs, out):
        p = obs.estimate.pose
        dx, dy = self.goal[0] - p.x_m, self.goal[1] - p.y_m
        d = math.hypot(dx, dy)
        out.scalar("distance_m", d)
        if d < 0.05:
            return Command(0.0, 0.0)
        err = (math.atan2(dy, dx) - p.yaw_rad + math.pi) % (2 * math.pi) - math.pi
        return Command(0.3 if abs(err) < 0.6 else 0.0, max(-1.5, min(1.5, 2.5 * err)))
'''


def _hil(tmp_path, name: str, drive: str, goal, extra: str = "") -> tuple[Path, Path]:
    """A 4 s run of one robot at (1, 1) whose agent is outside (external) or the run's own
    (agent, with go_to_point:GoToPoint); the scenario and the run folder."""
    agent = (f"{{port: {free_udp_port()}, settle_s: 1}}" if drive == "external" else
             f"{{settle_s: 1, controller: 'go_to_point:GoToPoint', params: {{goal_m: {list(goal)}}}}}")
    (tmp_path / f"{name}.yaml").write_text(textwrap.dedent(f"""\
        name: {name}
        seed: 11
        duration_s: 4
        robots:
          - id: r0
            pose: [1.0, 1.0, 0.3]
            drive: {drive}
            agent: {agent}
        runtime: {{external_wait_s: 120{extra}}}
        """))
    return tmp_path / f"{name}.yaml", tmp_path / name


@pytest.fixture
def spawn():
    """Popen for a test, each process killed at the end if still running (a failed assertion
    must not leave a run waiting minutes for its external robot)."""
    procs = []

    def start(*args, **kw) -> subprocess.Popen:
        procs.append(subprocess.Popen(*args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, **kw))
        return procs[-1]
    yield start
    for p in procs:
        if p.poll() is None:
            p.kill()
            p.wait()


def _testbed_run(spawn, scenario: Path, out: Path) -> subprocess.Popen:
    return spawn([sys.executable, "-m", "testbed.cli", "run", str(scenario), "--out", str(out), "--no-progress"],
                 cwd=ROOT)


def _finish(proc: subprocess.Popen, code: int = 0) -> bytes:
    """Wait for ``proc`` (bounded) and check its exit code; its stdout."""
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == code, err.decode()[-3000:]
    return out


def test_the_command_line_drives_an_external_robot_of_a_real_run_as_the_runs_own_agent_would(tmp_path, spawn):
    """The SDK's agent against the run's: the same controller, through the command line, from
    outside, ends the run where the run's own agent does (lockstep: the same datagrams)."""
    (tmp_path / "go_to_point.py").write_text(textwrap.dedent(GO_TO_POINT))
    start_xy, goal = (1.0, 1.0), (2.5, 1.4)
    scenario, out = _hil(tmp_path, "outside", "external", goal)
    run = _testbed_run(spawn, scenario, out)
    sdk = spawn([sys.executable, "-m", "testbed.agent_sdk", str(out), "r0", "go_to_point:GoToPoint",
                 "--params", json.dumps({"goal_m": goal}), "--timeout", "120"], cwd=tmp_path)
    sdk_out = _finish(sdk)
    _finish(run)
    said = re.search(rb"robot r0: 400 ticks, (\d+) mocap packets, dropped none; SHUTDOWN \(end_of_run\)", sdk_out)
    assert said and int(said[1]) >= 399, sdk_out  # frame 399 may come after the last SENSOR
    m = json.loads((out / "metrics.json").read_text())
    r = m["robots"]["r0"]
    assert r["agent"]["commands_received"] >= 400 and r["agent"]["deadline_misses"] == 0
    assert r["agent"]["fault"] is None and r["agent"]["halted_at_end"] is False  # its TELEMETRY reached the recorder
    assert r["distance_travelled_m"] > 0.4
    x, y, _ = m["final_poses"]["r0"]
    assert math.dist((x, y), goal) < math.dist(start_xy, goal) - 0.4, (x, y)
    assert m["datagram_counters"]["sim"]["replay"] == m["datagram_counters"]["sim"]["role"] == 0

    scenario, inside = _hil(tmp_path, "inside", "agent", goal)
    _finish(_testbed_run(spawn, scenario, inside))
    own = json.loads((inside / "metrics.json").read_text())
    assert m["final_poses"]["r0"] == pytest.approx(own["final_poses"]["r0"], abs=1e-9)
    for key in ("estimation_rms_position_m", "estimation_rms_yaw_rad", "mocap_packets_received"):
        assert r["agent"][key] == pytest.approx(own["robots"]["r0"]["agent"][key], abs=1e-9), key


class _FailsLater(Controller):
    """Drives straight on, then raises at t = 2.5 s."""

    def step(self, obs, out):
        if obs.t_s >= 2.5:
            raise RuntimeError("lost the plot")
        return Command(0.2, 0.0)


def test_run_in_a_signing_run_reports_its_controllers_fault_and_holds_the_robot(tmp_path, spawn):
    scenario, out = _hil(tmp_path, "signed", "external", (0, 0), extra=", signing: {enabled: true}")
    proc = _testbed_run(spawn, scenario, out)
    summary = run(out, "r0", _FailsLater, timeout_s=120)
    _finish(proc, 3)  # a robot's plug-in failed: the run says so (README, exit codes)
    line = next(i for i, text in enumerate(Path(__file__).read_text().splitlines(), 1) if "lost the plot" in text)
    text = f"RuntimeError: lost the plot ({__file__}:{line})"
    assert summary.faults == (text,) and summary.ticks == 400 and summary.dropped == {}
    assert summary.shutdown == ShutdownReason.END_OF_RUN
    m = json.loads((out / "metrics.json").read_text())
    r = m["robots"]["r0"]
    assert text in r["agent"]["fault"]
    assert r["agent"]["halt_reason_at_end"] == "user_code" and r["final_speed_mps"] < 0.01
    assert r["distance_travelled_m"] > 0.2
    c = m["datagram_counters"]["sim"]
    assert c["unsigned"] == c["signature"] == c["replay"] == c["role"] == 0


def test_the_example_script_started_by_the_run_drives_its_robot(tmp_path, spawn):
    """examples/outside_agent/run_outside.py as the run starts it (the robot's agent.command,
    TESTBED_RUN_DIR and TESTBED_ROBOT_ID in its environment), with examples/smallest's
    controller (a copy of the test's own while that file is not there)."""
    tree = tmp_path / "examples"
    (tree / "outside_agent").mkdir(parents=True)
    (tree / "smallest").mkdir()
    script = tree / "outside_agent" / "run_outside.py"
    script.write_text((ROOT / "examples/outside_agent/run_outside.py").read_text())
    real = ROOT / "examples/smallest/go_to_point.py"
    (tree / "smallest" / "go_to_point.py").write_text(real.read_text() if real.exists()
                                                     else textwrap.dedent(GO_TO_POINT))
    goal = (2.2, 1.8)
    command = json.dumps(["{python}", str(script), json.dumps(goal)])
    scenario, out = _hil(tmp_path, "example", "external", goal)
    scenario.write_text(scenario.read_text().replace("settle_s: 1}", f"settle_s: 1, command: {command}}}"))
    _finish(_testbed_run(spawn, scenario, out))
    said = (out / "external-r0.log").read_text()
    assert said.startswith("400 ticks"), said
    m = json.loads((out / "metrics.json").read_text())
    assert m["robots"]["r0"]["agent"]["commands_received"] > 0
    assert math.dist(m["final_poses"]["r0"][:2], goal) < math.dist((1.0, 1.0), goal) - 0.3


def test_the_default_generator_is_the_one_the_runs_own_agent_gives_its_plugins():
    # The same class draws the same numbers hosted here as in a spawned agent of that robot.
    from testbed.agent_sdk.plugins import default_rng
    from testbed.runtime.config import seeds
    from testbed.scenario import load_scenario
    scn = load_scenario(ROOT / "scenarios" / "drive_demo.yaml")
    for i in range(len(scn.robots)):
        assert default_rng(scn, i).random(4).tolist() == np.random.default_rng(seeds(scn)[f"agent{i}"]).random(4).tolist()
