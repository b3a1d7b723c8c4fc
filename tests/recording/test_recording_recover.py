"""A run killed outright (SIGKILL) keeps its recording up to the last flush, and `testbed recover`
makes that file one that every Rerun tool reads: checked with a real run, `kill -9` and the
Rerun command line, and piece by piece with the recorder on its own."""

import json
import math
import os
import signal
import subprocess
import sys
import warnings
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from progress_helpers import SimClock, wait_for
from testbed.recording import recorder as R
from testbed.recording.readback import IncompleteRecording, blueprint, entity_rows, scalar_series, transforms
from testbed.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "scenarios" / "drive_demo.yaml"
FLUSH_S = 1.0
RERUN = Path(sys.executable).parent / "rerun"  # the command rerun-sdk installs


def run_testbed(*args):
    return subprocess.run([sys.executable, "-m", "testbed.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=ROOT, timeout=300)


def verify(path):
    return subprocess.run([str(RERUN), "rrd", "verify", str(path)], capture_output=True, text=True, timeout=300,
                          env={**os.environ, "RERUN_ANALYTICS": "0"})


def group_gone(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return True
    return False


def test_a_run_killed_outright_is_recovered_up_to_its_last_flush(tmp_path):
    out = tmp_path / "run"
    # Its own process group, as a shell job is: the kill reaches every process of the run.
    proc = subprocess.Popen([sys.executable, "-m", "testbed.cli", "run", str(DEMO), "--out", str(out),
                             "--duration", "600", "--set", f"outputs.flush_every_s={FLUSH_S}"], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    try:
        clock = SimClock(proc)
        clock.wait_past(3.5, timeout_s=240)  # past three flushes
        seen_s = clock.t_s  # the bar shows a tick once its participants, the recorder's flush included, are done
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    wait_for(lambda: group_gone(proc.pid), 30, "the run's processes to exit")
    rrd = out / "recording.rrd"
    assert not (out / "metrics.json").exists()  # written at the end of a run: a kill leaves none
    assert verify(rrd).returncode != 0, "a killed run's file has no footer (what recovery is for)"
    # A kill inside a write would also cut its last message short (the viewer then opens nothing).
    torn = tmp_path / "torn.rrd"
    torn.write_bytes(rrd.read_bytes()[:-100])
    with warnings.catch_warnings(), pytest.raises(IncompleteRecording, match="testbed recover"):
        warnings.simplefilter("ignore")  # the reader's note that the file has no footer
        entity_rows(torn)

    res = run_testbed("recover", out)
    assert res.returncode == 0, res.stderr
    brief = json.loads(res.stdout)
    assert brief["rewritten"] is True and brief["metrics"] is None
    assert "metrics.json: not written" in res.stderr and "scenario.resolved.yaml" in res.stderr
    check = verify(rrd)
    assert check.returncode == 0 and "1 file verified" in check.stdout + check.stderr, check.stderr

    # Everything up to the last flush before the kill, row by row, read back by the project's reader.
    dt = 1 / 50  # outputs.record_hz
    last_flush_s = math.floor((seen_s - 0.05) / FLUSH_S) * FLUSH_S  # the bar prints one decimal, rounded
    t, speed = scalar_series(rrd, "/plots/speed/r0")
    assert t[-1] >= last_flush_s - dt - 1e-9, (t[-1], seen_s)
    assert t[0] <= dt and np.allclose(np.diff(t), dt), "no batch is missing before the last"
    # The recovered file's time is its newest entity's. A kill that falls inside a flush leaves
    # that flush's first entities written whole and the rest (the speed plot among them) one
    # flush behind: seen on a loaded machine (4.0 s against 3.0 s with 1 s flushes).
    assert t[-1] - dt <= brief["sim_time_s"] <= t[-1] + FLUSH_S + dt, (brief["sim_time_s"], t[-1])
    assert speed.max() > 0.3  # r0 drives at 0.4 m/s from the start
    tp, xyz, _ = transforms(rrd, "/world/robots/r0")
    # The poses too (and the initial one, at 0), to the same flush or, for a kill inside one, the one beside it.
    assert abs(tp[-1] - t[-1]) <= FLUSH_S + dt and np.all(np.isfinite(xyz))
    assert any(v.get("ViewBlueprint:display_name") == "Arena" for v in blueprint(rrd).values()), "the layout is kept"

    # Of a message cut short, recovery keeps every whole message before it.
    res = run_testbed("recover", torn)
    assert res.returncode == 0, res.stderr
    assert verify(torn).returncode == 0
    t_torn, _ = scalar_series(torn, "/plots/speed/r0")
    assert 0 < len(t_torn) <= len(t) and np.array_equal(t_torn, t[:len(t_torn)])

    # Recovering again changes nothing.
    before = rrd.read_bytes()
    res = run_testbed("recover", out)
    assert res.returncode == 0 and json.loads(res.stdout)["rewritten"] is False
    assert rrd.read_bytes() == before


GEOMETRY = SimpleNamespace(footprint_m=(0.2, 0.15))


def _feed(rec, scn, ticks: int) -> None:
    n = len(scn.robots)
    for k in range(ticks):
        pose = np.column_stack([np.full(n, 1.0 + 0.001 * k), np.arange(n, dtype=float) + 1, np.zeros(n)])
        rec.add(SimpleNamespace(tick=k, t_s=(k + 1) / scn.physics.control_hz, pose=pose, velocity=np.zeros((n, 3)),
                                wheel_speed_radps=np.zeros((n, 2)), torque_nm=np.zeros((n, 2))))


def _samples_now(path: Path, entity: str) -> int:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the reader's note that the file (still open) has no footer yet
        return len(scalar_series(path, entity)[0])


def test_each_flush_is_in_the_file_when_it_returns(tmp_path):
    """What a kill just after a flush leaves: the whole batch, each message whole, not what the
    SDK's background writer had got round to (with a batch of the default 5 s, next to nothing)."""
    scn = load_scenario(DEMO)
    path = tmp_path / "recording.rrd"
    rec = R.Recorder(path, scn, GEOMETRY, "test")
    _feed(rec, scn, rec.flush_ticks)  # one flush, on the last tick
    per_flush = round(scn.outputs.flush_every_s * scn.outputs.record_hz)
    # The last entity the batch sends first: the file is read at once, as a kill would find it.
    for rid in reversed(rec.ids):
        assert _samples_now(path, f"/plots/torque/{rid}/right") == per_flush
        assert _samples_now(path, f"/plots/speed/{rid}") == per_flush
    rec.close(scn.outputs.flush_every_s)


def test_recover_leaves_alone_what_it_cannot_or_must_not_rewrite(tmp_path):
    scn = load_scenario(DEMO, [f"outputs.flush_every_s={FLUSH_S}"])
    run = tmp_path / "run"
    run.mkdir()
    rec = R.Recorder(run / "recording.rrd", scn, GEOMETRY, "test")
    _feed(rec, scn, rec.flush_ticks)
    res = run_testbed("recover", run)  # the run is still writing it: a rewrite would lose the rest
    assert res.returncode == 2 and "still writing" in res.stderr, res.stderr
    rec.close(FLUSH_S)
    res = run_testbed("recover", run)
    assert res.returncode == 0 and json.loads(res.stdout)["rewritten"] is False, res.stderr

    junk = tmp_path / "junk.rrd"
    junk.write_bytes(b"not a recording")
    res = run_testbed("recover", junk)
    assert res.returncode == 2 and str(junk) in res.stderr, res.stderr
    assert junk.read_bytes() == b"not a recording"
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no copy left behind

    res = run_testbed("recover", tmp_path / "empty")
    assert res.returncode == 2 and "no recording.rrd" in res.stderr
