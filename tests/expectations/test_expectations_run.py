"""Expectations on real runs: `testbed run`'s exit code and lines, `testbed test` with JUnit
XML, the Python API and its pytest fixture, the worker pool's core budget."""

import json
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

from testbed import exit_codes
from testbed.api import run
from testbed.batch import Job, run_jobs
from testbed.cli import main

ROOT = Path(__file__).resolve().parents[2]

# One scripted robot, 1.5 s: 0.3 m/s straight ahead, in process (a few seconds per run).
STRAIGHT = {
    "name": "straight", "duration_s": 1.5, "outputs": {"recording": False},
    "robots": [{"id": "r0", "pose": [1.0, 2.5, 0.0], "script": [[10, 0.3, 0.0]]}],
    "expect": [
        {"metric": "robots.r0.contacts", "op": "==", "value": 0, "message": "no contact"},
        {"metric": "series.robots.r0.speed_mps", "op": ">", "value": 0.25, "when": "eventually", "before_s": 1.0},
        {"metric": "series.robots.r0.speed_mps", "op": "<", "value": 0.35, "after_s": 0.5},
    ],
}


def write(tmp_path, name, data):
    p = tmp_path / f"{name}.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def test_run_exits_0_when_every_expectation_holds_and_5_when_one_fails(tmp_path, capsys):
    good = write(tmp_path, "good", STRAIGHT)
    assert main(["run", str(good), "--out", str(tmp_path / "g"), "--no-progress"]) == exit_codes.OK
    out, err = capsys.readouterr()
    assert json.loads(out)["expectations"] == {"passed": 3, "failed": 0, "skipped": 0}
    assert "expect[0] PASS: robots.r0.contacts == 0: measured 0 - no contact" in err
    m = json.loads((tmp_path / "g" / "metrics.json").read_text())
    assert [r["status"] for r in m["expectations"]["results"]] == ["pass", "pass", "pass"]
    # A gain broken on the command line: the robot is slower, the check fails with the value and time.
    code = main(["run", str(good), "--out", str(tmp_path / "b"), "--no-progress", "--set", "robots.r0.script=[[10, 0.2, 0.0]]"])
    assert code == exit_codes.EXPECTATIONS_FAILED
    _, err = capsys.readouterr()
    line = next(ln for ln in err.splitlines() if ln.startswith("expect[1] FAIL"))
    assert "series.robots.r0.speed_mps > 0.25: measured 0.2" in line and "never met in the window" in line
    assert "at t = " in line
    assert (tmp_path / "b" / "series.npz").exists()


def test_failed_expectations_come_before_strict_warnings_and_after_an_interrupt():
    base = {"interrupted": False, "error": None, "warnings": ["w"], "expectations": {"failed": 1}}
    assert exit_codes.of_run(base, strict=True) == exit_codes.EXPECTATIONS_FAILED
    assert exit_codes.of_run({**base, "expectations": {"failed": 0}}, strict=True) == exit_codes.WARNINGS
    assert exit_codes.of_run({**base, "expectations": {"failed": 0}}) == exit_codes.OK
    assert exit_codes.of_run({**base, "error": "lost the mocap"}) == exit_codes.RUN_FAILED
    assert exit_codes.of_run({**base, "interrupted": True}) == exit_codes.INTERRUPTED
    assert len({exit_codes.OK, exit_codes.CRASH, exit_codes.BAD_INPUT, exit_codes.RUN_FAILED, exit_codes.WARNINGS,
                exit_codes.EXPECTATIONS_FAILED, exit_codes.INTERRUPTED}) == 7


def test_testbed_test_runs_what_has_expectations_and_writes_junit(tmp_path):
    cases = tmp_path / "cases"
    cases.mkdir()
    write(cases, "passes", STRAIGHT)
    write(cases, "fails", {**STRAIGHT, "name": "fails", "robots": [{**STRAIGHT["robots"][0], "script": [[10, 0.2, 0.0]]}]})
    write(cases, "no_expectations", {k: v for k, v in STRAIGHT.items() if k != "expect"})
    out, junit = tmp_path / "out", tmp_path / "junit.xml"
    proc = subprocess.run([sys.executable, "-m", "testbed", "test", str(cases), "--out", str(out), "--junit", str(junit),
                           "--duration", "1.2"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == exit_codes.EXPECTATIONS_FAILED, proc.stderr
    assert "2 scenario tests" in proc.stderr and "1 passed, 1 failed, 0 errors" in proc.stderr
    suite = ET.parse(junit).getroot()
    assert suite.tag == "testsuite" and suite.get("tests") == "2" and suite.get("failures") == "1"
    by_name = {tc.get("name"): tc for tc in suite.iter("testcase")}
    assert set(by_name) == {"passes", "fails"}
    failure = by_name["fails"].find("failure")
    assert failure is not None and by_name["passes"].find("failure") is None
    assert "series.robots.r0.speed_mps > 0.25: measured 0.2" in failure.text and "at t = " in failure.text
    # The failing run's folder is kept (with --duration applied), the passing one's removed.
    m = json.loads((out / "cases" / "fails" / "metrics.json").read_text())
    assert m["sim_time_s"] == pytest.approx(1.2)
    assert not (out / "cases" / "passes").exists()
    # The report names only what is still there: the failing run's folder and log, and says that
    # the passing one's were removed instead of naming them.
    failing_out, passing_out = by_name["fails"].find("system-out").text, by_name["passes"].find("system-out").text
    assert f"run folder: {out / 'cases' / 'fails'}\n" in failing_out and (out / "cases" / "fails.log").exists()
    assert f"log: {out / 'cases' / 'fails.log'}" in failing_out
    assert "run folder and log not kept" in passing_out and "--keep-passing" in passing_out
    assert str(out / "cases" / "passes") not in passing_out and not (out / "cases" / "passes.log").exists()
    # -k selects by name.
    proc = subprocess.run([sys.executable, "-m", "testbed", "test", str(cases), "--out", str(out), "-k", "pass"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == exit_codes.OK and "1 scenario tests" in proc.stderr, proc.stderr


def test_testbed_test_refuses_a_broken_test_before_running_anything(tmp_path, capsys):
    write(tmp_path, "passes", STRAIGHT)
    write(tmp_path, "broken", {**STRAIGHT, "expect": [{"metric": "robots.r9.contacts", "op": "==", "value": 0}]})
    code = main(["test", str(tmp_path), "--out", str(tmp_path / "out")])
    assert code == exit_codes.BAD_INPUT
    assert "expect[0].metric: no run of this scenario has the metric 'robots.r9.contacts'" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_a_run_that_does_not_finish_is_an_error_not_a_failure(tmp_path):
    # An outside robot that never says HELLO: the run cannot start (testbed run exits 3).
    from testbed.runtime.ports import free_udp_port
    write(tmp_path, "nobody", {**STRAIGHT, "robots": [{"id": "r0", "pose": [1.0, 2.5, 0.0], "drive": "external",
                                                       "agent": {"port": free_udp_port("127.0.0.1")}}],
                               "runtime": {"external_wait_s": 0.5}})
    junit = tmp_path / "j.xml"
    proc = subprocess.run([sys.executable, "-m", "testbed", "test", str(tmp_path), "--out", str(tmp_path / "out"),
                           "--junit", str(junit)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == exit_codes.RUN_FAILED, proc.stderr
    [tc] = ET.parse(junit).getroot().iter("testcase")
    assert tc.find("error") is not None and f"exited {exit_codes.RUN_FAILED}" in tc.find("error").text


def test_testbed_test_inprocess_runs_in_process_what_can(tmp_path):
    # An agent scenario runs in-process; one with an outside robot cannot, and keeps UDP (where
    # it waits for a HELLO that never comes and ends as an error, as without --inprocess).
    from testbed.runtime.ports import free_udp_port
    import shutil
    shutil.copy(ROOT / "scenarios" / "runtime" / "waypoints3.yaml", tmp_path / "agents.yaml")
    write(tmp_path, "outside", {**STRAIGHT, "robots": [{"id": "r0", "pose": [1.0, 2.5, 0.0], "drive": "external",
                                                        "agent": {"port": free_udp_port("127.0.0.1")}}],
                                "runtime": {"external_wait_s": 0.5}})
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "testbed", "test", str(tmp_path / "agents.yaml"), str(tmp_path / "outside.yaml"),
                           "--out", str(out), "--duration", "2.5", "--inprocess", "--keep-passing"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == exit_codes.RUN_FAILED, proc.stderr
    m = json.loads((out / "agents" / "metrics.json").read_text())
    assert m["transport"] == "inprocess" and m["error"] is None
    assert "external agent(s) ['r0'] did not say HELLO" in (out / "outside.log").read_text()


def test_the_python_api(tmp_path):
    result = run(STRAIGHT, tmp_path / "a", set={"duration_s": 1.2})
    assert result.passed and result.exit_code == exit_codes.OK, result.report()
    assert result.metric("sim_time_s") == pytest.approx(1.2)
    assert result.metric("final_poses.r0.0") > 1.2
    t, v = result.series("series.robots.r0.speed_mps")
    assert len(t) == 120 and v.max() < 0.35
    with pytest.raises(KeyError, match="did you mean peak_speed_mps"):
        result.metric("robots.r0.peak_speed")
    with pytest.raises(KeyError, match="kept no series 'series.robots.r0.x_m'"):
        result.series("series.robots.r0.x_m")
    slow = run(STRAIGHT, tmp_path / "b", set=["robots.r0.script=[[10, 0.2, 0.0]]"])
    assert not slow.passed and slow.exit_code == exit_codes.EXPECTATIONS_FAILED
    assert [o.index for o in slow.failures] == [1] and "FAIL" in slow.report()


def test_the_pytest_fixture(testbed_run):
    result = testbed_run(ROOT / "scenarios" / "push_contest.yaml", duration_s=3.5)
    assert result.metrics["sim_time_s"] == pytest.approx(3.5)
    assert result.out.name == "run1" and (result.out / "metrics.json").exists()
    # 3.5 s: they have met (about 3 s), but the weak robot is not pushed back yet, nor long at its
    # torque limit: those two expectations fail, the meeting passes.
    assert [o.metric for o in result.failures] == ["final_poses.weak.0", "robots.weak.torque_limit_fraction"], \
        result.report()
    assert testbed_run(ROOT / "scenarios" / "drive_demo.yaml", duration_s=1.0).out.name == "run2"


def test_the_pool_never_runs_more_than_its_core_budget(tmp_path):
    log = tmp_path / "events"
    # Each job only appends a line; what is checked is the pool's own accounting of what runs at once.
    script = "import sys, pathlib; pathlib.Path(sys.argv[1]).open('a').write('start\\n')"
    jobs = [Job(f"j{k}", [sys.executable, "-c", script, str(log)], cost, tmp_path / f"j{k}.log")
            for k, cost in enumerate([1.0, 1.0, 2.0, 1.0, 3.0])]
    running, peak = [0.0], [0.0]

    def started(job):
        running[0] += job.cost
        peak[0] = max(peak[0], running[0])

    def done(job):
        running[0] -= job.cost
    run_jobs(jobs, budget=2.0, on_start=started, on_done=done)
    assert all(j.returncode == 0 for j in jobs)
    # Two cores' worth at most, except a job that costs more than the budget runs alone.
    assert peak[0] == 3.0 and len(log.read_text().split("start")) - 1 == 5


def test_testbed_metrics_lists_what_expect_may_name(capsys):
    assert main(["metrics", str(ROOT / "scenarios" / "thesis" / "exp1.yaml")]) == exit_codes.OK
    names = capsys.readouterr().out.split()
    for name in ("coverage.final_coverage_error", "robots.r1.agent.deadline_misses", "series.coverage.error",
                 "series.robots.r3.nearest_obstacle_m", "final_poses.r2.0", "datagram_counters.agent-r1.replay"):
        assert name in names, name
    assert "tracking.mean_nees" not in names and "series.tracking.nees" not in names
