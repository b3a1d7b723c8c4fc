"""Contact events between robots and between robots and obstacles, from PyBullet contact points."""

from __future__ import annotations

from dataclasses import dataclass

from .world import World, p


@dataclass(frozen=True)
class ContactEvent:
    """A contact that began at t_s between a and b (robot or obstacle ids); kind says which pair."""

    t_s: float
    a: str
    b: str
    kind: str  # "robot-robot", "robot-obstacle" or "robot-wall"


class ContactTracker:
    """Reports each contact once, when it begins (a touching pair is one event, not one per step)."""

    def __init__(self, world: World):
        self.world = world
        self.robots = set(world.robots)
        self.walls = set(world.walls)
        self.active: set[tuple[int, int]] = set()
        self.events: list[ContactEvent] = []

    def update(self, t_s: float) -> list[ContactEvent]:
        """Poll the contact points of the last physics step; return the contacts that began."""
        now = set()
        for c in p.getContactPoints(physicsClientId=self.world.client):
            a, b = c[1], c[2]
            if a == self.world.ground or b == self.world.ground or a == b:
                continue
            if a in self.robots or b in self.robots:
                now.add((min(a, b), max(a, b)))
        new = []
        names = self.world.body_names
        for a, b in sorted(now - self.active):
            if a in self.robots and b in self.robots:
                kind = "robot-robot"
            else:
                if a not in self.robots:
                    a, b = b, a
                kind = "robot-wall" if b in self.walls else "robot-obstacle"
            new.append(ContactEvent(t_s, names[a], names[b], kind))
        self.active = now
        self.events.extend(new)
        return new
