"""The sweep file and its plan: every problem named by its path before anything runs; the
points, ids, draws and hashes a sweep expands to."""

from pathlib import Path

import pytest
import yaml

from testbed.sweep.plan import override, plan, points
from testbed.sweep.spec import SweepError, SweepSpec, load_sweep

ROOT = Path(__file__).resolve().parents[2]
CALIBRATION = ROOT / "scenarios" / "calibration" / "drive_calibration.yaml"


def _write(tmp_path, data, name="s.yaml"):
    f = tmp_path / name
    f.write_text(yaml.safe_dump(data, sort_keys=False))
    return f


@pytest.mark.parametrize("data, where, what", [
    ({"scenario": "a.yaml", "scenarios": ["b.yaml"]}, "(top level)", "exactly one of `scenario`"),
    ({"scenario": "a.yaml", "zip": {"a": [1, 2], "b": [1]}}, "(top level)", "one length"),
    ({"scenario": "a.yaml", "grid": {"a": []}}, "grid", "a: no values"),
    ({"scenario": "a.yaml", "grid": {"seed": [1, 2]}}, "(top level)", "under `seeds`"),
    ({"scenario": "a.yaml", "grid": {"x": [1]}, "set": {"x": 2}}, "(top level)", "x: varied in more than one place"),
    ({"scenario": "a.yaml", "seeds": {"start": 1}}, "seeds.SeedRange.count", "required key is missing"),
    ({"scenario": "a.yaml", "seeds": [1, 1]}, "(top level)", "repeated"),
    ({"scenario": "a.yaml", "random": {"count": 2, "params": {"x": {"uniform": [1, 0]}}}}, "random.params.x", "below high"),
    ({"scenario": "a.yaml", "random": {"count": 2, "params": {"x": {"uniform": [0, 1], "choice": [1]}}}}, "random.params.x", "exactly one"),
    ({"scenario": "a.yaml", "random": {"count": 2, "params": {"x": {"loguniform": [0, 1]}}}}, "random.params.x", "> 0"),
    ({"scenario": "a.yaml", "grids": {}}, "grids", "unknown key"),
])
def test_a_bad_sweep_file_names_the_field(tmp_path, data, where, what):
    with pytest.raises(SweepError) as e:
        load_sweep(_write(tmp_path, data))
    line = next(ln for ln in str(e.value).splitlines() if ln.strip().startswith(where))
    assert what in line, str(e.value)


def test_every_run_is_validated_and_named_before_anything_runs(tmp_path):
    f = _write(tmp_path, {"scenario": str(CALIBRATION), "seeds": [1, 2],
                          "grid": {"physics.hz": [200, -5], "outputs.record_hz": [50]},
                          "metrics": ["robots.r0.distance_travelled_m", "robots.r0.distance_travelld_m"]})
    with pytest.raises(SweepError) as e:
        plan(load_sweep(f), f)
    text = str(e.value)
    assert "run p001-s1 (physics.hz=-5, outputs.record_hz=50)" in text and "run p001-s2" in text
    assert "physics.hz" in text.split("run p001-s1", 1)[1]
    assert "p000" not in text, "the valid point is not named"
    assert "metrics[1]" in text and "did you mean robots.r0.distance_travelled_m" in text
    assert "metrics[0]" not in text


def test_points_combine_scenarios_grid_zip_and_draws_and_ids_are_unique(tmp_path):
    other = tmp_path / "other.yaml"
    other.write_text(CALIBRATION.read_text().replace("name: drive_calibration", "name: other"))
    spec_data = {"scenarios": [str(CALIBRATION), str(other)], "seeds": {"start": 3, "count": 2},
                 "set": {"duration_s": 1.0},
                 "grid": {"physics.hz": [200, 400]},
                 "zip": {"robots.r0.pose": [[1.0, 2.5, 0.0], [1.0, 2.0, 0.5]], "outputs.record_hz": [50, 25]}}
    f = _write(tmp_path, spec_data)
    spec = load_sweep(f)
    pts = points(spec, f)
    assert len(pts) == 2 * 2 * 2
    assert pts[0].params == {"scenario": "drive_calibration", "physics.hz": 200, "robots.r0.pose": [1.0, 2.5, 0.0], "outputs.record_hz": 50}
    runs = plan(spec, f)
    assert len(runs) == 16 and len({r.run_id for r in runs}) == 16
    assert runs[0].run_id == "drive_calibration-p000-s3" and runs[-1].run_id == "other-p003-s4"
    assert spec.varied() == ["scenario", "physics.hz", "robots.r0.pose", "outputs.record_hz"]
    # The resolved scenario holds what the point says: a list survives as a list.
    loaded = yaml.safe_load(runs[2].scenario_text)
    assert loaded["robots"][0]["pose"] == [1.0, 2.0, 0.5] and loaded["seed"] == 3 and loaded["duration_s"] == 1.0
    assert len({r.scenario_hash for r in runs}) == 16, "each run's scenario differs: so do the hashes"


def test_random_draws_are_reproducible_and_inside_their_ranges(tmp_path):
    data = {"scenario": str(CALIBRATION),
            "random": {"count": 20, "seed": 7, "params": {"physics.hz": {"choice": [200, 400]},
                                                          "outputs.record_hz": {"integers": [10, 20]},
                                                          "duration_s": {"uniform": [1.0, 2.0]},
                                                          "outputs.flush_every_s": {"loguniform": [0.5, 8.0]}}}}
    f = _write(tmp_path, data)
    a, b = points(load_sweep(f), f), points(load_sweep(f), f)
    assert [p.params for p in a] == [p.params for p in b]
    hz = {p.params["physics.hz"] for p in a}
    assert hz == {200, 400}
    assert all(10 <= p.params["outputs.record_hz"] <= 20 for p in a)
    assert all(1.0 <= p.params["duration_s"] < 2.0 for p in a)
    assert all(0.5 <= p.params["outputs.flush_every_s"] < 8.0 for p in a)
    data["random"]["seed"] = 8
    f2 = _write(tmp_path, data, "s2.yaml")
    assert [p.params for p in points(load_sweep(f2), f2)] != [p.params for p in a]


def test_an_override_keeps_the_type_of_its_value():
    assert override("a.b", "gsr") == 'a.b="gsr"'
    assert override("a", [1.0, 2]) == "a=[1.0, 2]"
    assert override("a", True) == "a=true"
    assert override("a", None) == "a=null"


def test_every_shipped_sweep_plans_and_a_command_line_override_reaches_every_run():
    for f in sorted((ROOT / "sweeps").glob("*.yaml")):
        spec = load_sweep(f)
        runs = plan(spec, f)
        assert len(runs) == len(points(spec, f)) * len(spec.seed_list()), f
        assert len(spec.seed_list()) >= (20 if "tracking" in f.name else 10 if "thesis" in f.name else 3), f
    f = ROOT / "sweeps" / "mocap_latency.yaml"
    runs, short = plan(load_sweep(f), f), plan(load_sweep(f), f, ["duration_s=2"])
    assert all(yaml.safe_load(r.scenario_text)["duration_s"] == 2 for r in short)
    assert {r.scenario_hash for r in short}.isdisjoint(r.scenario_hash for r in runs), "--resume must not take one for the other"


def test_a_command_line_set_wins_over_the_sweep_files_recording_and_set():
    # Every shipped sweep turns recordings off; `--set outputs.recording=true` turns them back on.
    f = ROOT / "sweeps" / "mocap_latency.yaml"
    spec = load_sweep(f)
    assert spec.recording is False
    quiet, recorded = plan(spec, f), plan(spec, f, ["outputs.recording=true", "duration_s=3"])
    assert not any(yaml.safe_load(r.scenario_text)["outputs"]["recording"] for r in quiet)
    assert all(yaml.safe_load(r.scenario_text)["outputs"]["recording"] for r in recorded)
    assert all(yaml.safe_load(r.scenario_text)["duration_s"] == 3 for r in recorded)  # over the file's `set`


def test_the_docs_sweep_example_plans(tmp_path):
    text = (ROOT / "docs" / "sweeps.md").read_text()
    block = text[text.index("# Many runs"):].split("```yaml\n", 1)[1].split("```", 1)[0]
    f = ROOT / "sweeps" / "docs_example.yaml"  # where its relative scenario path points from
    spec = SweepSpec.model_validate(yaml.safe_load(block))
    assert spec.seed_list() == [1, 2, 3]
    runs = plan(spec.model_copy(update={"seeds": [1]}), f)  # every point is valid; its seeds change nothing of that
    assert len(runs) == 4 * 2 * 8


def test_an_unknown_metric_is_named_when_every_run_is_invalid_too(tmp_path):
    # No run validates, but what decides a run's metrics does: the metric is judged all the same.
    f = _write(tmp_path, {"scenario": str(CALIBRATION), "set": {"physics.hz": -5},
                          "metrics": ["robots.r0.distance_travelld_m"]})
    with pytest.raises(SweepError) as e:
        plan(load_sweep(f), f)
    text = str(e.value)
    assert text.startswith(f"{f}: 2 problem(s), nothing was run\n"), text
    assert "\n  run s1 (the base scenario): " in text and "physics.hz" in text
    assert "\n  metrics[0]: no run of this scenario has the metric 'robots.r0.distance_travelld_m'" in text


def test_check_sweep_reports_the_file_and_its_runs_problems_in_one_pass(tmp_path):
    from testbed.sweep.plan import check_sweep
    f = _write(tmp_path, {"scenario": str(CALIBRATION), "recordings": False, "set": {"physics.hz": -5},
                          "metrics": ["robots.r0.distance_travelld_m"]})
    with pytest.raises(SweepError) as e:
        check_sweep(f)
    lines = str(e.value).splitlines()
    assert lines[0] == f"{f}: 3 problem(s), nothing was run"
    assert lines[1] == "  recordings: unknown key"
    assert any(ln.startswith("  run s1 (the base scenario): ") for ln in lines)
    assert any(ln.startswith("  metrics[0]: ") for ln in lines)
    # A problem that changes which runs there are stops there: the runs are not guessed at.
    g = _write(tmp_path, {"scenario": str(CALIBRATION), "seeds": [1, 1], "metrics": ["nope"]}, "g.yaml")
    with pytest.raises(SweepError) as e:
        check_sweep(g)
    assert str(e.value).splitlines() == [f"{g}: 1 problem(s), nothing was run", "  (top level): seeds: repeated ([1, 1])"]
    spec, runs = check_sweep(ROOT / "sweeps" / "mocap_latency.yaml", ["duration_s=2"])
    assert len(runs) == 12 and all(yaml.safe_load(r.scenario_text)["duration_s"] == 2 for r in runs)
