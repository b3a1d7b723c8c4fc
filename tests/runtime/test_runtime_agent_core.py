"""The agent core's lockstep input rules, without sockets: what it uses at SENSOR(k) never
depends on which datagram the OS delivered first."""

from runtime_helpers import idle_controller, thesis_estimator
from testbed.mocap.frames import MocapTransform
from testbed.protocol import SensorMsg, StateMsg
from testbed.runtime.agent_core import AgentCore

COV = (0.01, 0.0, 0.0, 0.01, 0.0, 0.01)


def _state(robot, t, x):
    return StateMsg(robot, t, x, 1.0, 0.0, COV)


def test_peer_states_are_used_from_two_ticks_on():
    core = AgentCore(0, thesis_estimator(), idle_controller(), MocapTransform())
    for k in range(3):
        core.on_sensor(SensorMsg(0, k, k * 0.01, 0, 0))
    # At SENSOR(3), STATE(1) (t = 0.01) is certainly here; STATE(2) may or may not have arrived.
    core.on_state(_state(1, 0.02, 2.0))
    core.on_state(_state(1, 0.01, 1.0))
    core.on_sensor(SensorMsg(0, 3, 0.03, 0, 0))
    assert core.peers[1].x_m == 1.0
    core.on_sensor(SensorMsg(0, 4, 0.04, 0, 0))
    assert core.peers[1].x_m == 2.0  # the newer one, once it is two ticks old
    core.on_state(_state(0, 0.03, 9.0))  # its own STATE echoed back: ignored
    core.on_sensor(SensorMsg(0, 5, 0.05, 0, 0))
    assert 0 not in core.peers


def test_realtime_takes_states_at_once():
    core = AgentCore(0, thesis_estimator(), idle_controller(), MocapTransform(), lockstep=False)
    core.on_state(_state(2, 5.0, 3.0))
    assert core.peers[2].x_m == 3.0


def test_with_mocap_latency_the_frames_used_are_those_published_before_the_tick():
    # L = 2: TRUTH(k) publishes the frame captured at k - 2, racing SENSOR(k); frame k - 3 was
    # published a tick earlier and is certainly here. Using frame k - 2 at SENSOR(k) made two
    # lockstep runs of one scenario differ, depending on which datagram the OS delivered first.
    import numpy as np
    from testbed.mocap.packet import MocapPacket

    core = AgentCore(0, thesis_estimator(), idle_controller(), MocapTransform(), mocap_latency_frames=2)
    poses = np.zeros((1, 3))
    core.on_mocap(MocapPacket(poses, np.zeros(1), 7, 0))  # published at tick 9
    core.on_mocap(MocapPacket(poses, np.zeros(1), 6, 0))  # published at tick 8
    core.on_sensor(SensorMsg(0, 9, 0.09, 0, 0))
    assert [p.frame for p in core.pending_mocap] == [7]
    core.on_sensor(SensorMsg(0, 10, 0.10, 0, 0))
    assert core.pending_mocap == []
