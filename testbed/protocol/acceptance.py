"""Who may send what to whom: the one table every receiver of a run applies (``docs/protocol.md``
section 5.1).

A receiver knows each sender's identity (a ``Peer``: role and, for an agent, robot index) from
the source address, listed in endpoints.json, or, when the run signs its datagrams, from the
authenticated signature trailer. ``refusal`` says why a decoded message may not be taken from
that sender, or None when it may. It is pure: the socket layer calls it for every datagram and
counts a refusal under the kind ``role``, so no node repeats these checks in its loop.
"""

from __future__ import annotations

from dataclasses import dataclass

from testbed.mocap.packet import MocapPacket
from testbed.protocol.codec import (
    NO_ROBOT,
    BeaconsMsg,
    CommandMsg,
    CoverageMapMsg,
    FaultMsg,
    GoalMsg,
    HelloMsg,
    MeasurementMsg,
    Role,
    SensorMsg,
    ShutdownMsg,
    SlamEstimateMsg,
    StartMsg,
    StateMsg,
    TelemetryMsg,
    ValuesMsg,
    TickDoneMsg,
    TrackMsg,
    TruthMsg,
)


@dataclass(frozen=True, slots=True)
class Peer:
    """A process of the run: its role, and its robot index when it is an agent (else None)."""

    role: Role
    robot_index: int | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "role", Role(self.role))

    @classmethod
    def from_wire(cls, role: int, robot_index: int) -> Peer:
        """From a signature trailer's (role, robot index); ValueError for an unknown role."""
        return cls(Role(role), None if robot_index == NO_ROBOT else robot_index)

    @property
    def wire_index(self) -> int:
        return NO_ROBOT if self.robot_index is None else self.robot_index

    def __str__(self) -> str:
        name = self.role.name.lower()
        return name if self.robot_index is None else f"{name} {self.robot_index}"


_OTHERS = frozenset({Role.MOCAP, Role.AGENT, Role.RECORDER, Role.FUSION})
_FINISHERS = frozenset({Role.MOCAP, Role.RECORDER, Role.FUSION})

#: receiver role -> message class -> the roles that may send it there
ACCEPTS: dict[Role, dict[type, frozenset[Role]]] = {
    Role.SIM: {
        HelloMsg: _OTHERS,
        CommandMsg: frozenset({Role.AGENT}),
        FaultMsg: frozenset({Role.AGENT}),
        TickDoneMsg: _FINISHERS,
        ShutdownMsg: _OTHERS,
    },
    Role.AGENT: {
        SensorMsg: frozenset({Role.SIM}),
        MeasurementMsg: frozenset({Role.SIM}),
        BeaconsMsg: frozenset({Role.SIM}),
        StartMsg: frozenset({Role.SIM}),
        ShutdownMsg: frozenset({Role.SIM}),
        StateMsg: frozenset({Role.AGENT}),
        GoalMsg: frozenset({Role.AGENT}),
        MocapPacket: frozenset({Role.MOCAP}),
    },
    Role.MOCAP: {
        TruthMsg: frozenset({Role.SIM}),
        StartMsg: frozenset({Role.SIM}),
        ShutdownMsg: frozenset({Role.SIM}),
    },
    Role.RECORDER: {
        TelemetryMsg: frozenset({Role.AGENT}),
        CoverageMapMsg: frozenset({Role.AGENT}),
        TrackMsg: frozenset({Role.AGENT}),
        GoalMsg: frozenset({Role.AGENT}),
        SlamEstimateMsg: frozenset({Role.AGENT}),
        ValuesMsg: frozenset({Role.AGENT}),
    },
}
ACCEPTS[Role.FUSION] = ACCEPTS[Role.AGENT]

# Messages an agent sends about itself: their robot index must be the sender's.
_OWN_INDEX = (CommandMsg, StateMsg, TelemetryMsg, CoverageMapMsg, SlamEstimateMsg, ValuesMsg, FaultMsg, HelloMsg,
              TickDoneMsg)


def refusal(receiver: Peer, sender: Peer, msg: object, *, fusion_index: int | None = None,
            sender_port: int | None = None) -> str | None:
    """Why ``receiver`` must not take ``msg`` from ``sender`` (None: it may).

    fusion_index: the robot whose agent is the tracking fusion centre (GOAL and TRACK come
    only from it). sender_port: the port the datagram came from (a HELLO's listen port must be 0
    or that port).
    """
    allowed = ACCEPTS.get(receiver.role, {}).get(type(msg))
    if allowed is None:
        return f"a {receiver} does not take {type(msg).__name__}"
    if sender.role not in allowed:
        return f"{type(msg).__name__} to a {receiver} comes only from {'/'.join(sorted(r.name.lower() for r in allowed))}, not {sender}"
    if isinstance(msg, (HelloMsg, TickDoneMsg)) and Role(msg.role) != sender.role:
        return f"{type(msg).__name__} says role {Role(msg.role).name.lower()}, sent by {sender}"
    if isinstance(msg, _OWN_INDEX) and sender.role == Role.AGENT and msg.robot_index != sender.robot_index:
        return f"{type(msg).__name__} about robot {msg.robot_index} sent by {sender}"
    if isinstance(msg, HelloMsg) and msg.listen_port not in (0, sender_port):
        return f"HELLO listen port {msg.listen_port} is not the port it was sent from ({sender_port})"
    if isinstance(msg, (GoalMsg, TrackMsg)) and sender.robot_index != fusion_index:
        return f"{type(msg).__name__} comes only from the fusion centre's agent, not {sender}"
    if receiver.role in (Role.AGENT, Role.FUSION):
        me = receiver.robot_index
        if isinstance(msg, (SensorMsg, GoalMsg, BeaconsMsg)) and msg.robot_index != me:
            return f"{type(msg).__name__} for robot {msg.robot_index} sent to agent {me}"
        if isinstance(msg, MeasurementMsg) and me not in (msg.sensor_index, fusion_index):
            return f"MEASUREMENT of sensor {msg.sensor_index} sent to agent {me}, neither that sensor nor the fusion centre"
        if isinstance(msg, StateMsg) and msg.robot_index == me:
            return f"STATE about robot {me} itself"
        if isinstance(msg, MocapPacket) and msg.receiver_id != me:
            return f"mocap packet addressed to robot {msg.receiver_id} sent to agent {me}"
    return None
