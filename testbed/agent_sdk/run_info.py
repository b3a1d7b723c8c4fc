"""``DIR/endpoints.json`` as an outside program reads it (docs/protocol.md section 2).

Read from the document, not from ``testbed.transport``: where every process listens, the run id
START must carry, whether datagrams are signed (and where the key is), and the mocap-to-arena
transform an agent needs to use the thesis mocap packets.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

from ..protocol import NO_ROBOT, PROTOCOL_VERSION, Role

Address = tuple[str, int]


@dataclass(frozen=True, slots=True)
class Endpoint:
    """One process of the run: role, robot index (agents only, else None), where it listens."""

    role: Role
    robot_index: int | None
    host: str
    port: int

    @property
    def address(self) -> Address:
        return (self.host, self.port)

    @property
    def wire_index(self) -> int:
        """The robot index as a signature trailer carries it (0xFFFF: no robot)."""
        return NO_ROBOT if self.robot_index is None else self.robot_index

    def matches(self, addr: Address) -> bool:
        """A datagram from ``addr`` is this process's (a host of 0.0.0.0 matches any host)."""
        return addr[1] == self.port and (self.host == "0.0.0.0" or addr[0] == self.host)


@dataclass(frozen=True, slots=True)
class MocapToArena:
    """p_arena = R(rotation_rad) S p_mocap + offset_m, S = diag(1, -1) when flip_y;
    yaw_arena = rotation_rad +- yaw_mocap (- when flipped), wrapped to (-pi, pi]."""

    offset_m: tuple[float, float] = (0.0, 0.0)
    rotation_rad: float = 0.0
    flip_y: bool = False

    def to_arena(self, x_m: float, y_m: float, yaw_rad: float) -> tuple[float, float, float]:
        s = -1.0 if self.flip_y else 1.0
        c, n = math.cos(self.rotation_rad), math.sin(self.rotation_rad)
        y_m = s * y_m
        yaw = self.rotation_rad + s * yaw_rad
        yaw = math.pi - (math.pi - yaw) % (2.0 * math.pi)
        return (c * x_m - n * y_m + self.offset_m[0], n * x_m + c * y_m + self.offset_m[1], yaw)


@dataclass(frozen=True, slots=True)
class Signing:
    """A signing run's shared key [bytes] and replay window [s] (section 3.1)."""

    key: bytes
    window_s: float

    def __repr__(self) -> str:  # never print the key
        return f"Signing(key=<{len(self.key)} bytes>, window_s={self.window_s})"


@dataclass(frozen=True, slots=True)
class RunInfo:
    """The whole of endpoints.json: run_id (START's), signing (None: the run does not sign),
    mocap_to_arena, and every endpoint."""

    run_id: int
    endpoints: tuple[Endpoint, ...]
    mocap_to_arena: MocapToArena = MocapToArena()
    signing: Signing | None = None

    def find(self, role: Role, robot_index: int | None = None) -> Endpoint:
        for e in self.endpoints:
            if e.role == role and e.robot_index == robot_index:
                return e
        who = role.name.lower() + ("" if robot_index is None else f" {robot_index}")
        raise LookupError(f"endpoints.json lists no {who}")

    def sender(self, addr: Address) -> Endpoint | None:
        """The process ``addr`` belongs to, or None (a *foreign* datagram)."""
        return next((e for e in self.endpoints if e.matches(addr)), None)


def parse_run_info(doc: dict, folder: Path) -> RunInfo:
    """endpoints.json's content; ``folder`` holds it (and a signing run's key file). ValueError
    naming the field when something is not as section 2 says."""
    if doc.get("protocol_version") != PROTOCOL_VERSION:
        raise ValueError(f"endpoints.json: protocol_version {doc.get('protocol_version')!r}, this SDK speaks "
                         f"{PROTOCOL_VERSION}")
    run_id = doc.get("run_id")
    if not (isinstance(run_id, int) and 0 <= run_id < 2**32):
        raise ValueError(f"endpoints.json: run_id must be a uint32, got {run_id!r}")
    eps = []
    for k, e in enumerate(doc.get("endpoints") or []):
        try:
            role = Role[str(e["role"]).upper()]
            index = e["robot_id"]
            if (role == Role.AGENT) != isinstance(index, int):
                raise ValueError("robot_id must be an index for an agent and null otherwise")
            eps.append(Endpoint(role, index, str(e["host"]), int(e["port"])))
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"endpoints.json: endpoints[{k}] = {e!r}: {exc}") from None
    m = doc.get("mocap_to_arena") or {}
    transform = MocapToArena(tuple(float(v) for v in m.get("offset_m", (0.0, 0.0))), float(m.get("rotation_rad", 0.0)),
                             bool(m.get("flip_y", False)))
    return RunInfo(run_id, tuple(eps), transform, _signing(doc.get("signing") or {"required": False}, folder))


def _signing(doc: dict, folder: Path) -> Signing | None:
    if not doc.get("required"):
        return None
    from ..protocol.signing import DEFAULT_WINDOW_S, key_from_env, parse_key
    if doc.get("key_file"):
        path = folder / doc["key_file"]
        key = parse_key(path.read_text(), str(path))
    elif doc.get("key_env"):
        key = key_from_env(doc["key_env"])
    else:
        raise ValueError(f"endpoints.json: signing is required but names neither key_file nor key_env: {doc!r}")
    return Signing(key, float(doc.get("window_s", DEFAULT_WINDOW_S)))


def wait_for_run_info(path: str | Path, timeout_s: float) -> RunInfo:
    """endpoints.json once it exists (the run writes it atomically, before the first tick);
    TimeoutError after ``timeout_s``."""
    path = Path(path)
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            text = path.read_text()
        except FileNotFoundError:
            if time.monotonic() > deadline:
                raise TimeoutError(f"{path} did not appear within {timeout_s:g} s: is the run started?") from None
            time.sleep(0.05)
            continue
        return parse_run_info(json.loads(text), path.parent)


__all__ = ["Address", "Endpoint", "MocapToArena", "RunInfo", "Signing", "parse_run_info", "wait_for_run_info"]
