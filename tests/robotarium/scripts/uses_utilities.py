"""A script that takes the Robotarium's own utilities (needs its package installed)."""

from rps.utilities.misc import generate_random_poses  # noqa: F401
