"""Which metrics and time series a run of a given scenario produces, so that an expectation
naming one that no run can produce is a scenario error before anything runs.

The catalogue mirrors what the run writes (testbed.metrics, runtime.sim_node, the coverage and
tracking monitors); a test holds it equal to the metrics.json of real runs of the shipped
scenarios, so the two cannot drift apart silently.
"""

from __future__ import annotations

import difflib
import fnmatch

from ..scenario.plugins import declared_scalars
from ..transport.udp import COUNTER_KINDS

_ROBOT = ("distance_travelled_m", "peak_speed_mps", "final_speed_mps", "torque_limit_fraction", "watchdog_trips",
          "time_outside_arena_s", "max_outside_arena_m", "contacts", "min_distance_to_robot_m", "min_distance_to_obstacle_m")
_AGENT = ("estimation_rms_position_m", "estimation_rms_yaw_rad", "mocap_packets_received", "mocap_packets_expected",
          "yaw_rejections", "mocap_gate_rejections", "relocks", "mocap_unusable", "deadline_misses",
          "commands_received", "halts", "halted_at_end", "halt_reason_at_end", "process_events", "fault")
_COVERAGE = ("final_coverage_error", "time_to_satisfactory_s", "satisfactory_error", "time_inside_r_s",
             "time_inside_R_s", "time_pair_beyond_R_hat_s", "reachable_fraction", "error_floor",
             "final_reachable_error", "time_to_satisfactory_reachable_s", "levels_m.r", "levels_m.R", "levels_m.R_hat")
_TRACKING = ("estimates", "tracks_rejected", "initial_error_m", "final_error_m", "rms_error_m",
             "rms_error_second_half_m", "max_error_second_half_m", "steady_state_sigma_m", "steady_state_sigma_m.0",
             "steady_state_sigma_m.1", "final_trace_m2", "mean_nees", "nees_below_chi2_95_fraction",
             "inside_3sigma_fraction")

_SLAM = ("planner", "beacons", "beacon_datagrams_sent", "steps", "reports", "reports_rejected", "final_time_s",
         "beacons_mapped", "states", "final_trace_per_state", "robot_rms_error_m", "robot_final_error_m",
         "robot_final_yaw_error_rad", "beacon_rms_error_m", "dead_reckoning_rms_error_m",
         "dead_reckoning_final_error_m", "nees_mean", "nees_per_state_mean", "nees_inside_99_fraction",
         "plan_time_per_step_s.mean", "plan_time_per_step_s.max", "plan_time_per_step_s.steps_planned")

# Time series: name -> what it is (docs/ci.md lists these).
SERIES_DOC = {
    "series.robots.<id>.x_m": "true x [m], every control tick",
    "series.robots.<id>.y_m": "true y [m], every control tick",
    "series.robots.<id>.speed_mps": "true speed in the plane [m/s], every control tick",
    "series.robots.<id>.command_v_mps": "the forward speed the firmware tracks (the robot's command, saturated) [m/s]",
    "series.robots.<id>.command_omega_radps": "the turn rate the firmware tracks [rad/s]",
    "series.robots.<id>.contacts": "contact events the robot had so far (robots and obstacles), every control tick",
    "series.robots.<id>.nearest_robot_m": "distance to the nearest other robot, centre to centre [m] (two robots or more)",
    "series.robots.<id>.nearest_obstacle_m": "distance to the nearest obstacle, centre to centre [m] (with obstacles)",
    "series.robots.<id>.estimation_error_m": "agent robots: position error of the agent's estimate against the truth, per TELEMETRY [m]",
    "series.robots.<id>.<name>": "agent and external robots: a scalar its controller plug-in (agent.controller) declares (`scalars`) and records (`Outputs.scalar`), per tick it records one",
    "series.min_robot_distance_m": "smallest distance between any two robots [m] (two robots or more)",
    "series.coverage.error": "the coverage error e(t), every control tick (coverage enabled)",
    "series.tracking.error_m": "target position error of each TRACK estimate [m] (tracking enabled)",
    "series.tracking.nees": "NEES of each TRACK estimate (tracking enabled)",
    "series.slam.robot_error_m": "SLAM robot position error of each estimate against the truth [m] (slam enabled)",
    "series.slam.trace_per_state": "trace(P)/M of each SLAM estimate (slam enabled)",
    "series.slam.nees_per_state": "NEES/M of each SLAM estimate (slam enabled; 1 is consistent)",
}


def metric_paths(scn) -> set[str]:
    """Every path (dotted, list entries by index) whose value metrics.json of a finished run of
    `scn` holds. A list is a leaf too (compared by its length)."""
    ids = [r.id for r in scn.robots]
    paths = {"scenario", "seed", "interrupted", "error", "sim_time_s", "wall_time_s", "real_time_factor",
             "physics_hz", "control_hz", "warnings", "contact_events"}
    for rid in ids:
        paths |= {f"final_poses.{rid}", *(f"final_poses.{rid}.{k}" for k in range(3))}
        paths |= {f"robots.{rid}.{k}" for k in _ROBOT}
        # Where the closest approach happened: null when there is nothing to approach.
        for what, there in (("robot", len(ids) > 1), ("obstacle", bool(scn.obstacles))):
            at = f"robots.{rid}.min_distance_to_{what}_at"
            paths |= {f"{at}.other", f"{at}.t_s"} if there else {at}
    if scn.distributed:
        paths |= {"clock", "transport", "process_events", "stale_commands_dropped", "startup_s"}
        if scn.runtime.clock == "realtime":
            from ..runtime.clock import REPORT_KEYS
            paths |= {f"mocap_schedule.{k}" for k in REPORT_KEYS}
        else:
            paths.add("mocap_schedule")  # null: lockstep frames follow the simulator's ticks
        processes = ["sim", "recorder", "mocap", *(f"agent-{r.id}" for r in scn.robots if r.drive == "agent")]
        paths |= {f"datagram_counters.{p}.{k}" for p in processes for k in COUNTER_KINDS}
        if scn.mocap.natnet.enabled:
            from ..natnet.server import COUNTER_KINDS as NATNET_KINDS
            paths |= {f"datagram_counters.natnet.{k}" for k in NATNET_KINDS}
        for r in scn.robots:
            paths.add(f"robots.{r.id}.drive")
            if r.drive in ("agent", "external"):
                paths |= {f"robots.{r.id}.agent.{k}" for k in _AGENT}
            for name in _scalars(r):
                paths |= {f"robots.{r.id}.values.{name}.{k}" for k in ("count", "last", "min", "max", "mean")}
    if scn.distributed and scn.coverage.enabled:
        paths |= {f"coverage.{k}" for k in _COVERAGE}
    if scn.distributed and scn.tracking.enabled:
        paths |= {f"tracking.{k}" for k in _TRACKING}
        sensors = [scn.robots[i].id for i in scn.sensor_indices]
        paths |= {f"tracking.{g}.{s}" for g in ("min_distance_to_target_m", "rho_m") for s in sensors}
    if scn.distributed and scn.slam.enabled:
        paths |= {f"slam.{k}" for k in _SLAM}
        # Each beacon the robot mapped (one never seen has no entry).
        for b in scn.slam.beacons:
            for k in ("estimate_m", "true_m", "sigma_m"):
                paths |= {f"slam.final_beacons.{b.id}.{k}", f"slam.final_beacons.{b.id}.{k}.0", f"slam.final_beacons.{b.id}.{k}.1"}
    return paths - _objects(paths)


def series_names(scn) -> set[str]:
    """Every time series a run of `scn` can keep (``series.`` names)."""
    ids = [r.id for r in scn.robots]
    names = set()
    for r in scn.robots:
        names |= {f"series.robots.{r.id}.{k}" for k in ("x_m", "y_m", "speed_mps", "command_v_mps", "command_omega_radps",
                                                         "contacts")}
        if len(ids) > 1:
            names.add(f"series.robots.{r.id}.nearest_robot_m")
        if scn.obstacles:
            names.add(f"series.robots.{r.id}.nearest_obstacle_m")
        if scn.distributed and r.drive in ("agent", "external"):
            names.add(f"series.robots.{r.id}.estimation_error_m")
        names |= {f"series.robots.{r.id}.{k}" for k in _scalars(r)}
    if len(ids) > 1:
        names.add("series.min_robot_distance_m")
    if scn.distributed and scn.coverage.enabled:
        names.add("series.coverage.error")
    if scn.distributed and scn.tracking.enabled:
        names |= {"series.tracking.error_m", "series.tracking.nees"}
    if scn.distributed and scn.slam.enabled:
        names |= {"series.slam.robot_error_m", "series.slam.trace_per_state", "series.slam.nees_per_state"}
    return names


def _scalars(robot) -> tuple[str, ...]:
    return declared_scalars(robot)


def matches(pattern: str, names) -> list[str]:
    """The names a pattern selects, in sorted order: `*` stands for exactly one dotted segment."""
    want = pattern.split(".")
    return sorted(n for n in names if _match_segments(want, n.split(".")))


def wanted_series(scn) -> set[str]:
    """The series the scenario's expectations read (only those are kept during the run)."""
    names = series_names(scn)
    return {n for e in scn.expect if e.metric.startswith("series.") for n in matches(e.metric, names)}


def expectation_problems(scn, expectations=None) -> list[tuple[str, str]]:
    """(path, message) for each expectation whose metric no run of `scn` produces;
    `expectations` (index, Expectation) pairs, default those of `scn`."""
    out = []
    for i, e in (enumerate(scn.expect) if expectations is None else expectations):
        problem = metric_problem(scn, e.metric)
        if problem:
            out.append((f"expect[{i}].metric", problem))
    return out


def metric_problem(scn, pattern: str) -> str | None:
    """Why no run of `scn` has the metric or time series `pattern` (with the closest names), or
    None when some run does."""
    series = pattern.startswith("series.")
    names = series_names(scn) if series else metric_paths(scn)
    if matches(pattern, names):
        return None
    close = difflib.get_close_matches(pattern, sorted(_as_patterns(names, pattern)), n=3, cutoff=0.6)
    hint = f"; did you mean {', '.join(close)}?" if close else ""
    what = "time series" if series else "metric"
    return f"no run of this scenario has the {what} {pattern!r}{hint} (`testbed metrics SCENARIO` lists them)"


def _as_patterns(names, pattern: str) -> set[str]:
    """`names` with a `*` wherever `pattern` has one, so a suggestion keeps the user's wildcards."""
    stars = [k for k, seg in enumerate(pattern.split(".")) if seg == "*"]
    out = set()
    for n in names:
        parts = n.split(".")
        for k in stars:
            if k < len(parts):
                parts[k] = "*"
        out.add(".".join(parts))
    return out


def _match_segments(pattern: list[str], name: list[str]) -> bool:
    return len(pattern) == len(name) and all(fnmatch.fnmatchcase(n, p) for p, n in zip(pattern, name))


def _objects(paths: set[str]) -> set[str]:
    """Paths that are mappings (a parent of another path), not values; lists stay (by length)."""
    split = [p.rsplit(".", 1) for p in paths if "." in p]
    parents = {parent for parent, _ in split}
    lists = {parent for parent, leaf in split if leaf.isdigit()} & paths  # a vector: `final_poses.r1` and its `.0`
    return parents - lists
