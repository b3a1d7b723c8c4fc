"""Who gets an agent's STATE (docs/protocol.md 6.1): the peers that use it, and no one else;
and a tick's STATE and TELEMETRY are built only when they are sent."""

import pytest

from runtime_helpers import SCENARIOS, idle_controller, thesis_estimator
from testbed.control import registry
from testbed.mocap.frames import MocapTransform
from testbed.protocol import SensorMsg, StateMsg, TelemetryMsg
from testbed.runtime.agent_core import AgentCore
from testbed.runtime.config import share_targets
from testbed.scenario import load_scenario


def test_waypoint_agents_share_with_no_one_coverage_agents_with_every_coverage_peer():
    scn = load_scenario(SCENARIOS / "waypoints3.yaml")
    assert [share_targets(scn, i) for i in range(3)] == [[], [], []]
    mixed = load_scenario(SCENARIOS / "waypoints3.yaml", ["robots.r1.agent.controller=coverage",
                                                          "robots.r1.agent.params={}"])
    assert [share_targets(mixed, i) for i in range(3)] == [[1], [], [1]]
    thesis = load_scenario(SCENARIOS.parent / "thesis" / "exp1.yaml")
    n = len(thesis.robots)
    assert n > 2 and all(share_targets(thesis, i) == [j for j in range(n) if j != i] for i in range(n))


def test_an_outside_program_and_the_fusion_centre_always_get_the_states():
    external = load_scenario(SCENARIOS / "external_robot.yaml")
    ext = [i for i, r in enumerate(external.robots) if r.drive == "external"]
    assert ext and all(set(ext) <= set(share_targets(external, i)) for i in range(len(external.robots)) if i not in ext)
    tracking = load_scenario(SCENARIOS.parent / "tracking" / "two_sensors.yaml")
    fusion = tracking.fusion_index
    assert tracking.robots[fusion].agent.controller == "waypoint"
    for i, r in enumerate(tracking.robots):
        if r.drive == "agent" and i != fusion:
            assert share_targets(tracking, i) == [fusion]


def test_a_registered_controller_gets_states_unless_it_says_it_does_not_use_them():
    assert not registry.uses_peers("waypoint") and registry.uses_peers("coverage")
    with pytest.raises(ValueError, match="unknown controller 'nope'"):
        registry.uses_peers("nope")


def test_state_and_telemetry_are_built_only_when_asked_for():
    core = AgentCore(0, thesis_estimator(), idle_controller(), MocapTransform())
    command, state, telemetry = core.on_sensor(SensorMsg(0, 0, 0.0, 0, 0), state=False, telemetry=False)
    assert command.tick == 0 and state is None and telemetry is None
    command, state, telemetry = core.on_sensor(SensorMsg(0, 1, 0.01, 0, 0), state=True, telemetry=False)
    assert isinstance(state, StateMsg) and state.time_s == 0.01 and telemetry is None
    _, state, telemetry = core.on_sensor(SensorMsg(0, 2, 0.02, 0, 0))
    assert isinstance(state, StateMsg) and isinstance(telemetry, TelemetryMsg) and telemetry.tick == 2
