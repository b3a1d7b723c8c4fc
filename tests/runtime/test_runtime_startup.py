"""Start-up failures say what was waited for, in order, and which setting to raise."""

import sys

from runtime_helpers import SCENARIOS, SimClock, free_port, processes_mentioning, wait_for


def test_a_missing_outside_program_is_announced_then_named(launch):
    port = free_port()
    proc, out = launch(SCENARIOS / "external_robot.yaml", "--set", "runtime.external_wait_s=4",
                       "--set", f"robots.r0.agent.port={port}", progress=True)
    clock = SimClock(proc)
    assert proc.wait(timeout=180) == 3
    err = clock.stderr_text()
    # While waiting: for whom, where to send HELLO, where it must listen, how long is left.
    assert "waiting for the outside program of robot r0: HELLO to the simulator at 127.0.0.1:" in err
    assert f"listening on 127.0.0.1:{port}" in err and "s left" in err
    assert "external agent(s) ['r0'] did not say HELLO within 4 s" in err and "runtime.external_wait_s" in err
    assert "Traceback" not in err
    wait_for(lambda: processes_mentioning(str(out)) == [], 60, "the spawned processes to exit")


def test_spawned_processes_that_do_not_start_are_named_in_spawn_order(launch):
    # No process can import and say HELLO within 50 ms: every spawned one is late.
    proc, out = launch(SCENARIOS / "waypoints3.yaml", "--set", "runtime.startup_timeout_s=0.05")
    _, err = proc.communicate(timeout=180)
    err = err.decode()
    assert proc.returncode == 3, err
    assert "4 of 4 spawned processes did not say HELLO within 0.05 s: mocap, agent r0, agent r1, agent r2." in err
    assert "raise runtime.startup_timeout_s" in err and "Traceback" not in err
    wait_for(lambda: processes_mentioning(str(out)) == [], 60, "the spawned processes to exit")
