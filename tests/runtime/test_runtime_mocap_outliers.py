"""Bad mocap poses on the full stack: one absurd pose, a marker swap between two robots, then the
mocap origin moving for good. Each agent rejects what does not fit (counted), loses its lock
after a run of rejections, halts its robot and relocks on the consistent stream."""

import numpy as np

from runtime_helpers import SCENARIOS
from testbed.recording.readback import scalar_series
from testbed.runner import run_scenario
from testbed.scenario import load_scenario

CORRUPTIONS = ("mocap.corruptions=["
               "{kind: outlier, start_s: 3.5, end_s: 3.505, robots: [r0], pose: [1.0e+30, 1.0e+30, 1.0]},"
               "{kind: swap, start_s: 4.5, end_s: 4.7, robots: [r1, r2]},"
               "{kind: offset, start_s: 6.0, offset_m: [0.8, 0.0]}]")


def test_outlier_swap_and_origin_jump(tmp_path):
    m = run_scenario(load_scenario(SCENARIOS / "waypoints3.yaml", ["duration_s=8.5", CORRUPTIONS]), tmp_path,
                     progress=False)
    assert m["error"] is None and m["process_events"] == []
    a = {rid: r["agent"] for rid, r in m["robots"].items()}
    # The origin jump: every robot rejects 50 poses in a row, loses its lock, halts, relocks.
    for rid in a:
        assert a[rid]["relocks"] == 1, rid
        assert a[rid]["halts"] == 1 and not a[rid]["halted_at_end"], rid
    # Before that: r0's one absurd pose and the 20 swapped frames of r1 and r2, each rejected
    # (by the yaw gate or the innovation gate, whichever sees it first).
    rejected = {rid: x["mocap_gate_rejections"] + x["yaw_rejections"] - 50 for rid, x in a.items()}
    assert rejected["r0"] == 1, a["r0"]
    for rid in ("r1", "r2"):
        assert 19 <= rejected[rid] <= 21, a[rid]
    # The estimate never went where the bad poses pointed: until the origin moved it stayed
    # within centimetres of the truth; afterwards it follows the moved mocap (0.8 m off).
    for rid in a:
        t, err = scalar_series(tmp_path / "recording.rrd", f"/plots/est_error/{rid}")
        ok = np.isfinite(err)
        assert np.max(err[ok & (t > 2.5) & (t < 6.0)]) < 0.03, rid
        assert abs(np.median(err[ok & (t > 7.0)]) - 0.8) < 0.05, rid
        # Halted while the lock was lost: no command moved the robot from 6.5 s to 6.6 s.
        tc, v = scalar_series(tmp_path / "recording.rrd", f"/plots/command/{rid}/v")
        assert np.all(v[(tc > 6.52) & (tc < 6.58)] == 0.0), rid
    assert any("relocked 1 time(s)" in w for w in m["warnings"])
