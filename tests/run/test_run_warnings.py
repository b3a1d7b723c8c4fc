"""The warnings block: what made a run degraded, from its metrics (pure)."""

from testbed.run_warnings import format_warnings, run_warnings


def agent(**kw):
    return {"deadline_misses": 0, "halts": 0, "halted_at_end": False, "halt_reason_at_end": "none",
            "yaw_rejections": 0, **kw}


CLEAN = {"robots": {"r0": {"agent": agent(), "watchdog_trips": 0}, "s": {"watchdog_trips": 0}},
         "process_events": [], "stale_commands_dropped": 0,
         "datagram_counters": {"sim": {"received": 10, "accepted": 10, "sent": 5, "foreign": 0, "malformed": 0}}}


def test_a_clean_run_has_no_warnings():
    assert run_warnings(CLEAN) == [] and format_warnings([]) == ""


def test_each_kind_of_degradation_is_one_sentence():
    m = {**CLEAN, "error": None,
         "process_events": [{"t_s": 5.25, "process": "agent r0", "event": "exited with code -9"}],
         "robots": {"r0": {"agent": agent(deadline_misses=3, halts=1, halted_at_end=True, halt_reason_at_end="mocap_stale",
                                          yaw_rejections=7, mocap_gate_rejections=2, relocks=1), "watchdog_trips": 1}},
         "stale_commands_dropped": 2,
         "datagram_counters": {"sim": {"received": 12, "accepted": 10, "sent": 5, "foreign": 1, "malformed": 1}},
         "tracking": {"tracks_rejected": 4}}
    w = run_warnings(m, ["coverage.enabled is true but ..."])
    assert w == [
        "agent r0 exited with code -9 at t = 5.25 s",
        "robot r0: 3 deadline misses (its agent's COMMAND came late or not at all)",
        "robot r0: its agent halted it 1 time(s), halted at the end (mocap_stale)",
        "robot r0: 7 mocap poses rejected by the agent's yaw gate",
        "robot r0: 2 mocap poses rejected by the agent's innovation gate",
        "robot r0: the agent lost its mocap lock and relocked 1 time(s)",
        "robot r0: firmware watchdog stopped it 1 time(s) (no fresh command for its watchdog_s)",
        "2 COMMANDs for another tick dropped (lockstep)",
        "sim: datagrams dropped or failed: 1 foreign, 1 malformed",
        "tracking: 4 TRACK estimates rejected (not a valid covariance)",
        "scenario: coverage.enabled is true but ...",
    ]
    assert format_warnings(w).splitlines()[0] == "warnings (11):"
