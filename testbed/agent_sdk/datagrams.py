"""The datagram layer of an outside agent: what it sends (seq, signature) and what it takes.

``Sender`` numbers every datagram of the agent's one socket (the header's seq, section 3) and
signs it when the run signs (3.1). ``Receiver`` applies section 5 in its order to every datagram
that arrives: the source address (*foreign*), the codec's checks (its ``ProtocolError`` kinds),
the signature, the freshness rules of 5.2 (*replay*) and the table of 5.1 for an agent (*role*). A bad
datagram is counted under its kind and dropped; nothing here raises on what the network brings.
"""

from __future__ import annotations

from collections import Counter

from ..protocol import (MAGIC, BeaconsMsg, GoalMsg, MeasurementMsg, Message, MocapPacket, ProtocolError, Role,
                        SensorMsg, ShutdownMsg, StartMsg, StateMsg, decode_header, decode_mocap, decode_with_header)
from ..protocol.errors import RoleError
from ..protocol.freshness import FrameRule, SequenceRule
from .run_info import Address, Endpoint, RunInfo

_FLAGS = 7  # header offset of the flags byte (bit 0: signed)


class Sender:
    """Encodes what robot ``index``'s agent sends: seq 0, 1, 2, ... over every type, signed when
    the run signs."""

    def __init__(self, info: RunInfo, index: int) -> None:
        self.seq = 0
        self._signer = None
        if info.signing is not None:
            from ..protocol.signing import Signer
            self._signer = Signer(info.signing.key, Role.AGENT, index, info.run_id)

    def encode(self, msg: Message) -> bytes:
        data = msg.encode(self.seq)
        self.seq = (self.seq + 1) % 2**32
        return self._signer.sign(data, project=True) if self._signer is not None else data


class Receiver:
    """Robot ``index``'s receiver rules. ``dropped`` counts the refused datagrams per kind;
    ``received`` every datagram handed to ``accept``."""

    def __init__(self, info: RunInfo, index: int, n_robots: int, fusion_index: int | None = None) -> None:
        self.info, self.index, self.n_robots, self.fusion_index = info, index, n_robots, fusion_index
        self.received = 0
        self.dropped: Counter[str] = Counter()
        self._seqs, self._frames = SequenceRule(), FrameRule()
        self._verifier = None
        if info.signing is not None:
            from ..protocol.signing import Verifier
            self._verifier = Verifier(info.signing.key, info.run_id, info.signing.window_s)

    def accept(self, data: bytes, addr: Address) -> tuple[Endpoint, Message | MocapPacket] | None:
        """(sender, message) when the datagram may be used, else None (counted)."""
        self.received += 1
        sender = self.info.sender(addr)
        if sender is None:
            self.dropped["foreign"] += 1
            return None
        try:
            msg, seq = self._decode(bytes(data), sender)
        except ProtocolError as exc:
            self.dropped[exc.kind] += 1
            return None
        # An agent gets no HELLO (5.1): every seq is judged alike.
        rule, verdict = ((self._frames, self._frames.judge(addr, msg.frame)) if seq is None
                         else (self._seqs, self._seqs.judge(addr, seq)))
        if verdict is None:
            self.dropped["replay"] += 1
            return None
        if not self._allowed(sender, msg):
            self.dropped["role"] += 1
            return None
        rule.take(verdict)
        return sender, msg

    def _decode(self, data: bytes, sender: Endpoint) -> tuple[Message | MocapPacket, int | None]:
        project = data[:4] == MAGIC
        if self._verifier is not None:
            if project:
                # Steps 2-6 come before the signature (step 7): the header with the signed flag
                # cleared must be a good one.
                unflagged = data[:_FLAGS] + bytes([data[_FLAGS] & 0xFE]) + data[_FLAGS + 1:] if len(data) > _FLAGS else data
                decode_header(unflagged)
            data, by = self._verifier.check(data, project=project)
            if (by.role, by.robot_index) != (sender.role, sender.wire_index):
                raise RoleError(f"signed by ({by.role}, {by.robot_index}), sent from {sender.address}")
        if not project:
            return decode_mocap(data, self.n_robots), None
        header, msg = decode_with_header(data, n_robots=self.n_robots)
        return msg, header.seq

    def _allowed(self, sender: Endpoint, msg: object) -> bool:
        """Section 5.1, the rows whose receiver is agent *i*."""
        me, role = self.index, sender.role
        if isinstance(msg, (SensorMsg, BeaconsMsg)):
            return role == Role.SIM and msg.robot_index == me
        if isinstance(msg, MeasurementMsg):
            return role == Role.SIM and me in (msg.sensor_index, self.fusion_index)
        if isinstance(msg, (StartMsg, ShutdownMsg)):
            return role == Role.SIM
        if isinstance(msg, StateMsg):
            return role == Role.AGENT and msg.robot_index == sender.robot_index != me
        if isinstance(msg, GoalMsg):
            return role == Role.AGENT and sender.robot_index == self.fusion_index and msg.robot_index == me
        if isinstance(msg, MocapPacket):
            return role == Role.MOCAP and msg.receiver_id == me
        return False


__all__ = ["Receiver", "Sender"]
