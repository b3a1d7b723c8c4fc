"""A Robotarium session on the testbed: the scenario built for the call, the run stepped one
control tick per ``step()``, the tracker's poses, and the checks a submission is held to.

The session is what the ``Robotarium`` class (``testbed.robotarium.api``) drives; it knows
nothing of the Robotarium's argument conventions, only of the testbed's run.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from ..runner import InProcessRun
from ..scenario import Scenario, validate_scenario
from ..scenario.loader import Override, apply_override
from ..scenario.seeds import seed_streams
from ..runtime.clock import DeadlineClock
from ..tick_loop import InProcessClock, Participant, run_tick
from .rules import IterationErrors, Limits, iteration_errors, threshold

#: The Robotarium Python simulator release this front end follows.
ROBOTARIUM_VERSION = "2.1.0"

BASE = Path(__file__).resolve().parents[2] / "scenarios" / "robotarium" / "base.yaml"


@dataclass
class Options:
    """How a session runs, set by `testbed robotarium` before the script builds its Robotarium
    (or the defaults, for a script that imports ``testbed.robotarium`` itself).

    out: the run folder (None: runs/robotarium/<name>); realtime: None follows the
    script's ``sim_in_real_time``, True / False overrides it; overrides: `--set` texts."""

    out: Path | None = None
    seed: int = 0
    realtime: bool | None = None
    overrides: list[Override] = field(default_factory=list)
    name: str | None = None      # the run's name (None: the script's file name)
    overwrite: bool = True


def build_scenario(n: int, poses: np.ndarray, opts: Options) -> Scenario:
    """The testbed scenario of a Robotarium call: the Robotarium's arena and robot model
    (scenarios/robotarium/base.yaml), ``n`` robots at ``poses`` (3, n) in the Robotarium's
    frame (centred on the arena), commanded by the script."""
    data = yaml.safe_load(BASE.read_text())
    # The session's checks are the Robotarium's and the testbed's (Session.report), not the
    # file's own expectations, which are about a run of the file.
    data.pop("expect", None)
    w, h = data["arena"]["size_m"]
    data.update(name=opts.name, seed=opts.seed, description="Robots commanded by a Robotarium script.",
                # The script decides when the run ends; this is only the longest it may go.
                duration_s=24 * 3600.0,
                robots=[{"id": f"r{i}", "urdf": "gritsbot", "drive": "idle",
                         "pose": [float(poses[0, i] + w / 2), float(poses[1, i] + h / 2), float(poses[2, i])]}
                        for i in range(n)])
    given = []
    for o in opts.overrides:
        data = apply_override(data, o.text)
        given.append((o.text.split("=", 1)[0], o.flag))
    return validate_scenario(copy.deepcopy(data), source="the Robotarium's scenario", given=given)


class Tracker(Participant):
    """What the Robotarium's tracker reports: the simulated overhead camera's frame each tick
    (its noise, latency and dropouts), each robot's last tracked pose held while it is lost."""

    def __init__(self, scn: Scenario, truth_arena: np.ndarray):
        from ..runtime.config import mocap_system
        self.system = mocap_system(scn, np.random.default_rng(seed_streams(scn)["mocap"]))
        # Until the camera's first frame arrives (latency), the robots are where they were placed.
        self.held = self.system.transform.to_mocap(np.asarray(truth_arena, dtype=float))
        self.frames_lost = 0     # whole frames the camera lost (or still delayed at the start)
        self.poses_held = 0      # robot-frames a robot was missing from and its last pose was given
        self.capture(truth_arena)

    def capture(self, truth_arena: np.ndarray) -> None:
        pub = self.system.step(truth_arena, receivers=[])
        if pub is None:
            self.frames_lost += 1
            return
        poses = pub.frame.poses
        seen = np.isfinite(poses).all(axis=1)
        self.held[seen] = poses[seen]
        self.poses_held += int(np.count_nonzero(~seen))

    def after_physics(self, st) -> None:
        self.capture(st.pose)


class Commands(Participant):
    """Each tick, the velocities the script set, to every robot's firmware."""

    def __init__(self, sim, n: int):
        self.sim, self.dxu = sim, np.zeros((2, n))

    def before_physics(self, k, t_s, truth) -> None:
        for i in range(self.dxu.shape[1]):
            self.sim.set_command(i, self.dxu[0, i], self.dxu[1, i])


@dataclass
class Counts:
    iterations: int = 0
    robots_outside_boundaries: int = 0
    robots_too_close: int = 0
    exceeded_actuator_limits: int = 0

    def add(self, e: IterationErrors) -> None:
        self.iterations += 1
        self.robots_outside_boundaries += e.outside_boundaries
        self.robots_too_close += e.too_close
        self.exceeded_actuator_limits += e.actuator_limits


class Session:
    """The testbed run under one Robotarium object."""

    def __init__(self, n: int, poses: np.ndarray, opts: Options, realtime: bool, limits: Limits):
        self.scn = build_scenario(n, poses, opts)
        self.limits, self.realtime, self.n = limits, realtime, n
        out = opts.out or Path("runs") / "robotarium" / opts.name
        from ..run_folder import prepare_run_folder
        prepare_run_folder(out, overwrite=opts.overwrite)
        self.run = InProcessRun(self.scn, out)
        sim = self.run.sim
        w, h = self.scn.arena.size_m
        self.centre = np.array([w / 2, h / 2, 0.0])
        self.commands = Commands(sim, n)
        self.tracker = Tracker(self.scn, sim.poses())
        self.run.participants[:0] = [self.commands]
        self.run.participants += [self.tracker, _Report(self)]
        self.error: str | None = None   # the script's exception, when it raised
        self.counts = Counts()
        self.dt = 1.0 / self.scn.physics.control_hz
        self.last_state = None
        self.counts0 = sim.counts().copy()
        self.err_sq, self.err_max = np.zeros(n), np.zeros(n)
        self._no_cov = np.zeros((3, 3))   # the tracker's poses are drawn without an ellipse
        self.state = sim.poses()        # the truth now: the last tick's end
        self.clock = InProcessClock()
        self.deadlines = DeadlineClock(self.dt) if realtime else None

    @property
    def out(self) -> Path:
        return self.run.out

    def truth(self) -> np.ndarray:
        """(3, N) true poses in the Robotarium's frame, now (the last tick's end)."""
        return (self.state - self.centre).T

    def tracked(self) -> np.ndarray:
        """(3, N) the tracker's poses (the mocap frame, which is the Robotarium's)."""
        return self.tracker.held.T.copy()

    def step(self, dxu: np.ndarray) -> None:
        """One iteration: the Robotarium's checks on the poses it starts from and the velocities
        the script set, then one control tick of physics with the thresholded velocities."""
        self.counts.add(iteration_errors(self.truth(), dxu, self.limits))
        self.commands.dxu = threshold(dxu, self.limits)
        run = self.run
        st = run_tick(run.sim, run.sim.tick, self.clock, run.participants, self.state)
        self.state, self.last_state = st.pose, st
        self._observe(st)
        if self.deadlines is not None:
            # Sleep, not spin: the Robotarium's own simulator busy-waits, which takes a core
            # that the physics of a loaded machine needs.
            self.deadlines.wait_next()

    def _observe(self, st) -> None:
        """The tracker's error against the truth, and what the script saw and commanded into the
        recording (its estimate layer: the tracked pose; its command plots)."""
        seen = self.tracker.system.transform.to_arena(self.tracker.held)
        err = np.hypot(seen[:, 0] - st.pose[:, 0], seen[:, 1] - st.pose[:, 1])
        self.err_sq += err ** 2
        self.err_max = np.maximum(self.err_max, err)
        rec = self.run.recorder
        if rec is not None:
            for i in range(self.n):
                rec.add_telemetry(i, st.t_s, seen[i], self._no_cov, seen[i], tuple(self.commands.dxu[:, i]), float(err[i]))

    def encoders(self) -> np.ndarray:
        """(2, N) encoder counts [left; right] since the start."""
        return (self.run.sim.counts() - self.counts0).T.astype(np.int32)

    def gyros(self) -> np.ndarray:
        """(3, N) rates [x; y; z] [rad/s]: the robot's z gyro (its noise, bias and drift); a
        planar robot's x and y rates are zero and the testbed models no gyro on those axes."""
        z = self.last_state.gyro_radps if self.last_state is not None else np.zeros(self.n)
        return np.vstack([np.zeros(self.n), np.zeros(self.n), z])

    def report(self, result: dict | None = None) -> dict:
        """The Robotarium's checks and the testbed's own, as metrics.json stores them."""
        c = self.counts
        robots = (result or {}).get("robots", {})
        # Robot-wall counts too: with the arena's walls a robot driven out stops at one, its centre
        # still inside the boundary the Robotarium checks, so the wall is where leaving it shows.
        contacts = sum(1 for e in (result or {}).get("contact_events", []) if e.get("kind") in ("robot-robot", "robot-wall"))
        watchdog = sum(int(r.get("watchdog_trips", 0)) for r in robots.values())
        at_limit = max((float(r.get("torque_limit_fraction", 0.0)) for r in robots.values()), default=0.0)
        checks = [
            _check("robots_outside_boundaries", c.robots_outside_boundaries, "robotarium",
                   "iterations with a robot outside the arena"),
            _check("robots_too_close", c.robots_too_close, "robotarium",
                   "robot pairs inside the collision diameter, summed over iterations"),
            _check("exceeded_actuator_limits", c.exceeded_actuator_limits, "robotarium",
                   "iterations whose velocities exceed the wheels' limit (thresholded)", hard=False),
            _check("contacts", contacts, "testbed", "physical contacts between robots, or with the arena's walls (the physics)"),
            _check("watchdog_trips", watchdog, "testbed", "firmware watchdog stops", hard=False),
            _check("time_at_torque_limit_frac", round(at_limit, 4), "testbed",
                   "the largest fraction of time a robot's motors were at their torque limit (every start from rest "
                   "touches it: a warning above 5 %)", hard=False, bound=0.05),
            _check("mocap_frames_lost", self.tracker.frames_lost, "testbed", "camera frames lost", hard=False),
            _check("mocap_poses_held", self.tracker.poses_held, "testbed",
                   "robot-frames a robot was untracked and its last pose was reported", hard=False),
        ]
        if self.realtime:
            checks.append(_check("late_steps", self.deadlines.late, "testbed",
                                 "steps that came more than a step late to their real-time deadline", hard=False))
        failed = [k["name"] for k in checks if k["status"] == "fail"]
        if self.error is not None:
            failed.append("script raised")
        rms = np.sqrt(self.err_sq / max(c.iterations, 1))
        return {"version": ROBOTARIUM_VERSION, "iterations": c.iterations, "time_step_s": self.dt, "realtime": self.realtime,
                "tracker_error_m": {"rms": round(float(rms.max()), 5), "max": round(float(self.err_max.max()), 5)},
                "checks": checks, "passed": not failed, "failed": failed}


class _Report(Participant):
    """The checks into metrics.json, beside what the monitors before it wrote."""

    def __init__(self, session: Session):
        self.session = session

    def finish(self, result: dict) -> None:
        result["robotarium"] = self.session.report(result)


def _check(name: str, value, source: str, what: str, hard: bool = True, bound: float = 0) -> dict:
    """A check passes at or below ``bound``; above it a hard one fails, the others warn."""
    status = "pass" if value <= bound else ("fail" if hard else "warn")
    return {"name": name, "source": source, "measured": value, "bound": bound, "status": status, "hard": hard,
            "what": what}
