"""Scenario files: schema (the single source of truth for parameters) and loading."""

from .loader import ScenarioError, dump_scenario, load_scenario, validate_scenario
from .schema import Scenario

__all__ = ["Scenario", "ScenarioError", "dump_scenario", "load_scenario", "validate_scenario"]
