"""tools/bench_sweep.py: Ray's cost beyond local split into its start, a fixed cost per run and
a share of the runs' own time, from paired sweeps, against values worked out by hand."""

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("bench_sweep", ROOT / "tools" / "bench_sweep.py")
bench_sweep = sys.modules["bench_sweep"] = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bench_sweep)


def test_rays_cost_is_its_start_a_fixed_cost_per_run_and_a_share_of_the_runs_time():
    # Two runs a sweep. First pair: the local sweep spends 4 s outside its runs' 20 s; the Ray
    # sweep starts Ray in 5 s, its runs take 22 s (10 % longer) and it spends 9 s outside them,
    # 5 s more than local: 2.5 s a run.
    local = [{"wall_s": 24.0, "runs_s": 20.0, "start_s": None}, {"wall_s": 30.0, "runs_s": 25.0, "start_s": None},
             {"wall_s": 20.0, "runs_s": 16.0, "start_s": None}]
    ray = [{"wall_s": 36.0, "runs_s": 22.0, "start_s": 5.0}, {"wall_s": 41.0, "runs_s": 27.5, "start_s": 3.0},
           {"wall_s": 33.2, "runs_s": 19.2, "start_s": 4.0}]
    cost = bench_sweep.ray_cost(local, ray, runs=2)
    assert cost["fixed_s_per_run_each"] == [2.5, 2.75, 3.0] and cost["share_each"] == [0.1, 0.1, 0.2]
    assert (cost["start_s"], cost["fixed_s_per_run"], cost["share"]) == (4.0, 2.75, 0.1)  # medians over the pairs
