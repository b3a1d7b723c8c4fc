"""The command line's messages about what it was given: a bad flag's value names the flag, a
sweep file given to `validate` is checked as one (and `run` says what it is), and a set-up that
validates but is probably not meant is warned of by `validate` and in the run's warnings."""

import json
from pathlib import Path

import pytest
import yaml

from testbed import exit_codes
from testbed.cli import main

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "scenarios" / "drive_demo.yaml"
SWEEP = ROOT / "sweeps" / "mocap_latency.yaml"
CALIBRATION = ROOT / "scenarios" / "calibration" / "drive_calibration.yaml"


def run_main(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


@pytest.mark.parametrize("flags,line", [
    (["--set", "physics.hzz=500"], "--set 'physics.hzz=500': physics.hzz: unknown key"),
    (["--duration", "-3"], "--duration -3: duration_s: expected greater than 0, got -3.0"),
    (["--seed", "-2"], "--seed -2: seed: expected greater than or equal to 0, got -2"),
])
def test_a_bad_flag_value_is_blamed_on_the_flag(tmp_path, capsys, flags, line):
    code, stdout, err = run_main(capsys, "run", DEMO, "--out", tmp_path / "o", "--no-progress", *flags)
    assert code == exit_codes.BAD_INPUT and stdout == "" and not (tmp_path / "o").exists()
    assert err.splitlines() == [f"invalid command line for {DEMO} (1 problem)", f"  {line}"]


def test_validate_blames_a_set_flag_too(capsys):
    code, _, err = run_main(capsys, "validate", DEMO, "--set", "physics.hzz=500")
    assert code == exit_codes.BAD_INPUT
    assert err.splitlines() == [f"invalid command line for {DEMO} (1 problem)",
                                "  --set 'physics.hzz=500': physics.hzz: unknown key"]


def test_validate_checks_a_sweep_file_as_a_sweep(capsys):
    code, out, err = run_main(capsys, "validate", SWEEP)
    assert code == exit_codes.OK, err
    assert out.strip() == f"{SWEEP}: ok (a sweep: 12 runs, 4 points x 3 seeds)"
    assert "robots" not in err


def test_validate_reports_every_problem_of_a_sweep_file_in_one_pass(tmp_path, capsys):
    f = tmp_path / "bad_sweep.yaml"
    f.write_text(yaml.safe_dump({"scenario": str(CALIBRATION), "grids": {"physics.hz": [200]},
                                 "metrics": ["robots.r0.distance_travelld_m"]}))
    code, out, err = run_main(capsys, "validate", f)
    assert code == exit_codes.BAD_INPUT and out == ""
    lines = err.splitlines()
    assert lines[0] == f"{f}: 2 problem(s), nothing was run", err
    assert "  grids: unknown key" in lines
    assert any(ln.startswith("  metrics[0]: no run of this scenario has the metric 'robots.r0.distance_travelld_m'; "
                             "did you mean robots.r0.distance_travelled_m") for ln in lines), err


def test_validate_passes_its_set_flags_to_every_run_of_a_sweep(capsys):
    code, _, err = run_main(capsys, "validate", SWEEP, "--set", "physics.hz=-5")
    assert code == exit_codes.BAD_INPUT
    assert "12 problem(s), nothing was run" in err
    assert err.count("\n    --set 'physics.hz=-5': physics.hz: expected greater than or equal to 60, got -5") == 12, err


def test_run_says_a_sweep_file_is_one(tmp_path, capsys):
    code, stdout, err = run_main(capsys, "run", SWEEP, "--out", tmp_path / "o")
    assert code == exit_codes.BAD_INPUT and stdout == "" and not (tmp_path / "o").exists()
    assert err.splitlines() == [f"{SWEEP}: a sweep file, not a scenario: `testbed sweep {SWEEP}` runs it, "
                                f"`testbed validate {SWEEP}` checks it"]


def _far_waypoint(tmp_path) -> Path:
    f = tmp_path / "far.yaml"
    f.write_text(yaml.safe_dump({
        "name": "far", "duration_s": 0.3, "runtime": {"transport": "inprocess"}, "outputs": {"recording": False},
        "robots": [{"id": "r0", "pose": [1, 1, 0], "drive": "agent",
                    "agent": {"controller": "waypoint", "params": {"waypoints": [[40, 4]]}}}]}))
    return f


WARNING = ("robots[0].agent.params.waypoints[0] is (40, 4), outside the arena [0, 5] x [0, 5] m: "
           "robot 'r0' drives out of the arena to reach it")


def test_validate_warns_of_a_waypoint_outside_the_arena(tmp_path, capsys):
    f = _far_waypoint(tmp_path)
    code, out, err = run_main(capsys, "validate", f)
    assert code == exit_codes.OK and out.startswith(f"{f}: ok")
    assert err.splitlines() == [f"{f}: warning: {WARNING}"]


def test_a_run_lists_a_waypoint_outside_the_arena_among_its_warnings(tmp_path, capsys):
    f, out = _far_waypoint(tmp_path), tmp_path / "run"
    code, _, err = run_main(capsys, "run", f, "--out", out, "--no-progress", "--strict")
    assert code == exit_codes.WARNINGS, err
    assert f"  - scenario: {WARNING}" in err.splitlines()
    assert f"scenario: {WARNING}" in json.loads((out / "metrics.json").read_text())["warnings"]
