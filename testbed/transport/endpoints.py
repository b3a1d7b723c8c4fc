"""``endpoints.json``: where every process of a run listens, and what it must know before its
first datagram (format in ``docs/protocol.md`` section 2).

    {"protocol_version": 2, "run_id": 2917345114,
     "signing": {"required": false},
     "mocap_to_arena": {"offset_m": [2.5, 2.5], "rotation_rad": 0.0, "flip_y": false},
     "endpoints": [{"role": "sim", "robot_id": null, "host": "127.0.0.1", "port": 40123},
                   {"role": "agent", "robot_id": 0, "host": "127.0.0.1", "port": 40125}, ...]}

role is the lower-case name of ``testbed.protocol.Role``; robot_id is the robot index for an
agent and null otherwise. run_id is START's; signing says whether datagrams must be signed and,
when the key is made for the run, the file beside endpoints.json that holds it (hex).
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from testbed.protocol.codec import MAX_ROBOTS, PROTOCOL_VERSION, Role


@dataclass(frozen=True, slots=True)
class EndpointInfo:
    """One process's listening address: role, robot_id (agents only), host, port."""

    role: Role
    robot_id: int | None
    host: str
    port: int

    def __post_init__(self) -> None:
        object.__setattr__(self, "role", Role(self.role))
        if (self.role == Role.AGENT) != (self.robot_id is not None):
            raise ValueError(f"EndpointInfo: robot_id must be set for agents only, got {self.role.name} "
                             f"with robot_id={self.robot_id!r}")
        if self.robot_id is not None and not (isinstance(self.robot_id, int) and 0 <= self.robot_id < MAX_ROBOTS):
            raise ValueError(f"EndpointInfo: robot_id must be in [0, {MAX_ROBOTS}), got {self.robot_id!r}")
        if not (isinstance(self.port, int) and 1 <= self.port <= 65535):
            raise ValueError(f"EndpointInfo: port must be in [1, 65535], got {self.port!r}")
        if not isinstance(self.host, str) or not self.host:
            raise ValueError(f"EndpointInfo: host must be a non-empty string, got {self.host!r}")

    @property
    def address(self) -> tuple[str, int]:
        return (self.host, self.port)

    def to_json(self) -> dict:
        return {"role": self.role.name.lower(), "robot_id": self.robot_id, "host": self.host, "port": self.port}


@dataclass(frozen=True, slots=True)
class RunInfo:
    """The run-wide part of endpoints.json. signing: {"required": bool, "key_file": name,
    "key_env": name, "window_s": s} (the last three only when required). mocap_to_arena:
    {"offset_m": [x, y], "rotation_rad": a, "flip_y": bool} (``testbed.mocap.frames``)."""

    run_id: int
    signing: dict
    mocap_to_arena: dict | None
    endpoints: tuple[EndpointInfo, ...]
    natnet: dict | None = None  # {"host", "command_port", "data_port", "multicast_group", "version"} when served

    def peers(self) -> dict[tuple[str, int], object]:
        """address -> ``Peer``, for ``Endpoint(peers=...)``."""
        from testbed.protocol.acceptance import Peer
        return {e.address: Peer(e.role, e.robot_id) for e in self.endpoints}

    def find(self, role: Role, robot_id: int | None = None) -> EndpointInfo:
        return next(e for e in self.endpoints if e.role == role and e.robot_id == robot_id)


def write_endpoints(path: str | Path, endpoints: Iterable[EndpointInfo], *, run_id: int = 0,
                    signing: dict | None = None, mocap_to_arena: dict | None = None, natnet: dict | None = None) -> None:
    """Write ``endpoints.json`` (atomically: a reader never sees half a file). natnet: where the
    mocap process serves NatNet, when it does (the key is left out otherwise)."""
    path = Path(path)
    doc = {"protocol_version": PROTOCOL_VERSION, "run_id": int(run_id), "signing": signing or {"required": False},
           "mocap_to_arena": mocap_to_arena, "endpoints": [e.to_json() for e in endpoints]}
    if natnet is not None:
        doc["natnet"] = natnet
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(doc, indent=2) + "\n")
    tmp.replace(path)


def read_endpoints(path: str | Path) -> list[EndpointInfo]:
    """Read and validate ``endpoints.json``'s endpoints; raises ValueError naming the bad entry."""
    return list(read_run_info(path).endpoints)


def read_run_info(path: str | Path) -> RunInfo:
    """Read and validate the whole of ``endpoints.json``; raises ValueError naming what is wrong."""
    doc = json.loads(Path(path).read_text())
    if doc.get("protocol_version") != PROTOCOL_VERSION:
        raise ValueError(f"{path}: protocol_version {doc.get('protocol_version')!r}, expected {PROTOCOL_VERSION}")
    out = []
    for i, e in enumerate(doc.get("endpoints", [])):
        try:
            role = Role[str(e["role"]).upper()]
            out.append(EndpointInfo(role, e["robot_id"], e["host"], e["port"]))
        except (KeyError, TypeError, ValueError) as err:
            raise ValueError(f"{path}: endpoints[{i}] = {e!r}: {err}") from None
    run_id = doc.get("run_id", 0)
    if not (isinstance(run_id, int) and 0 <= run_id < 2**32):
        raise ValueError(f"{path}: run_id must be a uint32, got {run_id!r}")
    signing = doc.get("signing") or {"required": False}
    if not isinstance(signing, dict) or not isinstance(signing.get("required"), bool):
        raise ValueError(f"{path}: signing must be an object with a boolean 'required', got {signing!r}")
    natnet = doc.get("natnet")
    if natnet is not None and not (isinstance(natnet, dict) and all(
            isinstance(natnet.get(k), int) and 1 <= natnet[k] <= 65535 for k in ("command_port", "data_port"))):
        raise ValueError(f"{path}: natnet must name a command_port and a data_port, got {natnet!r}")
    return RunInfo(run_id, signing, doc.get("mocap_to_arena"), tuple(out), natnet)
