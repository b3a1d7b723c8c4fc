"""Hand-made runs for the SDK's core: an endpoints table, the run's senders and simple plug-ins."""

from __future__ import annotations

import socket

import numpy as np

from testbed.agent_sdk import AgentCore, CoreConfig, Endpoint, MocapToArena, RunInfo
from testbed.plugin import Command, Controller, Estimate, Estimator, Pose, Setup, hand_made_world
from testbed.protocol import Role, decode, encode_mocap

RUN_ID = 77
HOST = "127.0.0.1"
SIM, MOCAP, RECORDER = (HOST, 41000), (HOST, 41001), (HOST, 41002)


def agent_addr(i: int) -> tuple[str, int]:
    return (HOST, 41010 + i)


def free_udp_port() -> int:
    """A UDP port free right now on loopback (bound to 0, then closed)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]


def run_info(n_robots: int = 2, transform: MocapToArena = MocapToArena((2.5, 2.5)), signing=None) -> RunInfo:
    eps = [Endpoint(Role.SIM, None, *SIM), Endpoint(Role.MOCAP, None, *MOCAP), Endpoint(Role.RECORDER, None, *RECORDER)]
    eps += [Endpoint(Role.AGENT, i, *agent_addr(i)) for i in range(n_robots)]
    return RunInfo(RUN_ID, tuple(eps), transform, signing)


class Source:
    """One process of the hand-made run: encodes its messages with its own seq counter."""

    def __init__(self, addr):
        self.addr, self.seq = addr, 0

    def __call__(self, msg, seq: int | None = None):
        """(bytes, address) of ``msg`` as this process would send it."""
        if seq is None:
            seq, self.seq = self.seq, self.seq + 1
        return msg.encode(seq), self.addr


def mocap_packet(poses_mocap, frame: int, receiver: int):
    """The thesis packet of one frame; poses in the mocap frame [x_m, y_m, yaw_rad], NaN rows untracked."""
    return encode_mocap(np.asarray(poses_mocap, dtype=float), frame, receiver), MOCAP


class Scripted(Estimator):
    """An estimator that says what the test wants and records what it was told."""

    def __init__(self, params=None, setup=None, pose=Pose(1.0, 1.0, 0.0), calibrating=False, halt=None):
        self.pose, self.calibrating, self.halt = pose, calibrating, halt
        self.calls: list[tuple] = []

    def predict(self, t_s, odometry):
        self.calls.append(("predict", t_s, odometry))

    def correct(self, t_s, mocap):
        self.calls.append(("correct", t_s, mocap))
        return mocap is not None

    def estimate(self, t_s):
        self.calls.append(("estimate", t_s))
        return Estimate(self.pose, np.eye(3) * 0.01, calibrating=self.calibrating, halt=self.halt)


class Constant(Controller):
    """Drives at a fixed command; keeps every Observation; records a scalar and the goal."""

    scalars = ("cost",)

    def __init__(self, params=None, setup=None, v=0.2, w=-0.1):
        self.cmd = Command(v, w)
        self.seen = []

    def step(self, obs, out):
        self.seen.append(obs)
        out.scalar("cost", 0.5)
        out.points("goal", [(1.0, 2.0)])
        return self.cmd


def setup(n_robots: int = 2, index: int = 0) -> Setup:
    world = hand_made_world(robots=n_robots)
    return Setup(world.robots[index], world)


def core(controller=None, estimator=None, n_robots: int = 2, info: RunInfo | None = None, **config) -> AgentCore:
    """Robot 0's core in the hand-made run (encoder scale 1000 counts per metre)."""
    cfg = dict(index=0, n_robots=n_robots, counts_per_m=1000.0) | config
    return AgentCore(info or run_info(n_robots), CoreConfig(**cfg), controller or Constant(), estimator or Scripted())


def decoded(datagrams):
    """[(message, address)] of what a core sent."""
    return [(decode(data), addr) for data, addr in datagrams]
