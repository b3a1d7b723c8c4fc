"""`testbed sweep` end to end on this machine: real `testbed run` children, interrupted with
Ctrl-C, resumed, changed and resumed again, and its tables checked against the run folders."""

import csv
import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import yaml
from progress_helpers import wait_for

ROOT = Path(__file__).resolve().parents[2]
CALIBRATION = ROOT / "scenarios" / "calibration" / "drive_calibration.yaml"
# The second is never measured here (one robot: null): its column stays, empty, in the sweep's order.
METRICS = ["robots.r0.distance_travelled_m", "robots.r0.min_distance_to_robot_m", "robots.r0.peak_speed_mps"]


def _sweep_file(tmp_path, speeds):
    f = tmp_path / "speeds.yaml"
    f.write_text(yaml.safe_dump({
        "scenario": str(CALIBRATION), "set": {"duration_s": 1.5, "expect": []}, "seeds": [1, 2], "recording": False,
        "grid": {"robots.r0.script": [[[10.0, v, 0.0]] for v in speeds]}, "metrics": METRICS}, sort_keys=False))
    return f


def _sweep(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "testbed", "sweep", *map(str, args), "--no-progress"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT, **kw)


def _rows(out):
    try:
        return list(csv.DictReader(open(out / "results.csv")))
    except FileNotFoundError:
        return []


def _mtimes(out, ids):
    return {i: (out / "runs" / i / "metrics.json").stat().st_mtime_ns for i in ids}


def test_interrupt_resume_change_resume_loses_no_finished_run(tmp_path):
    f, out = _sweep_file(tmp_path, [0.2, 0.3]), tmp_path / "out"
    proc = _sweep(f, "--out", out, "--workers", 1)
    wait_for(lambda: any(r["status"] == "ok" for r in _rows(out)) or proc.poll() is not None, 120, "a finished run")
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "continue with --resume" in err
    before = {r["run_id"]: r for r in _rows(out)}
    done = [i for i, r in before.items() if r["status"] == "ok"]
    assert 1 <= len(done) < 4, before
    assert {r["status"] for i, r in before.items() if i not in done} <= {"not_run", "interrupted"}
    stamps = _mtimes(out, done)
    walls = {i: before[i]["wall_s"] for i in done}

    again = _sweep(f, "--out", out)
    _, err = again.communicate(timeout=120)
    assert again.returncode == 2 and "--resume" in err, "an earlier sweep's folder is never cleared"

    resumed = _sweep(f, "--out", out, "--resume")
    _, err = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, err
    n_kept = int(re.search(r"(\d+) already complete", err).group(1))
    assert n_kept >= len(done)
    assert _mtimes(out, done) == stamps, "a finished run was run again"
    rows = _rows(out)
    assert [r["run_id"] for r in rows] == ["p000-s1", "p000-s2", "p001-s1", "p001-s2"]
    assert all(r["status"] == "ok" for r in rows)
    # wall_s means one thing in every row: the run's process as its sweep timed it, so a run kept
    # by --resume keeps the value its own sweep wrote (not metrics.json's wall_time_s).
    assert {r["run_id"]: r["wall_s"] for r in rows if r["run_id"] in walls} == walls

    # The table is the run folders' metrics, and the summary their spread.
    for r in rows:
        m = json.loads((out / "runs" / r["run_id"] / "metrics.json").read_text())
        assert float(r["robots.r0.distance_travelled_m"]) == m["robots"]["r0"]["distance_travelled_m"]
        # The process: its start-up (imports, the world's set-up) besides the loop that wall_time_s times.
        assert float(r["wall_s"]) > m["wall_time_s"] + 0.05, (r["wall_s"], m["wall_time_s"])
        assert (out / "scenarios" / f"{r['run_id']}.yaml").exists() and not (out / "runs" / r["run_id"] / "recording.rrd").exists()
    summary = json.loads((out / "summary.json").read_text())
    slow, fast = (p["metrics"]["robots.r0.distance_travelled_m"] for p in summary["points"])
    d = [float(r["robots.r0.distance_travelled_m"]) for r in rows]
    assert slow["count"] == fast["count"] == 2 and slow["mean"] == (d[0] + d[1]) / 2
    assert fast["min"] > slow["max"], "the faster script drives further"
    assert summary["points"][1]["params"] == {"robots.r0.script": [[10.0, 0.3, 0.0]]}
    assert (out / "summary.png").stat().st_size > 10_000
    table = (out / "summary.md").read_text().splitlines()
    assert len(table) == 2 + 2 and table[2].startswith("| [[10.0, 0.2, 0.0]] | 2/2 | ")
    assert table[0].split(" | ")[2:] == ["`robots.r0.distance_travelled_m`", "`robots.r0.min_distance_to_robot_m`",
                                          "`robots.r0.peak_speed_mps` |"]
    assert all(row.split(" | ")[3] == "–" for row in table[2:])

    # Change one point: only its runs are redone (the hash of the resolved scenario, not the id).
    f = _sweep_file(tmp_path, [0.2, 0.25])
    stamps = _mtimes(out, [r["run_id"] for r in rows])
    changed = _sweep(f, "--out", out, "--resume")
    _, err = changed.communicate(timeout=300)
    assert changed.returncode == 0, err
    now = _mtimes(out, stamps)
    assert [i for i in stamps if now[i] != stamps[i]] == ["p001-s1", "p001-s2"]
    assert "2 already complete" in err
    kept = {r["run_id"]: r["wall_s"] for r in rows if r["run_id"] in ("p000-s1", "p000-s2")}
    assert {r["run_id"]: r["wall_s"] for r in _rows(out) if r["run_id"] in kept} == kept, "resumed twice, still the same"


# `testbed sweep` whose runs are real `testbed run`s that leave a mark once their tick loop is under
# way, so a test can interrupt a run mid-flight on that event rather than after a guessed time.
_SWEEP_WITH_MARKS = """
import sys
import testbed.sweep.backends as backends
from testbed.cli import main
child, marks = sys.argv[1], sys.argv[2]
plain = backends.testbed_run_argv
backends.testbed_run_argv = lambda scenario, out, extra: [sys.executable, child, marks, *plain(scenario, out, extra)[3:]]
sys.exit(main(sys.argv[3:]))
"""
_RUN_WITH_MARK = """
import sys
from pathlib import Path
import testbed.runner as runner
from testbed.cli import main
marks = Path(sys.argv.pop(1))
mark = marks / Path(sys.argv[sys.argv.index("--out") + 1]).name
plain = runner.run_ticks

class Marking:
    def __init__(self, clock):
        self.clock = clock
    def __getattr__(self, name):
        return getattr(self.clock, name)
    def end(self, k):
        self.clock.end(k)
        if k == 10:
            mark.touch()

runner.run_ticks = lambda sim, n, clock, participants, bar=None: plain(sim, n, Marking(clock), participants, bar)
sys.exit(main(sys.argv[1:]))
"""


def test_a_run_under_way_when_the_sweep_is_interrupted_is_labelled_interrupted_and_resume_reruns_it(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump({"scenario": str(CALIBRATION), "set": {"duration_s": 30.0, "expect": []},
                                 "seeds": [1, 2], "recording": False, "metrics": METRICS}))
    out, marks = tmp_path / "out", tmp_path / "marks"
    marks.mkdir()
    (tmp_path / "sweep.py").write_text(_SWEEP_WITH_MARKS)
    (tmp_path / "run.py").write_text(_RUN_WITH_MARK)
    proc = subprocess.Popen([sys.executable, str(tmp_path / "sweep.py"), str(tmp_path / "run.py"), str(marks), "sweep",
                             str(f), "--out", str(out), "--workers", "1", "--no-progress"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    wait_for(lambda: (marks / "s1").exists() or proc.poll() is not None, 180, "the first run's tenth tick")
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    m = json.loads((out / "runs" / "s1" / "metrics.json").read_text())
    assert m["interrupted"] is True and 0.1 <= m["sim_time_s"] < 30.0, m
    rows = {r["run_id"]: r for r in _rows(out)}
    assert rows["s1"]["status"] == "interrupted", rows["s1"]
    assert "exit 130" in rows["s1"]["error"] and float(rows["s1"]["wall_s"]) > m["wall_time_s"]
    assert rows["s2"]["status"] == "not_run" and rows["s2"]["wall_s"] == "" and not (out / "runs" / "s2").exists()
    assert "1 interrupted, 1 not_run" in err

    resumed = _sweep(f, "--out", out, "--resume")
    _, err = resumed.communicate(timeout=600)
    assert resumed.returncode == 0, err
    assert "0 already complete" in err, "the interrupted run was kept as if it had finished"
    m = json.loads((out / "runs" / "s1" / "metrics.json").read_text())
    assert m["interrupted"] is False and abs(m["sim_time_s"] - 30.0) < 1e-6
    assert [r["status"] for r in _rows(out)] == ["ok", "ok"]


def test_a_failing_run_is_recorded_and_the_sweep_goes_on(tmp_path):
    # A run that cannot be written (its folder is a file) fails; the other runs still run.
    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump({"scenario": str(CALIBRATION), "set": {"duration_s": 0.5}, "seeds": [1, 2],
                                 "recording": False, "metrics": METRICS}))
    out = tmp_path / "out"
    (out / "runs").mkdir(parents=True)
    (out / "plan.json").write_text("{}")
    (out / "runs" / "s1").write_text("in the way")
    proc = _sweep(f, "--out", out, "--resume")
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 3, err
    rows = {r["run_id"]: r for r in _rows(out)}
    assert rows["s1"]["status"] == "bad_input" and "exit 2" in rows["s1"]["error"]
    assert "not a folder" in rows["s1"]["error"]
    assert rows["s2"]["status"] == "ok" and float(rows["s2"]["robots.r0.peak_speed_mps"]) > 0
    assert "run s1 bad_input" in err


def test_resume_reads_a_finished_run_under_todays_schema(tmp_path):
    # A key added to the schema since a run finished (its default is what that run ran) keeps the
    # run; a value that differs from what the sweep now asks makes it stale.
    from testbed.runner import run_scenario
    from testbed.scenario import load_scenario
    from testbed.sweep.command import finished
    from testbed.sweep.plan import plan
    from testbed.sweep.spec import load_sweep

    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump({"scenario": str(CALIBRATION), "set": {"duration_s": 0.3}, "seeds": [1],
                                 "recording": False, "metrics": METRICS}))
    (run,) = plan(load_sweep(f), f)
    folder = tmp_path / "runs" / run.run_id
    run_scenario(load_scenario(CALIBRATION, list(run.overrides)), folder, progress=False)
    assert finished(tmp_path, run) is not None
    resolved = folder / "scenario.resolved.yaml"
    text = resolved.read_text()
    assert "  transport: udp\n" in text
    resolved.write_text(text.replace("  transport: udp\n", ""))  # as written before the key existed
    assert finished(tmp_path, run) is not None, "a key added since, at its default, made a finished run stale"
    resolved.write_text(text.replace("duration_s: 0.3", "duration_s: 0.4"))
    assert finished(tmp_path, run) is None, "a run of another scenario was taken as finished"


def test_a_folder_that_says_interrupted_labels_its_run_when_the_backend_could_not(tmp_path, monkeypatch):
    # A backend that is stopped before it reports a run (a cancelled Ray task) leaves that run's
    # folder as the only witness: a run of this scenario, interrupted part way.
    import io

    import testbed.runner as runner
    import testbed.sweep.command as command
    from testbed.scenario import load_scenario
    from testbed.sweep.plan import plan
    from testbed.sweep.spec import load_sweep

    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump({"scenario": str(CALIBRATION), "set": {"duration_s": 0.4, "expect": []}, "seeds": [1],
                                 "recording": False, "metrics": METRICS}))
    (run,) = plan(load_sweep(f), f)
    out = tmp_path / "out"
    plain = runner.run_ticks

    def stopped_half_way(sim, n_ticks, clock, participants, bar=None):
        plain(sim, n_ticks // 2, clock, participants, bar)
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "run_ticks", stopped_half_way)
    runner.run_scenario(load_scenario(CALIBRATION, list(run.overrides)), out / "runs" / run.run_id, progress=False)
    monkeypatch.setattr(runner, "run_ticks", plain)
    assert command.finished(out, run) is None
    assert command.interrupted_run(out, run)["sim_time_s"] < 0.4

    def interrupted_before_reporting(*args, **kwargs):
        raise KeyboardInterrupt

    (out / "plan.json").write_text("{}")
    monkeypatch.setattr(command, "run_local", interrupted_before_reporting)
    assert command.run_sweep(f, out, resume=True, progress=False, stream=io.StringIO()) == 130
    [row] = _rows(out)
    assert row["status"] == "interrupted" and float(row["robots.r0.distance_travelled_m"]) > 0, row

    # The folder of another scenario says nothing about this run.
    resolved = out / "runs" / run.run_id / "scenario.resolved.yaml"
    resolved.write_text(resolved.read_text().replace("duration_s: 0.4", "duration_s: 0.5"))
    assert command.interrupted_run(out, run) is None
