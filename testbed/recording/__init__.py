"""Rerun recordings of runs."""
