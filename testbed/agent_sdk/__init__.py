"""Drive a robot of a run from a program outside it (hardware-in-the-loop style).

A robot whose scenario entry says ``drive: external`` has no agent process of the run's own:
an outside program takes its place, speaking docs/protocol.md. This package is such a program
for a ``testbed.plugin`` controller (and estimator), written against that document alone: it
uses the codec (``testbed.protocol``), the plug-in API and the scenario loader, and nothing of
the run's own processes (``testbed.runtime``, ``testbed.transport``), so it is also a worked
example of the document being enough::

    from testbed.agent_sdk import run
    summary = run("out/hil", "r0", GoToPoint, params={"goal_m": [4.0, 1.0]})

or, from a shell, ``python -m testbed.agent_sdk out/hil r0 my_lab.laws:GoToPoint --params '{...}'``.

``run`` waits for the run's endpoints.json, binds the robot's port, says HELLO until START and
answers every SENSOR until SHUTDOWN. The agent itself is the socket-free ``AgentCore``
(``core.py``: a datagram in, the datagrams to send out), so it can be tested, or put behind
another transport, without a run.
"""

from .core import AgentCore, CoreConfig, Fault, Summary
from .loop import run, serve
from .run_info import Endpoint, MocapToArena, RunInfo, parse_run_info, wait_for_run_info

__all__ = ["AgentCore", "CoreConfig", "Endpoint", "Fault", "MocapToArena", "RunInfo", "Summary", "parse_run_info",
           "run", "serve", "wait_for_run_info"]
