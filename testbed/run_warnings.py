"""What made a run degraded, in one short list a person reads at the end of the run.

A run that finished can still have gone wrong in ways its headline figures hide: an agent died
or went silent, deadlines were missed, a robot halted, mocap frames were rejected, datagrams
were dropped. These are in metrics.json already, spread over many keys; `run_warnings` turns
them into sentences. The same list is printed to stderr at the end of the run, stored as
`warnings` in metrics.json, and turned into a non-zero exit by `testbed run --strict`.

Pure: metrics in, strings out.
"""

from __future__ import annotations

from .protocol.codec import PROTOCOL_VERSION


def run_warnings(result: dict, advisories: list[str] = ()) -> list[str]:
    """The warnings of a finished (or interrupted) run's metrics, most serious first.

    `advisories` are the scenario's own (see `testbed.scenario.checks.advisories`): set-ups
    that validate but probably do not do what was meant.
    """
    out: list[str] = []
    if result.get("error"):
        out.append(f"the run failed: {result['error']}")
    for ev in result.get("process_events", []):
        out.append(f"{ev['process']} {ev['event']} at t = {ev['t_s']:.2f} s")
    for rid, r in result.get("robots", {}).items():
        if r.get("time_outside_arena_s"):
            out.append(f"robot {rid}: outside the arena for {r['time_outside_arena_s']:.2f} s, up to "
                       f"{r['max_outside_arena_m']:.2f} m beyond its edge (the coverage map has no nodes there)")
        a = r.get("agent")
        if not a:
            continue
        if a["deadline_misses"]:
            out.append(f"robot {rid}: {a['deadline_misses']} deadline misses (its agent's COMMAND came late or not at all)")
        if a["halts"]:
            end = f", halted at the end ({a['halt_reason_at_end']})" if a["halted_at_end"] else ""
            out.append(f"robot {rid}: its agent halted it {a['halts']} time(s){end}")
        if a["yaw_rejections"]:
            out.append(f"robot {rid}: {a['yaw_rejections']} mocap poses rejected by the agent's yaw gate")
        if a.get("mocap_gate_rejections"):
            out.append(f"robot {rid}: {a['mocap_gate_rejections']} mocap poses rejected by the agent's innovation gate")
        if a.get("relocks"):
            out.append(f"robot {rid}: the agent lost its mocap lock and relocked {a['relocks']} time(s)")
        if r.get("watchdog_trips"):
            out.append(f"robot {rid}: firmware watchdog stopped it {r['watchdog_trips']} time(s) (no fresh command for its watchdog_s)")
    if result.get("stale_commands_dropped"):
        out.append(f"{result['stale_commands_dropped']} COMMANDs for another tick dropped (lockstep)")
    for who, c in result.get("datagram_counters", {}).items():
        dropped = {k: v for k, v in c.items() if v and k not in ("received", "accepted", "sent")}
        if dropped:
            what = ", ".join(f"{v} {k}" for k, v in sorted(dropped.items()))
            out.append(f"{who}: datagrams dropped or failed: {what}")
    for who, versions in result.get("other_protocol_versions", {}).items():
        for v, n in sorted(versions.items()):
            out.append(f"{who}: {n} datagrams of protocol version {v} dropped (kind version): their sender speaks "
                       f"version {v}, this run version {PROTOCOL_VERSION} (docs/protocol.md, section Versions)")
    tr = result.get("tracking")
    if tr and tr.get("tracks_rejected"):
        out.append(f"tracking: {tr['tracks_rejected']} TRACK estimates rejected (not a valid covariance)")
    out.extend(f"scenario: {a}" for a in advisories)
    return out


def format_warnings(warnings: list[str]) -> str:
    """The block printed to stderr at the end of a run ('' when there is nothing to say)."""
    if not warnings:
        return ""
    return "\n".join([f"warnings ({len(warnings)}):", *(f"  - {w}" for w in warnings)])
