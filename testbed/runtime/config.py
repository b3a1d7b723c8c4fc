"""Turn scenario sections into the pure components' configuration objects (one place)."""

from __future__ import annotations

import os

import numpy as np

from ..mocap.frames import MocapTransform
from ..scenario.seeds import seed_streams

# The thesis's Q and R share one correlation pattern: 0.1 between each position axis and yaw.
_CORRELATION = np.array([[1.0, 0.0, 0.1], [0.0, 1.0, 0.1], [0.1, 0.1, 1.0]])


def _covariance(diag) -> tuple:
    s = np.sqrt(np.asarray(diag, dtype=float))
    return tuple(map(tuple, _CORRELATION * np.outer(s, s)))


def fusion_config(scn, robot):
    """The agent's fusion set-up (a FusionConfig)."""
    # Imported here: the estimation modules pull in filterpy (and with it scipy.stats, about 1 s
    # of start-up) that the mocap process, which also reads this module, never needs.
    from ..estimation.fusion import FusionConfig
    from ..estimation.kalman import KalmanConfig
    a = robot.agent
    g = a.mocap_gate
    return FusionConfig(
        kalman=KalmanConfig(q=_covariance(a.kalman.q_diag), r=_covariance(a.kalman.r_diag)),
        counts_per_m=robot.model.encoder.counts_per_m,
        settle_s=a.settle_s, yaw_gate_rad=a.yaw_gate_rad, halt_after_s=a.halt_after_s,
        gate_chi2=g.chi2, gate_sigma_m=g.sigma_m, gate_sigma_rad=g.sigma_rad, gate_drift_m=g.drift_m,
        gate_drift_rad=g.drift_rad, gate_latency_s=g.latency_s, relock_after=g.relock_after, relock_frames=g.relock_frames,
        relock_step_m=g.relock_step_m, relock_step_rad=g.relock_step_rad,
    )


def mocap_transform(scn) -> MocapTransform:
    m = scn.mocap
    origin = m.origin_in_arena_m or (scn.arena.size_m[0] / 2, scn.arena.size_m[1] / 2)
    return MocapTransform(offset_m=tuple(origin), rotation_rad=m.rotation_rad, flip_y=m.flip_y)


def mocap_system(scn, rng: np.random.Generator):
    """The mocap process's MocapSystem (camera, faults, transform) for the scenario."""
    # Imported here: the camera model pulls in OpenCV (0.1-0.2 s of start-up) that only the
    # mocap process needs; every agent reads this module too.
    from ..mocap.camera import CameraConfig, FiducialPlate, OverheadCamera
    from ..mocap.faults import Corruption, FaultConfig, LinkFault, StallWindow
    from ..mocap.system import MocapSystem
    m = scn.mocap
    cam = m.camera
    camera = OverheadCamera(CameraConfig(width_px=cam.resolution_px, height_px=cam.resolution_px, hfov_deg=cam.hfov_deg,
                                         height_m=cam.height_m, pixel_noise_px=cam.pixel_noise_px,
                                         quantisation_px=cam.quantisation_px),
                           FiducialPlate(cam.plate_side_m, cam.plate_height_m))
    index = {r.id: i for i, r in enumerate(scn.robots)}
    faults = FaultConfig(
        latency_frames=m.latency_frames, frame_dropout_prob=m.frame_dropout_prob,
        trackable_dropout_prob=m.trackable_dropout_prob,
        link_faults=tuple(LinkFault(index[f.robot], f.start_s, f.end_s) for f in m.link_faults),
        stalls=tuple(StallWindow(s.start_s, s.end_s) for s in m.stalls),
        corruptions=tuple(Corruption(c.kind, c.start_s, c.end_s, tuple(index[r] for r in c.robots), c.pose, c.offset_m)
                          for c in m.corruptions),
    )
    return MocapSystem(len(scn.robots), rng, camera=camera, transform=mocap_transform(scn), faults=faults,
                       rate_hz=float(scn.physics.control_hz))


def spawn_window() -> int:
    """How many spawned processes may be starting at once (spawned, no HELLO yet): twice the
    CPUs, at least 4, so a small run starts every process at once and a large one in waves."""
    return max(4, 2 * (os.cpu_count() or 1))


def spawned_wait_s(scn) -> float:
    """The simulator's longest wait for its spawned processes' HELLOs [s]: each gets
    runtime.startup_timeout_s from its own spawn, and all of them one timeout per wave."""
    n = 1 + sum(r.drive == "agent" for r in scn.robots)  # the mocap and the agents
    return scn.runtime.startup_timeout_s * -(-n // spawn_window())


def yield_to_simulator(scn) -> int:
    """Lower this spawned child's priority by ``runtime.child_nice`` in a lockstep run (after
    its set-up, so that its imports are not slowed); returns the niceness it now has."""
    n = scn.runtime.child_nice if scn.runtime.clock == "lockstep" else 0
    return os.nice(n) if hasattr(os, "nice") else 0


def handshake_wait_s(scn) -> float:
    """How long a spawned process waits for START, hearing nothing from the simulator [s]: as
    long as the simulator may wait for the others, spawned and external, and then sim_silent_s."""
    rt = scn.runtime
    return rt.sim_silent_s + spawned_wait_s(scn) + rt.external_wait_s


def seeds(scn) -> dict[str, np.random.SeedSequence]:
    """Independent seed streams per process, all derived from the scenario seed (scenario.seeds)."""
    return seed_streams(scn)


def coverage_grid(scn):
    """The thesis grid convention: `cells` nodes per side, node (i, j) at (s j, s i), s = width / cells."""
    from ..coverage.grid import Grid
    w, h = scn.arena.size_m
    s = w / scn.coverage.cells
    return Grid(n_rows=max(2, int(round(h / s))), n_cols=scn.coverage.cells, spacing_m=s)


def share_targets(scn, index: int) -> list[int]:
    """The robots robot ``index``'s agent sends its STATE to: every other agent whose controller
    reads its peers' estimates (its class's ``uses_peers``), a tracking run's fusion centre (it
    places the sensors by them), and every outside program (drive: external), which may use them
    for anything."""
    fusion = scn.fusion_index if scn.tracking.enabled else None
    return [j for j, r in enumerate(scn.robots)
            if j != index and (r.drive == "external" or r.drive == "agent" and (r.agent.controller_class.uses_peers or j == fusion))]


def controller_params(scn, index: int):
    """A robot's validated controller parameters (its class's Params instance): the scenario's,
    with a tracking sensor's speed limit, which is the planner's, in a waypoint controller's."""
    agent = scn.robots[index].agent
    if scn.tracking.enabled and scn.robots[index].role == "sensor" and agent.kind == "waypoint":
        from ..plugin.loading import validate_params
        params, _ = validate_params(agent.controller_class, {**agent.params, "v_max_mps": scn.robots[index].tracking.v_max_mps})
        return params
    return agent.controller_params


def natnet_server(scn, system, where: dict, sockets=None):
    """The mocap process's NatNet server (testbed.natnet) for the scenario, bound where
    endpoints.json's "natnet" says, streaming what ``system`` (its MocapSystem) measures;
    sockets: the (command, data) sockets the launcher bound there, when it did."""
    from ..natnet.packets import parse_version
    from ..natnet.server import NatNetServer
    from ..natnet.stream import StreamConfig, mean_marker_error_m
    nat = scn.mocap.natnet
    cam = system.camera
    stream = StreamConfig(
        robot_ids=tuple(r.id for r in scn.robots), height_m=cam.plate.height_m,
        mean_error_m=mean_marker_error_m(cam.config.pixel_noise_px, cam.config.quantisation_px, cam.metres_per_pixel),
        up_axis=nat.up_axis, units=nat.units)
    return NatNetServer(stream, host=where["host"], command_port=where["command_port"], data_port=where["data_port"],
                        version=parse_version(nat.version), multicast_group=nat.multicast_group,
                        client_timeout_s=nat.client_timeout_s, max_clients=nat.max_clients, sockets=sockets)
