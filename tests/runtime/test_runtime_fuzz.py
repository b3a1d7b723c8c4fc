"""A whole lockstep run under hostile traffic of every kind, signing on: the trajectories are
bit-identical to the same run without it (tools/fuzz_run.py; 3000 datagrams in the long test,
100 000 in the slow one)."""

import json
import subprocess
import sys

import pytest

from runtime_helpers import ROOT

KINDS_SEEN_BY_EVERY_PROCESS = ("foreign", "unsigned", "signature", "version", "type")


def fuzz(tmp_path, datagrams, duration_s):
    report = tmp_path / "fuzz.json"
    p = subprocess.run([sys.executable, str(ROOT / "tools" / "fuzz_run.py"), "--datagrams", str(datagrams),
                        "--duration", str(duration_s), "--json", str(report)], cwd=ROOT, capture_output=True,
                       timeout=900)
    assert p.returncode == 0, p.stderr.decode()[-3000:]
    return json.loads(report.read_text())


def check(r, datagrams):
    assert r["datagrams_sent"] == datagrams
    assert r["bit_identical"] and r["process_events"] == [] and r["error"] is None
    assert set(r["dropped"]) == {"sim", "recorder", "mocap", "agent-r0", "agent-r1", "agent-r2"}
    for who, drops in r["dropped"].items():
        for kind in KINDS_SEEN_BY_EVERY_PROCESS:
            assert drops.get(kind, 0) > 0, (who, kind, drops)
    # Every hostile datagram that reached a process was dropped: what it accepted is the run's own.
    total_dropped = sum(sum(d.values()) for d in r["dropped"].values())
    assert total_dropped == datagrams, (total_dropped, datagrams)
    assert all(v == 0 for v in r["deadline_misses"].values()), r["deadline_misses"]


@pytest.mark.long  # two full-stack runs and a flood: about 30 s; CI runs it with -m long
def test_hostile_datagrams_of_every_kind_leave_a_signed_lockstep_run_bit_identical(tmp_path):
    check(fuzz(tmp_path, 3000, 2.0), 3000)


@pytest.mark.slow
def test_one_hundred_thousand_hostile_datagrams(tmp_path):
    check(fuzz(tmp_path, 100_000, 10.0), 100_000)
