"""tools/bench_physics.py --breakdown: where a physics step goes, timed inside the real loop,
and the simulator module left as it was found (the breakdown wraps its PyBullet)."""

import importlib.util
import sys
from pathlib import Path

import testbed.sim.simulator as simulator_module
from testbed.sim.world import p

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("bench_physics", ROOT / "tools" / "bench_physics.py")
bench_physics = sys.modules["bench_physics"] = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bench_physics)


def test_the_breakdown_times_each_part_inside_the_step_and_restores_the_loop():
    out = bench_physics.breakdown(3, 1000, seconds=0.05)
    parts = ["pybullet_step_us", "drive_calls_us", "read_calls_us", "firmware_control_us", "rest_us"]
    assert all(out[k] > 0 for k in parts), out
    assert abs(sum(out[k] for k in parts) - out["step_us"]) <= 0.4, out  # the parts make the step, to rounding
    assert simulator_module.p is p
    assert 0 < out["wrapper_us_per_call"] < out["step_us"] and "_noop_us" not in out  # its own cost, kept out of the parts
