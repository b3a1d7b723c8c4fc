"""The shape of a tick, shared by every kind of run.

A run is a simulator, a clock strategy and a short list of participants. Per control tick k::

    clock.begin(k, t, truth)                  lockstep: wait for the mocap's frame k - 1;
                                              realtime: TRUTH(k) to the mocap
    participant.before_physics(k, t, truth)   sources: scripted drives set their commands,
                                              tracking sends its MEASUREMENTs, ...
    clock.inputs(k, t)                        full stack: SENSOR(k) to every agent (realtime:
                                              and apply the commands that arrived)
    st = sim.step_tick()
    clock.after_physics(k, st)                lockstep: TRUTH(k + 1), wait for COMMAND(k);
                                              full stack: the agents' reports drained
    participant.after_physics(st)             monitors: safety metrics, coverage, tracking
                                              truth, the recording
    clock.end(k)                              realtime: sleep to the next deadline

and at the end every participant's ``finish(result)`` adds its part to metrics.json (and its
figure). A new capability is a new participant registered from the scenario; the loop stays
as it is. The in-process runner and the full stack's simulator both use ``run_ticks``.
"""

from __future__ import annotations

import time


class Participant:
    """Takes part in every tick; every hook is optional (the defaults do nothing)."""

    def before_physics(self, k: int, t_s: float, truth) -> None:
        """Produce tick k's inputs from the true poses at its start."""

    def after_physics(self, st) -> None:
        """Observe the tick's outcome (a ``TickState``)."""

    def finish(self, result: dict) -> None:
        """Add this participant's part to the run's metrics (and write its outputs)."""


class InProcessClock:
    """A run without processes: nothing to wait for, as fast as the physics goes."""

    def start(self, sim) -> None:
        pass

    def begin(self, k: int, t_s: float, truth) -> None:
        pass

    def inputs(self, k: int, t_s: float) -> None:
        pass

    def after_physics(self, k: int, st) -> None:
        pass

    def end(self, k: int) -> None:
        pass


class ScriptedDrives(Participant):
    """Open-loop robots (``drive: script`` or ``idle``): their command for the tick's time."""

    def __init__(self, sim, drives: dict):
        self.sim, self.drives = sim, drives

    def before_physics(self, k, t_s, truth) -> None:
        for i, d in self.drives.items():
            self.sim.set_command(i, *d.command(t_s))


class SafetyMonitor(Participant):
    """Per-robot distances, contacts, speeds (``testbed.metrics.RunMetrics``)."""

    def __init__(self, metrics):
        self.metrics = metrics

    def after_physics(self, st) -> None:
        self.metrics.add(st)

    def finish(self, result: dict) -> None:
        result.update(self.metrics.summary())


class RecordingMonitor(Participant):
    """The truth of every tick into the recording (closed by the run, which owns it)."""

    def __init__(self, recorder):
        self.recorder = recorder

    def after_physics(self, st) -> None:
        self.recorder.add(st)


def run_tick(sim, k: int, clock, participants: list[Participant], state):
    """Tick k (see the module docstring) from the true poses ``state`` at its start; returns its
    ``TickState``. ``run_ticks`` runs them in a loop; a front end handed the control (the
    Robotarium's ``step()``) runs one at a time."""
    t = sim.t_s
    clock.begin(k, t, state)
    for p in participants:
        p.before_physics(k, t, state)
    clock.inputs(k, t)
    st = sim.step_tick()
    clock.after_physics(k, st)
    for p in participants:
        p.after_physics(st)
    clock.end(k)
    return st


def run_ticks(sim, n_ticks: int, clock, participants: list[Participant], bar=None) -> None:
    """Run ticks 0 … n_ticks − 1 (see the module docstring); ``bar`` a tqdm bar or None.
    Raises whatever a participant or the clock raises (KeyboardInterrupt on Ctrl-C): the caller
    ends the run and writes its outputs."""
    wall0 = last_bar = time.perf_counter()
    state = sim.poses()
    clock.start(sim)
    for k in range(n_ticks):
        st = run_tick(sim, k, clock, participants, state)
        state = st.pose
        now = time.perf_counter()
        if bar is not None and now - last_bar > 0.25:
            bar.n = round(st.t_s, 2)
            bar.set_postfix_str(f"RTF {st.t_s / (now - wall0):.1f}x", refresh=True)
            last_bar = now
