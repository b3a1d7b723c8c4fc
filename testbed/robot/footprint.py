"""The robot's footprint read from its URDF without PyBullet, for checks made before a run.

Scenario validation must not start a physics engine, yet it must know how large a robot is to
refuse robots that overlap, sit inside an obstacle or stand outside the arena. The outer extent
is computed as `testbed.sim.world.read_geometry` computes it from the loaded body (a test holds
the two equal), so the URDF stays the one source of the robot's size.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from functools import lru_cache
from pathlib import Path

ASSETS = Path(__file__).resolve().parents[2] / "assets" / "urdf"
TYRE_WIDTH_OF_RADIUS = 0.4  # the tyre is 0.04 m wide at a 0.05 m radius


@lru_cache(maxsize=None)
def footprint_m(urdf: str = "robot") -> tuple[float, float]:
    """Outer [length along x, width along y] of chassis and wheels [m] of assets/urdf/<urdf>.urdf."""
    root = ET.parse(ASSETS / f"{urdf}.urdf").getroot()
    wheels = [j for j in root.findall("joint") if j.get("name", "").startswith("wheel_")]
    xy = [tuple(float(v) for v in j.find("origin").get("xyz").split()[:2]) for j in wheels]
    link = root.find(f"link[@name='{wheels[0].find('child').get('link')}']")
    radius = float(link.find("collision/geometry/sphere").get("radius"))
    xs, ys = [p[0] for p in xy], [p[1] for p in xy]
    tyres = max(ys) - min(ys) + 2 * radius * TYRE_WIDTH_OF_RADIUS
    base = root.find("link[@name='base_link']/collision/geometry/box")
    if base is None:  # a round chassis (gritsbot.urdf): as wide as it is long
        diameter = 2 * float(root.find("link[@name='base_link']/collision/geometry/cylinder").get("radius"))
        return float(max(diameter, max(xs) - min(xs) + 2 * radius)), float(max(diameter, tyres))
    chassis_x = float(base.get("size").split()[0])
    length = max(chassis_x, max(xs) - min(xs) + 2 * radius)
    return float(length), float(tyres)
