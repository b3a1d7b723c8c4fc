"""Drive-train behaviour of the simulated robot at the default settings."""

import numpy as np
import pytest

from sim_helpers import coast, drive, forward_speed, local, one_robot


@pytest.mark.parametrize("heading", [0.0, 0.3, np.pi / 4, 2.0, -2.5])
def test_straight_drive_drifts_under_1cm_over_2m(make_sim, heading):
    """At any heading: the contact friction frame must not prefer the world axes."""
    sim = make_sim(one_robot(pose=(0.0, 0.0, heading)))
    states = drive(sim, 0.3, 0.0, 2.0 / 0.3 + 0.5)
    x, y, yaw = local(states[-1].pose[0])
    c, s = np.cos(heading), np.sin(heading)
    along, across = c * x + s * y, -s * x + c * y
    assert along > 2.0, "did not cover 2 m"
    assert abs(across) < 0.01, f"lateral drift {across:.4f} m at heading {heading}"
    assert abs((yaw - heading + np.pi) % (2 * np.pi) - np.pi) < 0.01
    # Steady forward speed: the PI loop's integral removes the error.
    v = np.mean([forward_speed(s) for s in states[-100:]])
    assert abs(v - 0.3) / 0.3 < 0.02, f"forward speed {v:.3f} m/s for 0.3 commanded"


@pytest.mark.parametrize("heading", [0.0, 0.7])
def test_turn_in_place_reaches_80_percent_of_commanded_rate(make_sim, heading):
    sim = make_sim(one_robot(pose=(0.0, 0.0, heading)))
    for w_cmd in (0.5, 1.0, -1.0):
        states = drive(sim, 0.0, w_cmd, 4.0)
        w = np.mean([s.velocity[0, 2] for s in states[200:]])
        assert w / w_cmd >= 0.8, f"turn rate {w:.3f} rad/s for {w_cmd} commanded"
        assert w / w_cmd <= 1.1
    # A robot left alone stays where it is.
    still = coast(sim, 2.0)
    assert np.hypot(*(still[-1].pose[0, :2] - still[50].pose[0, :2])) < 0.002
    # Turning in place: the centre stays put (a few cm of scrub wander at most).
    assert np.hypot(*local(states[-1].pose[0])[:2]) < 0.1


def test_acceleration_is_torque_limited_when_the_motor_is_the_limit(make_sim):
    """A full-speed step with a weak motor keeps the duty saturated. With torque falling
    linearly with speed, v(t) = V0 (1 - exp(-t / T)) with T proportional to 1 / stall torque,
    so the time to reach a given speed halves when the stall torque doubles."""
    reach = {}
    for stall in (0.05, 0.1):
        model = {"motor": {"stall_torque_nm": stall}, "firmware": {"v_max_mps": 0.75}}
        sim = make_sim(one_robot(model=model))
        states = drive(sim, 0.75, 0.0, 0.5)
        v = np.array([0.0] + [forward_speed(s) for s in states])
        t = np.arange(len(v)) / sim.scn.physics.control_hz
        k = int(np.argmax(v >= 0.15))
        assert k > 3, "too fast to resolve"
        assert all(s.at_limit_frac[0] == 1.0 for s in states[:k]), "motor should be at its limit"
        reach[stall] = np.interp(0.15, v[k - 1:k + 1], t[k - 1:k + 1])
        g = sim.world.geometry
        a_max = 2 * stall / g.wheel_radius_m / g.mass_kg  # both sides at stall torque, no losses
        a0 = v[3] / t[3]
        assert 0 < a0 < a_max, f"initial acceleration {a0:.2f} m/s^2 above the torque bound {a_max:.2f}"
    ratio = reach[0.05] / reach[0.1]
    assert 1.7 < ratio < 2.3, f"time-to-speed ratio {ratio:.2f} for half the stall torque"


def test_pi_loop_tracks_a_speed_step(make_sim):
    sim = make_sim(one_robot())
    drive(sim, 0.0, 0.0, 0.3)
    states = drive(sim, 0.25, 0.0, 2.0)
    v = np.array([forward_speed(s) for s in states])
    t = np.arange(1, len(v) + 1) / sim.scn.physics.control_hz
    settled = t > 0.5
    assert np.all(np.abs(v[settled] - 0.25) < 0.0125), "not within 5 % after 0.5 s"
    assert v.max() < 0.25 * 1.2, f"overshoot to {v.max():.3f} m/s"
    # The loop runs on encoder counts: over the last second they account for the distance
    # travelled to within a count per side (no slip when driving straight).
    cpm = sim.scn.robots[0].model.encoder.counts_per_m
    travelled = (states[-1].counts[0] - states[-101].counts[0]) / cpm
    dx = np.linalg.norm(states[-1].pose[0, :2] - states[-101].pose[0, :2])
    assert np.all(np.abs(travelled - dx) < 1.5 / cpm)


def test_watchdog_stops_a_robot_whose_commands_stop(make_sim):
    sim = make_sim(one_robot())
    drive(sim, 0.3, 0.0, 1.5)
    wd = sim.scn.robots[0].model.firmware.watchdog_s
    before = coast(sim, wd * 0.8)
    # The firmware holds the last command until the watchdog fires ...
    assert forward_speed(before[-1]) > 0.25
    assert not before[-1].watchdog_tripped[0]
    after = coast(sim, 1.5)
    assert after[-1].watchdog_tripped[0]
    # Stopped: it goes nowhere. (The PI loop holding zero speed on a 193 counts/ft encoder
    # hunts by about a count, a few mm, as such firmware does.)
    moved = np.hypot(*(after[-1].pose[0, :2] - after[-50].pose[0, :2]))
    assert moved < 0.005, f"still moving: {moved * 1000:.1f} mm in the last 0.5 s"
    assert abs(np.mean([forward_speed(s) for s in after[-50:]])) < 0.005
    assert sim.fw.trips[0] == 1
    # ... and a fresh command revives it.
    states = drive(sim, 0.3, 0.0, 1.0)
    assert forward_speed(states[-1]) > 0.25


def test_an_obstacle_stops_the_robot(make_sim):
    obstacle = {"id": "wall", "position_m": [1.0, 0.0], "radius_m": 0.2}
    sim = make_sim(one_robot(obstacles=[obstacle]))
    states = drive(sim, 0.3, 0.0, 8.0)
    x = local(states[-1].pose[0])[0]
    # Chassis front is 0.14 m ahead of the centre: it stops against the cylinder's face.
    assert x < 1.0 - 0.2 - 0.1, f"robot passed through the obstacle (x = {x:.3f})"
    assert x > 0.5
    assert abs(forward_speed(states[-1])) < 0.02
    events = [c for s in states for c in s.contacts]
    assert events and events[0].kind == "robot-obstacle" and events[0].b == "wall"
    # Pushing against it, the motors sit at their limit.
    assert states[-1].at_limit_frac[0] > 0.5


def test_same_seed_gives_bit_identical_trajectories(make_sim):
    def trajectory(seed):
        scn = one_robot(seed=seed)
        sim = make_sim(scn)
        out = []
        for v, w in ((0.3, 0.0), (0.1, 0.8), (0.0, -1.0)):
            for s in drive(sim, v, w, 1.0):
                out.append(np.concatenate([s.pose[0], s.counts[0], [s.gyro_radps[0]]]))
        return np.array(out)
    a, b, c = trajectory(3), trajectory(3), trajectory(4)
    assert np.array_equal(a, b)
    # The seed drives the gyro noise: another seed gives other readings, same physics.
    assert not np.array_equal(a[:, 5], c[:, 5])
    assert np.array_equal(a[:, :3], c[:, :3])
