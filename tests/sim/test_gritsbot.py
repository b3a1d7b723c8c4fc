"""The Robotarium-class two-wheel robot (assets/urdf/gritsbot.urdf) with the model of
scenarios/robotarium/base.yaml: its geometry as the simulator reads it, and its drive train
against the Robotarium's limits (0.2 m/s, 3.64 rad/s)."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from sim_helpers import drive, forward_speed
from testbed.robot.footprint import footprint_m
from testbed.scenario import ScenarioError, validate_scenario
from testbed.sim.world import CASTER_FRICTION, p

BASE = Path(__file__).resolve().parents[2] / "scenarios" / "robotarium" / "base.yaml"


def robotarium(*poses, walls=True):
    """A scenario of gritsbots at `poses` in the Robotarium arena with the shipped model."""
    base = yaml.safe_load(BASE.read_text())
    data = {k: base[k] for k in ("physics", "robot_model", "outputs")}
    data["arena"] = {**base["arena"], "walls": walls}
    data["robots"] = [{"id": f"r{k}", "urdf": "gritsbot", "pose": list(pose)} for k, pose in enumerate(poses)]
    return validate_scenario(data)


CENTRE = (1.6, 1.0, 0.0)


def test_the_geometry_is_the_robotariums(make_sim):
    sim = make_sim(robotarium(CENTRE))
    g = sim.world.geometry
    assert g.wheel_radius_m == pytest.approx(0.016)
    assert g.track_width_m == pytest.approx(0.11)
    assert g.wheelbase_m == 0.0
    assert g.mass_kg == pytest.approx(0.30)
    # The chassis is 0.11 m across; the tyres reach 6.4 mm beyond the wheel centres.
    assert g.footprint_m == pytest.approx((0.11, 0.11 + 0.0128))
    assert g.footprint_m == pytest.approx(footprint_m("gritsbot")), "the URDF reader of the scenario checks disagrees"
    # The plate: a 0.08 m square on top, its top face 0.060 m above the floor.
    assert np.allclose(g.plate_corners_body_m[:, 2], 0.060)
    assert np.allclose(np.abs(g.plate_corners_body_m[:, :2]), 0.04)
    body, cid = sim.world.robots[0], sim.cid
    assert len(sim.world.wheel_joints[0]) == 2
    casters = [j for j in range(p.getNumJoints(body, physicsClientId=cid))
               if p.getJointInfo(body, j, physicsClientId=cid)[1].decode().startswith("caster_")]
    assert len(casters) == 2
    assert all(p.getDynamicsInfo(body, j, physicsClientId=cid)[1] == CASTER_FRICTION == 0.0 for j in casters)


def test_it_stands_on_its_wheels_and_one_caster(make_sim):
    """Three contacts at rest, the wheels carrying most of the weight: the traction the motor
    figures assume."""
    sim = make_sim(robotarium(CENTRE))
    drive(sim, 0.0, 0.0, 0.5)
    body, cid = sim.world.robots[0], sim.cid
    load = {}
    for c in p.getContactPoints(bodyA=body, bodyB=sim.world.ground, physicsClientId=cid):
        name = p.getJointInfo(body, c[3], physicsClientId=cid)[12].decode() if c[3] >= 0 else "chassis"
        load[name] = load.get(name, 0.0) + c[9]
    weight = sim.world.geometry.mass_kg * 9.81
    assert set(load) == {"wheel_left", "wheel_right", "caster_rear"}
    assert sum(load.values()) == pytest.approx(weight, rel=0.02)
    assert load["wheel_left"] + load["wheel_right"] > 0.85 * weight


@pytest.mark.parametrize("heading", [0.0, 0.7, -2.5])
def test_forward_speed_tracks_the_command_and_saturates_at_0_2(make_sim, heading):
    sim = make_sim(robotarium((1.6, 1.0, heading), walls=False))
    hz = sim.scn.physics.control_hz
    for v_cmd, v_expected in ((0.1, 0.1), (0.2, 0.2), (0.3, 0.2)):
        drive(sim, 0.0, 0.0, 0.5)
        states = drive(sim, v_cmd, 0.0, 2.0)
        v = np.array([forward_speed(s) for s in states])
        steady = v[hz:].mean()
        assert abs(steady - v_expected) / v_expected < 0.03, f"{steady:.4f} m/s for {v_cmd} commanded"
        assert v.max() < v_expected * 1.05, f"overshoot to {v.max():.4f} m/s"
    # Drives straight: under 3 mm sideways over the last run's 0.4 m.
    start, end = states[0].pose[0], states[-1].pose[0]
    c, s = math.cos(heading), math.sin(heading)
    dx, dy = end[:2] - start[:2]
    assert c * dx + s * dy > 0.35
    assert abs(-s * dx + c * dy) < 0.003


def test_it_reaches_90_percent_of_top_speed_briskly_but_not_at_once(make_sim):
    sim = make_sim(robotarium(CENTRE, walls=False))
    states = drive(sim, 0.2, 0.0, 0.6)
    v = np.array([0.0] + [forward_speed(s) for s in states])
    t = np.arange(len(v)) / sim.scn.physics.control_hz
    k = int(np.argmax(v >= 0.18))
    t90 = np.interp(0.18, v[k - 1:k + 1], t[k - 1:k + 1])
    assert 0.08 < t90 < 0.2, f"0.18 m/s after {t90:.3f} s"
    g, stall = sim.world.geometry, sim.scn.robots[0].model.motor.stall_torque_nm
    a_max = 2 * stall / g.wheel_radius_m / g.mass_kg  # both motors at stall torque, no losses
    assert v[1] / t[1] < a_max, "faster than the motors' torque allows"


@pytest.mark.parametrize("w_cmd", [1.0, 2.0, 3.0, -3.6])
def test_turn_in_place_tracks_the_command_about_the_axle(make_sim, w_cmd):
    sim = make_sim(robotarium(CENTRE, walls=False))
    states = drive(sim, 0.0, w_cmd, 2.0)
    w = np.mean([s.velocity[0, 2] for s in states[30:]])
    assert abs(w / w_cmd - 1) < 0.05, f"turn rate {w:.3f} rad/s for {w_cmd} commanded"
    wander = max(np.hypot(*(s.pose[0, :2] - CENTRE[:2])) for s in states)
    assert wander < 0.002, f"the centre wandered {wander:.4f} m"


def test_against_a_wall_the_motors_stall_at_their_torque_limit(make_sim):
    """Each motor's whole torque drives its wheel: stalled against the wall, the robot pushes it
    with 2 stall / r, and the firmware reports the limit."""
    sim = make_sim(robotarium((0.3, 1.0, math.pi)))
    states = drive(sim, 0.2, 0.0, 2.0)
    stall = sim.scn.robots[0].model.motor.stall_torque_nm
    last = states[-1]
    assert last.pose[0, 0] == pytest.approx(0.055, abs=0.002), "not held by the wall at x = 0"
    assert np.allclose(last.torque_nm[0], stall, rtol=1e-3)
    assert last.at_limit_frac[0] == 1.0
    assert np.all(np.abs(last.wheel_speed_radps[0]) < 0.05)
    push = sum(c[9] for c in p.getContactPoints(bodyA=sim.world.robots[0], bodyB=sim.world.walls[0],
                                                 physicsClientId=sim.cid))
    assert push == pytest.approx(2 * stall / sim.world.geometry.wheel_radius_m, rel=0.03)


def test_gritsbots_do_not_share_a_scenario_with_four_wheel_robots():
    with pytest.raises(ScenarioError) as info:
        validate_scenario({"robots": [{"id": "a", "pose": [1, 1, 0]},
                                      {"id": "b", "urdf": "gritsbot", "pose": [3, 3, 0]},
                                      {"id": "c", "urdf": "target", "pose": [4, 4, 0]}]})
    text = str(info.value)
    assert "robots[1].urdf: 'gritsbot' (two-wheel differential) cannot share a scenario with robots[0].urdf 'robot'" in text
    assert "robots[2].urdf" not in text, "target and robot share a drive train"


def test_gritsbots_are_placed_by_their_own_footprint():
    # 0.12 m apart: clear of each other as gritsbots (0.11 m long), overlapping as thesis robots.
    validate_scenario({"robots": [{"id": "a", "urdf": "gritsbot", "pose": [1, 1, 0]},
                                  {"id": "b", "urdf": "gritsbot", "pose": [1.12, 1, 0]}]})
    with pytest.raises(ScenarioError, match="overlaps robot 'a'"):
        validate_scenario({"robots": [{"id": "a", "urdf": "gritsbot", "pose": [1, 1, 0]},
                                      {"id": "b", "urdf": "gritsbot", "pose": [1.10, 1, 0]}]})
