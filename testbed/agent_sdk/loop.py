"""The socket around ``AgentCore``, and ``run``: what an outside program calls.

One UDP socket, bound where endpoints.json says the robot's agent listens, sends everything
(each process sends from the port it listens on: that is how the run knows who sent what).
HELLO goes out every 0.2 s until START; from then on the core answers each datagram as it
comes, in arrival order (on loopback that is the causal order 6.1 relies on).
"""

from __future__ import annotations

import selectors
import socket
import time
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ..plugin import Controller, Estimator
from ..scenario import load_scenario
from ..scenario.plugins import setup_for
from .core import AgentCore, CoreConfig, Datagram, Summary
from .plugins import build, default_estimator, default_rng, robot_index
from .run_info import wait_for_run_info

HELLO_EVERY_S = 0.2
RCVBUF_BYTES = 4 << 20  # section 7: a mocap at 100 Hz with many robots sends bursts


def run(run_dir: str | Path, robot: int | str, controller: Controller | type[Controller], *,
        params: Mapping | None = None, estimator: Estimator | type[Estimator] | None = None,
        seed: int | None = None, scenario: str | Path | None = None, timeout_s: float = 120.0) -> Summary:
    """Drive ``robot`` (its id or index; its scenario entry says ``drive: external``) of the run
    writing to ``run_dir`` with ``controller`` until the run's SHUTDOWN.

    - controller: a ``testbed.plugin.Controller`` subclass, built with ``params`` (validated
      against its ``Params``, as a scenario's ``agent.params`` are) and the robot's Setup; or an
      instance, used as it is.
    - params: None: the robot's ``agent.params`` in the scenario (so that the scenario says what
      the outside program runs with, as for a spawned agent).
    - estimator: an Estimator subclass (no parameters) or instance; None: ``thesis_kalman``, tuned
      by the robot's agent block (``settle_s``, ``kalman``, ``mocap_gate``, ...).
    - seed: the plug-ins' Generator (``Setup.rng``); None: the stream the run's own agent of that
      robot would give them (the scenario's seed and the robot's index).
    - scenario: the run's scenario file; None: ``run_dir/scenario.resolved.yaml``.
    - timeout_s: how long to wait for endpoints.json and then for START (TimeoutError after).
    """
    run_dir = Path(run_dir)
    info = wait_for_run_info(run_dir / "endpoints.json", timeout_s)
    scn = load_scenario(Path(scenario) if scenario is not None else run_dir / "scenario.resolved.yaml")
    index = robot_index(scn, robot)
    rng = default_rng(scn, index) if seed is None else np.random.default_rng(seed)
    setup = setup_for(scn, index, rng)
    if params is None and not isinstance(controller, Controller):
        params = scn.robots[index].agent.params
    ctrl = build(Controller, controller, setup, params)
    est = default_estimator(setup) if estimator is None else build(Estimator, estimator, setup, None)
    core = AgentCore(info, CoreConfig.from_scenario(scn, index), ctrl, est)
    return serve(core, start_timeout_s=timeout_s, silent_s=scn.runtime.sim_silent_s)


def serve(core: AgentCore, *, start_timeout_s: float, silent_s: float) -> Summary:
    """Run ``core`` on its socket until SHUTDOWN, or until the simulator has been silent for
    ``silent_s`` after START (then the robot is stopped as 6.1 says: a halted COMMAND, reason
    shutdown). TimeoutError when no START comes within ``start_timeout_s``."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        try:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RCVBUF_BYTES)
        except OSError:  # a smaller buffer still works, with bursts more likely lost
            pass
        sock.bind(core.me.address)
        sock.setblocking(False)
        with selectors.DefaultSelector() as sel:
            sel.register(sock, selectors.EVENT_READ)
            _loop(core, sock, sel, start_timeout_s, silent_s)
    except BaseException:
        if core.started and not core.done:  # interrupted, or a bug here: do not leave the robot moving
            _send(sock, core.stop())
        raise
    finally:
        sock.close()
    return core.summary()


def _loop(core: AgentCore, sock: socket.socket, sel: selectors.BaseSelector, start_timeout_s: float,
          silent_s: float) -> None:
    begun = heard_at = time.monotonic()
    next_hello, heard = 0.0, core.sim_heard
    while not core.done:
        now = time.monotonic()
        if not core.started:
            if now - begun > start_timeout_s:
                raise TimeoutError(f"no START from the simulator at {core.sim} within {start_timeout_s:g} s")
            if now >= next_hello:
                _send(sock, [core.hello()])
                next_hello = now + HELLO_EVERY_S
        elif now - heard_at > silent_s:
            _send(sock, core.stop())
            return
        if sel.select(HELLO_EVERY_S):
            while not core.done:
                try:
                    data, addr = sock.recvfrom(65536)
                except (BlockingIOError, InterruptedError):
                    break
                except ConnectionError:  # an ICMP error of an earlier send (Windows): not a datagram
                    continue
                _send(sock, core.on_datagram(data, addr[:2]))
        if core.sim_heard != heard:
            heard, heard_at = core.sim_heard, time.monotonic()


def _send(sock: socket.socket, datagrams: list[Datagram]) -> None:
    for data, addr in datagrams:
        try:
            sock.sendto(data, addr)
        except OSError:  # UDP is lossy anyway; a receiver that is gone must not stop the robot's loop
            pass


__all__ = ["run", "serve"]
