"""The Robotarium API on the testbed, in this process and as `testbed robotarium SCRIPT.py`:
real PyBullet physics, the simulated camera, a real Rerun recording and metrics.json."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from testbed.robotarium import api
from testbed.robotarium.session import Options

SCRIPTS = Path(__file__).resolve().parent / "scripts"
sys.path.insert(0, str(SCRIPTS))
from helpers import at_positions, uni_position_controller  # noqa: E402


@pytest.fixture
def options(tmp_path, monkeypatch):
    opts = Options(out=tmp_path / "run", seed=1, realtime=False, name="api_test")
    monkeypatch.setattr(api, "OPTIONS", opts)
    yield opts
    api.finish_all(quiet=True)


def _robotarium(n=2, **kw):
    kw.setdefault("initial_conditions", np.array([[-1.0, 1.0], [-0.5, 0.5], [0.0, np.pi]])[:, :n])
    return api.Robotarium(number_of_robots=n, sim_in_real_time=False, **kw)


def test_a_script_loop_drives_the_physics_to_its_goals_and_writes_the_run(options):
    r = _robotarium()
    goals = np.array([[-0.3, 0.3], [-0.4, 0.4]])
    x = r.get_poses()
    assert x.shape == (3, 2) and np.allclose(x[:2], r.initial_conditions[:2], atol=0.005)   # the camera's noise, mm
    assert np.allclose(np.cos(x[2] - r.initial_conditions[2]), 1.0, atol=1e-3)
    r.step()
    for _ in range(900):
        x = r.get_poses()
        if at_positions(x, goals, 0.04):
            break
        r.set_velocities(np.arange(2), uni_position_controller(x, goals))
        r.step()
    assert at_positions(x, goals, 0.04)
    rep = r.debug()
    out = options.out
    m = json.loads((out / "metrics.json").read_text())
    assert m["robotarium"] == rep and rep["passed"] and rep["iterations"] > 30
    assert {c["name"] for c in rep["checks"]} >= {"robots_too_close", "robots_outside_boundaries", "exceeded_actuator_limits",
                                                  "contacts", "mocap_frames_lost"}
    # The truth the physics ended at is where the tracker said the robots were.
    final = np.array([m["final_poses"]["r0"], m["final_poses"]["r1"]])[:, :2] - np.array([1.6, 1.0])
    assert np.allclose(final.T, x[:2], atol=0.03)
    assert (out / "recording.rrd").stat().st_size > 10_000 and (out / "scenario.resolved.yaml").exists()


def test_the_same_seed_gives_the_same_run(options, tmp_path, monkeypatch):
    finals = []
    for k in range(2):
        monkeypatch.setattr(api, "OPTIONS", Options(out=tmp_path / f"r{k}", seed=4, realtime=False, name="same"))
        r = _robotarium(1)
        for _ in range(60):
            x = r.get_poses()
            r.set_velocities([0], np.array([[0.12], [0.8]]))
            r.step()
        finals.append(x)
        r.debug()
    assert np.array_equal(finals[0], finals[1])


def test_commands_go_through_the_firmware_and_the_torque_limited_motors(options):
    r = _robotarium(1)
    speeds = []
    for _ in range(45):
        r.get_poses()
        r.set_velocities([0], np.array([[0.2], [0.0]]))
        r.step()
        speeds.append(float(np.hypot(*r._session.last_state.velocity[0, :2])))
    # Not the kinematic simulator's instant 0.2 m/s: the motors take time, then the PI loop holds it.
    assert speeds[0] < 0.19 and 0.18 < speeds[-1] < 0.21
    r.debug()


@pytest.mark.parametrize("kwargs,message", [
    ({"number_of_robots": 2.0}, "number_of_robots must be an integer"),
    ({"number_of_robots": 0}, "between 1 and 50"),
    ({"number_of_robots": 2, "initial_conditions": np.zeros((2, 2))}, "Expected a 3 x 2 array but received a 2 x 2"),
    ({"number_of_robots": 2, "initial_conditions": [[0, 0]]}, "initial_conditions must be a numpy ndarray"),
    ({"number_of_robots": 1, "show_figure": "yes"}, "show_figure must be a boolean"),
])
def test_bad_arguments_get_the_robotariums_kind_of_message(options, kwargs, message):
    with pytest.raises(AssertionError, match=message):
        api.Robotarium(**kwargs)


def test_unknown_keywords_and_unsupported_sensors_are_refused_by_name(options):
    with pytest.raises(TypeError, match="number_of_robot"):
        api.Robotarium(number_of_robot=2)
    with pytest.raises(NotImplementedError, match="use_distance_sensors"):
        api.Robotarium(number_of_robots=1, use_distance_sensors=True)


def test_the_loop_rules_and_bad_velocities(options):
    r = _robotarium()
    with pytest.raises(AssertionError, match="call get_poses before calling step"):
        r.step()
    r.get_poses()
    with pytest.raises(AssertionError, match="once per call of step"):
        r.get_poses()
    for ids, v, message in [([0, 1], np.zeros((3, 2)), "2 x N array"), ([0], np.zeros((2, 2)), "2 velocity column"),
                            ([0, 5], np.zeros((2, 2)), r"ids must be in 0\.\.1"), ([0], np.array([[np.nan], [0.0]]), "finite"),
                            (np.array([True, False]), np.zeros((2, 1)), "boolean mask")]:
        with pytest.raises(AssertionError, match=message):
            r.set_velocities(ids, v)
    r.step()
    r.debug()
    with pytest.raises(AssertionError, match="has ended"):
        r.get_poses()


def test_the_constants_scripts_read_old_and_new_names(options):
    r = _robotarium(1)
    assert r.BOUNDARIES.tolist() == [-1.6, 1.6, -1.0, 1.0] and r.boundaries == [-1.6, -1.0, 3.2, 2.0]
    assert r.time_step == r.TIME_STEP == pytest.approx(1 / 30)
    assert r.max_linear_velocity == 0.2 and r.MAX_ANGULAR_VELOCITY == pytest.approx(r.max_angular_velocity)
    assert r.number_of_robots == 1 and r.get_encoders().shape == (2, 1) and r.get_gyros().shape == (3, 1)
    r.debug()


# --- unchanged scripts: `testbed robotarium SCRIPT.py` -------------------------------------

def _cli(script, out, *args):
    return subprocess.run([sys.executable, "-m", "testbed", "robotarium", str(SCRIPTS / script), "--out", str(out), *args],
                          capture_output=True, text=True, timeout=600)


def test_a_script_written_for_rps_runs_unchanged_and_passes(tmp_path):
    p = _cli("go_to_point.py", tmp_path / "g", "--seed", "2")
    assert p.returncode == 0, p.stderr
    assert "Your script will run on the Robotarium" in p.stderr and "PASSED" in p.stderr
    final = json.loads(p.stdout.split("final", 1)[1].strip().splitlines()[0])
    assert np.allclose(np.array(final)[:2], [[-0.2, 0.3], [-0.4, 0.6]], atol=0.05)
    m = json.loads((tmp_path / "g" / "metrics.json").read_text())
    assert m["robotarium"]["passed"] and m["script_error"] is None and not m["robotarium"]["realtime"]


def test_a_collision_fails_the_checks_with_exit_5(tmp_path):
    p = _cli("collide.py", tmp_path / "c")
    assert p.returncode == 5, p.stderr
    m = json.loads((tmp_path / "c" / "metrics.json").read_text())
    by = {c["name"]: c for c in m["robotarium"]["checks"]}
    assert by["robots_too_close"]["status"] == "fail" and by["contacts"]["measured"] >= 1
    assert "will NOT run on the Robotarium" in p.stderr and "FAILED" in p.stderr


def test_a_robot_driven_out_of_the_arena_meets_its_wall_and_fails(tmp_path):
    p = _cli("into_wall.py", tmp_path / "w")
    assert p.returncode == 5, p.stderr
    m = json.loads((tmp_path / "w" / "metrics.json").read_text())
    assert any(e["kind"] == "robot-wall" for e in m["contact_events"])
    assert {c["name"]: c for c in m["robotarium"]["checks"]}["contacts"]["status"] == "fail"
    assert m["final_poses"]["r0"][0] - 1.6 < 1.6    # held inside by the wall


def test_a_script_that_raises_still_leaves_its_run_marked_failed(tmp_path):
    p = _cli("raises.py", tmp_path / "x")
    assert p.returncode == 1
    assert "RuntimeError: the script's own bug" in p.stderr
    m = json.loads((tmp_path / "x" / "metrics.json").read_text())
    assert "RuntimeError" in m["script_error"] and "raises.py:11" in m["script_error"]
    assert m["robotarium"]["passed"] is False and m["robotarium"]["iterations"] == 40
    verify = subprocess.run([str(Path(sys.executable).parent / "rerun"), "rrd", "verify", str(tmp_path / "x" / "recording.rrd")],
                            capture_output=True, text=True, timeout=300)
    assert verify.returncode == 0, verify.stderr


def test_a_script_without_debug_gets_its_report_at_exit(tmp_path):
    p = _cli("no_debug.py", tmp_path / "n")
    assert p.returncode == 0, p.stderr
    assert "PASSED" in p.stderr
    assert json.loads((tmp_path / "n" / "metrics.json").read_text())["robotarium"]["iterations"] == 30


def test_a_script_needing_the_robotariums_own_package_says_how_to_install_it(tmp_path):
    p = _cli("uses_utilities.py", tmp_path / "u")
    try:
        import rps.utilities  # noqa: F401
        pytest.skip("the Robotarium's own package is installed here")
    except ImportError:
        pass
    assert p.returncode == 2
    assert "rps.utilities is part of the Robotarium's own package" in p.stderr and "pip install" in p.stderr
    assert len([ln for ln in p.stderr.splitlines() if ln.strip()]) == 1


@pytest.mark.long
def test_the_script_draws_on_its_figure_and_realtime_keeps_the_wall_clock(tmp_path):
    p = _cli("consensus.py", tmp_path / "k")
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "k" / "figure.png").stat().st_size > 5000
    m = json.loads((tmp_path / "k" / "metrics.json").read_text())
    pos = np.array([m["final_poses"][f"r{i}"][:2] for i in range(5)])
    # They met: all within a small disc, and no two bodies touched on the way.
    assert np.max(np.hypot(*(pos - pos.mean(axis=0)).T)) < 0.45 and m["robotarium"]["passed"]
    p = _cli("no_debug.py", tmp_path / "rt", "--realtime")
    m = json.loads((tmp_path / "rt" / "metrics.json").read_text())
    assert m["robotarium"]["realtime"] and m["wall_time_s"] >= m["sim_time_s"] * 0.95


def test_a_bad_set_flag_is_refused_before_the_script_runs(tmp_path):
    p = _cli("no_debug.py", tmp_path / "b", "--set", "mocap.latency_framez=3")
    assert p.returncode == 2
    assert "--set 'mocap.latency_framez=3': mocap.latency_framez: unknown key" in p.stderr
    assert not (tmp_path / "b").exists()
