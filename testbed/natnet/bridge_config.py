"""`testbed mocap-bridge`'s configuration: a small YAML file, or the robots of a scenario.

```yaml
server: 192.168.1.10:1510        # Motive's command port (host:port)
local_host: 192.168.1.20         # this machine's address on that network (default 127.0.0.1)
multicast_group: null            # read frames from Motive's multicast group instead of unicast
version: null                    # ask for this bitstream ("3.1", unicast), null: what Motive streams
up_axis: y                       # Motive's streaming up axis (y, its default, or z)
units: m                         # m (Motive's default) or mm
transform: {offset_m: [0, 0], rotation_rad: 0, flip_y: false}   # Motive ground plane -> packet frame
robots:                          # in robot index order: robot 0 first
  - {name: robot1, destination: "192.168.1.31:5005"}   # a body by its Motive name ...
  - {id: 2, destination: "192.168.1.32:5005"}          # ... or by its streaming id
to: []                           # extra host:port listeners that get every robot's packet
send_from: null                  # host:port to send from: the testbed's agents take mocap packets only
                                 # from the mocap's entry in endpoints.json (docs/protocol.md section 2)
```
"""

from __future__ import annotations

import math
from pathlib import Path

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ..mocap.frames import MocapTransform
from .bridge import BodyMap, BridgeConfig


def _address(text: str) -> str:
    host, _, port = text.rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"expected 'host:port', got {text!r}")
    return text


def split_address(text: str) -> tuple[str, int]:
    host, _, port = text.rpartition(":")
    return host, int(port)


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class RobotEntry(_Strict):
    name: str | None = Field(None, description="The rigid body's name in Motive's model definitions.")
    id: int | None = Field(None, ge=0, description="The rigid body's streaming id.")
    destination: str | None = Field(None, description="host:port of the robot's agent (its thesis packets).")

    @field_validator("destination")
    @classmethod
    def _dest(cls, v):
        return None if v is None else _address(v)

    @model_validator(mode="after")
    def _one(self):
        if (self.name is None) == (self.id is None):
            raise ValueError("give exactly one of name or id")
        return self


class TransformEntry(_Strict):
    offset_m: tuple[float, float] = (0.0, 0.0)
    rotation_rad: float = Field(0.0, ge=-math.pi, le=math.pi)
    flip_y: bool = False


class BridgeFile(_Strict):
    server: str = Field("127.0.0.1:1510", description="Motive's command port, host:port.")
    local_host: str = "127.0.0.1"
    multicast_group: str | None = None
    version: str | None = None
    up_axis: str = Field("y", pattern="^[yz]$")
    units: str = Field("m", pattern="^(m|mm)$")
    transform: TransformEntry = TransformEntry()
    robots: tuple[RobotEntry, ...] = Field(min_length=1)
    to: tuple[str, ...] = ()
    send_from: str | None = Field(None, description="host:port the packets are sent from; default an ephemeral port on local_host.")

    @field_validator("send_from")
    @classmethod
    def _send_from(cls, v):
        return None if v is None else _address(v)

    @field_validator("server")
    @classmethod
    def _server(cls, v):
        return _address(v)

    @field_validator("to")
    @classmethod
    def _to(cls, v):
        return tuple(_address(d) for d in v)

    def bridge_config(self) -> BridgeConfig:
        t = self.transform
        return BridgeConfig(
            bodies=tuple(BodyMap(i, r.name, r.id) for i, r in enumerate(self.robots)), up_axis=self.up_axis,
            units=self.units, transform=MocapTransform(offset_m=t.offset_m, rotation_rad=t.rotation_rad, flip_y=t.flip_y))

    def destinations(self) -> dict[int, list[tuple[str, int]]]:
        """robot index -> the addresses its packets go to (its agent's, and every extra listener)."""
        extra = [split_address(d) for d in self.to]
        return {i: ([split_address(r.destination)] if r.destination else []) + extra for i, r in enumerate(self.robots)}


class BridgeConfigError(ValueError):
    """A bridge configuration that does not validate (the message names each problem)."""


def load_bridge_file(path: str | Path) -> BridgeFile:
    try:
        doc = yaml.safe_load(Path(path).read_text())
        return BridgeFile.model_validate(doc or {})
    except (OSError, yaml.YAMLError) as exc:
        raise BridgeConfigError(f"mocap-bridge config {path}: {exc}") from None
    except ValidationError as exc:
        lines = [f"{'.'.join(map(str, e['loc']))}: {e['msg']}" for e in exc.errors()]
        raise BridgeConfigError(f"mocap-bridge config {path}: " + "; ".join(lines)) from None


def from_scenario(scn, server: str | None = None) -> BridgeFile:
    """The bridge for a scenario's robots: body names = robot ids, robot order = index, the
    stream's axes and units = the scenario's mocap.natnet, each agent robot's packets to its
    agent's address when the scenario fixes its port (port 0 is chosen per run: use --to)."""
    nat = scn.mocap.natnet
    robots = []
    for r in scn.robots:
        fixed = r.drive in ("agent", "external") and r.agent.port
        robots.append(RobotEntry(name=r.id, destination=f"{r.agent.host}:{r.agent.port}" if fixed else None))
    return BridgeFile(server=server or f"{nat.host}:{nat.command_port or 1510}", up_axis=nat.up_axis, units=nat.units,
                      robots=tuple(robots))
