"""Headless run of a scenario: step the simulator, record, and write the outputs.

Outputs in the run directory:
  scenario.resolved.yaml  the fully resolved scenario (rerun it exactly with `testbed run` on it)
  recording.rrd           the Rerun recording (if outputs.recording)
  metrics.json            run and per-robot metrics; written even when the run is interrupted
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ._signals import interrupts_as_keyboard_interrupt
from .drive.script import make_drive
from .expectations.catalogue import wanted_series
from .expectations.series import RunSeries, SeriesMonitor
from .metrics import RunMetrics
from .run_outputs import write_metrics
from .scenario import Scenario, dump_scenario
from .tick_loop import InProcessClock, RecordingMonitor, SafetyMonitor, ScriptedDrives, run_ticks


def run_scenario(scn: Scenario, out_dir: str | Path, progress: bool = True, viewer: str | None = None) -> dict:
    """Run `scn` headless into `out_dir`; return the metrics written to metrics.json.

    A scenario whose robots are all scripted or idle runs in this process; one with agents
    runs the full stack (simulator, mocap and agent processes over UDP, see runtime.sim_node).
    viewer: also stream the recording live ("spawn" or a Rerun gRPC URL, recording.Recorder).
    """
    if scn.distributed:
        from .runtime.sim_node import run_distributed
        return run_distributed(scn, out_dir, progress, viewer)
    run = InProcessRun(scn, out_dir, viewer)
    run.participants.insert(0, ScriptedDrives(run.sim, {i: make_drive(r) for i, r in enumerate(scn.robots)}))
    n_ticks = int(round(scn.duration_s * scn.physics.control_hz))
    bar = _progress(scn.duration_s, progress)
    interrupted = False
    try:
        with interrupts_as_keyboard_interrupt():
            run_ticks(run.sim, n_ticks, InProcessClock(), run.participants, bar)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if bar is not None:
            bar.n = round(run.sim.t_s, 2)
            bar.close()
        result = run.finish(interrupted)
    return result


class InProcessRun:
    """A run in this process, its outputs and its monitors, stepped by its owner: the
    in-process runner's tick loop, or a front end that is handed the control (the Robotarium
    API steps one tick per ``step()`` of the user's script). ``participants`` holds the
    monitors (safety, series, recording); the owner adds the sources that command the robots."""

    def __init__(self, scn: Scenario, out_dir: str | Path, viewer: str | None = None):
        self.scn = scn
        self.out = out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "scenario.resolved.yaml").write_text(dump_scenario(scn))
        seeds = np.random.SeedSequence(scn.seed)
        from .sim.simulator import Simulator  # not at the top: the full stack's launcher imports this module before its spawn
        self.sim = Simulator(scn, rng=np.random.default_rng(seeds.spawn(1)[0]))
        self.recorder = None
        if scn.outputs.recording:
            from .recording.recorder import Recorder  # rerun is only imported when recording
            self.recorder = Recorder(out / "recording.rrd", scn, self.sim.world.geometry,
                                     recording_id=f"{scn.name}-seed{scn.seed}", viewer=viewer)
        self.metrics = RunMetrics([r.id for r in scn.robots], [o.id for o in scn.obstacles],
                                  np.array([o.position_m for o in scn.obstacles]), scn.arena.size_m,
                                  1.0 / scn.physics.control_hz)
        self.series = RunSeries(wanted_series(scn))
        self.participants = [SafetyMonitor(self.metrics),
                             SeriesMonitor(self.series, [r.id for r in scn.robots], [o.position_m for o in scn.obstacles])]
        if self.recorder:
            self.participants.append(RecordingMonitor(self.recorder))
        self.wall0 = time.perf_counter()
        self.finished = False

    def finish(self, interrupted: bool, extra: dict | None = None) -> dict:
        """Close the recording, write metrics.json (``extra`` merged in) and close the world;
        returns the metrics. Safe to call once only."""
        scn, sim = self.scn, self.sim
        self.finished = True
        wall = time.perf_counter() - self.wall0
        sim_t = sim.t_s
        if self.recorder:
            self.recorder.close(sim_t)
        result = {
            "scenario": scn.name,
            "seed": scn.seed,
            "interrupted": interrupted,
            "error": None,  # an in-process run has no processes to lose (same key as the full stack)
            "sim_time_s": sim_t,
            "wall_time_s": wall,
            "real_time_factor": sim_t / wall if wall > 0 else None,
            "physics_hz": scn.physics.hz,
            "control_hz": scn.physics.control_hz,
        }
        for p in self.participants:
            p.finish(result)
        if sim_t > 0:
            result["final_poses"] = {r.id: [float(v) for v in pose] for r, pose in zip(scn.robots, sim.poses())}
        result.update(extra or {})
        write_metrics(self.out, result, scn, self.series)
        sim.close()
        return result


def _progress(total_s: float, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm
    return tqdm(total=round(total_s, 2), unit="sim s", dynamic_ncols=True, leave=True,
                bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}<{remaining}{postfix}]")
