"""Physics-simulated multi-robot testbed."""

__version__ = "0.1.0"
