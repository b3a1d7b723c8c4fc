"""Every process's datagram counters reach the run's metrics: a child writes its endpoint's
counters to RUN_DIR/<name>.counters.json when it ends (however its loop ends), and the
simulator, which writes metrics.json after its children have exited, reads them back."""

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


def read_counters(run_dir: Path) -> dict[str, dict]:
    """{process name: counters} of the children that wrote theirs."""
    out = {}
    for f in sorted(Path(run_dir).glob("*.counters.json")):
        try:
            out[f.name.removesuffix(".counters.json")] = json.loads(f.read_text())
        except (OSError, ValueError):
            continue  # a child killed while writing: its counters are lost, the run is not
    return out
