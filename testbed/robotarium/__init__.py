"""Robotarium scripts on the testbed: ``from testbed.robotarium import Robotarium`` in a script,
or `testbed robotarium SCRIPT.py` for a script written for the Robotarium's own ``rps``
package, unchanged (docs/robotarium.md)."""

from .api import Robotarium
from .session import ROBOTARIUM_VERSION

__all__ = ["Robotarium", "ROBOTARIUM_VERSION"]
