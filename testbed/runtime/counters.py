"""Every process's datagram counters reach the run's metrics: a child writes its endpoint's
counters to RUN_DIR/<name>.counters.json when it ends (however its loop ends), a realtime mocap
its deadline loop's schedule too, and the simulator, which writes metrics.json after its
children have exited, reads them back."""

from __future__ import annotations

import json
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def reporting_counters(endpoint, run_dir: Path, name: str):
    """Use `endpoint` (an Endpoint) in a with-block; its counters are written when the block ends."""
    with endpoint as ep:
        try:
            yield ep
        finally:
            (Path(run_dir) / f"{name}.counters.json").write_text(json.dumps(ep.counters))
            if ep.other_versions:
                (Path(run_dir) / f"{name}.versions.json").write_text(json.dumps(ep.other_versions))


def _read(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None  # not written, or a child killed while writing: lost, the run is not


def read_counters(run_dir: Path) -> dict[str, dict]:
    """{process name: counters} of the children that wrote theirs."""
    found = {f.name.removesuffix(".counters.json"): _read(f) for f in sorted(Path(run_dir).glob("*.counters.json"))}
    return {name: c for name, c in found.items() if c is not None}


def read_other_versions(run_dir: Path) -> dict[str, dict[str, int]]:
    """{process name: {protocol version: datagrams of it dropped}} of the children that got any."""
    found = {f.name.removesuffix(".versions.json"): _read(f) for f in sorted(Path(run_dir).glob("*.versions.json"))}
    return {name: v for name, v in found.items() if v}


# A realtime mocap's deadline loop (testbed.runtime.clock.DeadlineClock.report): metrics.json's
# mocap_schedule.
_SCHEDULE = "mocap.schedule.json"


def write_schedule(run_dir: Path, report: dict) -> None:
    (Path(run_dir) / _SCHEDULE).write_text(json.dumps(report))


def read_schedule(run_dir: Path) -> dict | None:
    """The mocap's schedule, or None (lockstep, or the mocap killed first)."""
    return _read(Path(run_dir) / _SCHEDULE)
