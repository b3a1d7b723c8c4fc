"""runtime.transport inprocess: the same agent and mocap nodes inside the simulator's process,
the same datagrams through queues. It must give exactly what the UDP lockstep run gives, for
every shipped scenario, and refuse what it cannot do with the field named."""

import json

import numpy as np
import pytest

from runtime_helpers import ROOT, processes_mentioning
from testbed.runner import run_scenario
from testbed.scenario import ScenarioError, load_scenario

SHIPPED = sorted(p for p in (ROOT / "scenarios").rglob("*.yaml"))
# What a run measures of the machine, not of the robots; and the datagrams that only UDP repeats
# (HELLO until START, SHUTDOWN three times over a lossy wire).
WALL_CLOCK = {"wall_time_s", "real_time_factor", "startup_s", "transport", "datagram_counters"}
# Long enough that every kind of node has done its work: gyro calibration (2 s), the first
# coverage, tracking and SLAM steps (the shorter, the less CI time: every shipped scenario, each run twice).
DURATION_S = 3.0


def _figures(m: dict) -> str:
    """metrics.json without what the machine decides; the SLAM planner's own time per step is one."""
    m = {k: v for k, v in m.items() if k not in WALL_CLOCK}
    if "slam" in m:
        m["slam"] = {k: v for k, v in m["slam"].items() if k != "plan_time_per_step_s"}
    return json.dumps(m, sort_keys=True)


def _kind(path):
    scn = load_scenario(path)
    if not scn.distributed:
        return "no agents: already in one process"
    rt = scn.runtime
    if rt.clock != "lockstep" or any(r.drive == "external" for r in scn.robots) or scn.mocap.natnet.enabled \
            or scn.mocap.extra_destinations or rt.signing.enabled:
        return "needs processes"
    return "compare"


CASES = [(p, _kind(p)) for p in SHIPPED]
COMPARED = [p for p, k in CASES if k == "compare"]
# One of each kind runs in CI (`pytest -m long`); every shipped scenario with `pytest -m slow`.
IN_CI = {"thesis/exp1.yaml", "thesis/exp5.yaml", "tracking/two_sensors.yaml", "slam/multistep3.yaml",
         "slam/circle7.yaml", "runtime/waypoints3.yaml", "runtime/mocap_link_fault.yaml"}
REFUSED = [p for p, k in CASES if k == "needs processes"]
IDS = lambda paths: [str(p.relative_to(ROOT / "scenarios")) for p in paths]  # noqa: E731


def _run(path, out, *overrides):
    scn = load_scenario(path, [f"duration_s={min(DURATION_S, load_scenario(path).duration_s)}", *overrides])
    return run_scenario(scn, out, progress=False)


@pytest.mark.parametrize("path", [pytest.param(p, marks=pytest.mark.long if n in IN_CI else pytest.mark.slow)
                                  for p, n in zip(COMPARED, IDS(COMPARED))], ids=IDS(COMPARED))
def test_an_inprocess_run_is_bit_identical_to_the_udp_lockstep_run(tmp_path, path):
    udp = _run(path, tmp_path / "udp")
    local = _run(path, tmp_path / "local", "runtime.transport=inprocess")
    assert udp["error"] is None and local["error"] is None
    assert (udp["transport"], local["transport"]) == ("udp", "inprocess")
    for rid, r in udp["robots"].items():
        if "agent" in r:
            assert r["agent"]["deadline_misses"] == 0, f"{rid}: the UDP run missed a deadline, so it proves nothing"
    # Every figure of the run, to the last bit (json floats are repr's round trip).
    assert _figures(local) == _figures(udp)
    # ... and every time series the expectations read (a run writes them when it has expectations on them).
    assert (tmp_path / "udp" / "series.npz").exists() == (tmp_path / "local" / "series.npz").exists()
    if (tmp_path / "udp" / "series.npz").exists():
        a, b = np.load(tmp_path / "udp" / "series.npz"), np.load(tmp_path / "local" / "series.npz")
        assert sorted(a.files) == sorted(b.files)
        for k in a.files:
            assert np.array_equal(a[k], b[k], equal_nan=True), k
    # The nodes' own counts of what they accepted and dropped are the same: the same bytes went
    # through the same receiver rules (HELLOs repeated until START are UDP's own).
    for who, c in udp["datagram_counters"].items():
        lc = local["datagram_counters"][who]
        for kind in c:
            if kind not in ("sent", "received", "accepted"):
                assert lc[kind] == c[kind], (who, kind)
    assert processes_mentioning(str(tmp_path / "local")) == [], "an in-process run starts no process"


@pytest.mark.parametrize("path", REFUSED, ids=IDS(REFUSED))
def test_what_needs_processes_is_refused_inprocess_with_the_field_named(path):
    with pytest.raises(ScenarioError) as e:
        load_scenario(path, ["runtime.transport=inprocess"])
    text = str(e.value)
    assert "runtime.transport inprocess" in text
    assert any(f in text for f in ("runtime.clock", "drive", "mocap.natnet.enabled", "mocap.extra_destinations",
                                   "runtime.signing.enabled")), text


def test_every_refusal_names_its_field():
    base = ROOT / "scenarios" / "runtime" / "waypoints3.yaml"
    cases = {"runtime.clock=realtime": "runtime.clock", "runtime.signing.enabled=true": "runtime.signing.enabled",
             "robots.r1.drive=external": "robots[1].drive", "mocap.natnet.enabled=true": "mocap.natnet.enabled",
             "mocap.extra_destinations=['127.0.0.1:9']": "mocap.extra_destinations"}
    for override, field in cases.items():
        with pytest.raises(ScenarioError) as e:
            load_scenario(base, ["runtime.transport=inprocess", override])
        assert f"{field}:" in str(e.value), (override, str(e.value))
    assert load_scenario(base, ["runtime.transport=inprocess"]).runtime.transport == "inprocess"


def test_a_failing_node_ends_like_a_crashed_process(tmp_path, monkeypatch):
    # An agent whose controller raises: its node ends with exit code 1 and the error in its log,
    # the simulator notices it as it notices an agent process that exited, and stops its robot.
    from testbed.runtime import agent_service

    real = agent_service.AgentService.handle

    def failing(self, d):
        if self.index == 1 and self.last_sensor_tick >= 250:
            raise RuntimeError("controller blew up")
        return real(self, d)

    monkeypatch.setattr(agent_service.AgentService, "handle", failing)
    m = _run(ROOT / "scenarios" / "runtime" / "waypoints3.yaml", tmp_path, "runtime.transport=inprocess")
    assert m["error"] is None and m["sim_time_s"] == pytest.approx(DURATION_S)
    events = m["robots"]["r1"]["agent"]["process_events"]
    assert [e["event"] for e in events] == ["exited with code 1"], events
    assert 2.5 <= events[0]["t_s"] <= 2.6
    assert "RuntimeError: controller blew up" in (tmp_path / "agent_node-1.log").read_text()
    assert m["robots"]["r0"]["agent"]["deadline_misses"] == 0, "the other agents go on"


def test_each_agent_sends_its_command_last_for_its_tick(tmp_path, monkeypatch):
    """docs/protocol.md 6.1: COMMAND(k) is an agent's tick done, sent after its STATE and
    TELEMETRY of tick k. The in-process network hands datagrams over in the order they are
    sent, so the order is seen exactly: after each agent's TELEMETRY(k) its next COMMAND is
    COMMAND(k), not COMMAND(k + 1)."""
    from testbed.protocol.codec import MAGIC, CommandMsg, TelemetryMsg, decode_with_header
    from testbed.transport.inprocess import LocalNetwork
    sent = []
    deliver = LocalNetwork.deliver

    def recording(self, data, src, dst):
        if data[:4] == MAGIC:  # the thesis's mocap packets have no header
            sent.append((src, decode_with_header(data)[1]))
        deliver(self, data, src, dst)
    monkeypatch.setattr(LocalNetwork, "deliver", recording)
    _run(ROOT / "scenarios" / "thesis" / "exp1.yaml", tmp_path / "run", "runtime.transport=inprocess")
    checked = 0
    for agent in {s for s, m in sent if isinstance(m, TelemetryMsg)}:
        mine = [m for s, m in sent if s == agent]
        for i, m in enumerate(mine):
            if isinstance(m, TelemetryMsg):
                command = next(c for c in mine[i + 1:] if isinstance(c, CommandMsg))
                assert command.tick == m.tick, (agent, m.tick, command.tick)
                checked += 1
    assert checked >= 3 * 30, f"{checked} TELEMETRY datagrams: too few to say anything"  # 3 agents, 3 s
