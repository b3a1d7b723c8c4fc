"""Make the recording of a run that was killed outright whole again (`testbed recover DIR`).

The recorder writes each batch to the file as it flushes it (`outputs.flush_every_s`), and a run
that ends, even by Ctrl-C, closes the file with its footer (the index of its chunks). A run killed
outright (SIGKILL, the out-of-memory killer, a lost machine) keeps every batch it flushed but has
no footer, and its last message is cut short when the kill fell inside a write. Rerun 0.41 then
refuses the file in `rerun rrd verify` and in its indexed readers, and its viewer refuses a file
whose last message is cut short (it opens one that merely lacks the footer). Rerun's own
`rrd merge` reads such a stream up to its last whole message and writes it out with a footer: the
copy replaces the file once it verifies and `rrd compare` finds the same data in both.

metrics.json cannot be recovered: it is written at the end of a run, from what the run kept in
memory. The run folder keeps scenario.resolved.yaml, so the run can be made again.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

try:
    import fcntl
except ImportError:  # Windows: no advisory locks; a live run's file is then not recognised
    fcntl = None

RECORDING = "recording.rrd"


class RecoveryError(ValueError):
    """The recording cannot be recovered (or is still being written); the file is left as it was."""


@dataclass(frozen=True)
class Recovery:
    recording: Path
    rewritten: bool                 # False: the file was complete already (it has its footer)
    sim_time_s: float | None        # the last sim time the recording holds; None: no timed data
    metrics_written: bool           # whether the run got as far as writing metrics.json

    def brief(self) -> dict:
        return {"recording": str(self.recording), "rewritten": self.rewritten, "sim_time_s": self.sim_time_s,
                "metrics": str(self.recording.parent / "metrics.json") if self.metrics_written else None}


def hold_while_writing(path: Path):
    """A shared lock on the recording for as long as the returned file stays open: the kernel
    drops it when the writing process dies, however it dies, so `recover_run` can tell a
    killed run's file from one that a live run is still appending to."""
    if fcntl is None:
        return None
    f = open(path, "rb")
    fcntl.flock(f, fcntl.LOCK_SH)
    return f


def _being_written(path: Path) -> bool:
    if fcntl is None:
        return False
    with open(path, "rb") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return True
        fcntl.flock(f, fcntl.LOCK_UN)
    return False


def rerun_cli() -> str:
    """The `rerun` executable that comes with the installed rerun-sdk. It is run directly:
    `python -m rerun_cli` does not pass its exit status on."""
    if os.environ.get("RERUN_CLI_PATH"):  # the SDK's own override
        return os.environ["RERUN_CLI_PATH"]
    import rerun_cli
    here = Path(rerun_cli.__file__).parent
    for candidate in (here / "rerun", here / "rerun.exe", here / "Rerun.app" / "Contents" / "MacOS" / "Rerun"):
        if candidate.is_file():
            return str(candidate)
    found = shutil.which("rerun")
    if found is None:
        raise RecoveryError("the Rerun command-line tool that comes with rerun-sdk was not found; reinstall rerun-sdk")
    return found


def _complete(path: Path) -> bool:
    """Whether the file has its footer and verifies (`rrd verify` alone also passes a file that
    holds nothing it recognises)."""
    from rerun.chunk import RrdReader
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the reader's warning about a file without a footer
        try:
            RrdReader(str(path)).store()  # reads the footer's index, refused without one
        except RuntimeError:
            return False
    return _rrd("verify", path).returncode == 0


def _rrd(*args) -> subprocess.CompletedProcess:
    return subprocess.run([rerun_cli(), "rrd", *map(str, args)], capture_output=True, text=True)


def _last_lines(text: str, n: int = 3) -> str:
    return " | ".join(line.strip() for line in text.strip().splitlines()[-n:])


def recover_run(target: str | Path) -> Recovery:
    """Rewrite the recording of the run folder `target` (or the .rrd file `target`) so that it
    has its footer, keeping every whole message; a complete file is left alone. Raises
    RecoveryError, leaving the file untouched, when the file is missing, still being written,
    or holds nothing that Rerun can read back."""
    from .readback import sim_time_range
    target = Path(target)
    path = target / RECORDING if target.is_dir() else target
    if not path.is_file():
        raise RecoveryError(f"{target}: no {RECORDING} here (a run folder of a run with outputs.recording: true?)")
    metrics = (path.parent / "metrics.json").is_file()
    if _being_written(path):
        raise RecoveryError(f"{path}: a run is still writing it; it closes the file itself when it ends")
    if _complete(path):
        return Recovery(path, False, _last_time(sim_time_range(path)), metrics)
    # Next to the original, so that the replace below stays on one filesystem and is atomic.
    tmp = path.with_name(f".{path.stem}.recovering{path.suffix}")
    try:
        merged = _rrd("merge", "-o", tmp, path)
        if merged.returncode != 0:
            raise RecoveryError(f"{path}: Rerun could not read it back: {_last_lines(merged.stderr)}")
        # merge also "succeeds" on a file it cannot read at all (it writes an empty one): the
        # comparison is what shows that the copy holds the original's data.
        same = _rrd("compare", path, tmp)
        if same.returncode != 0:
            why = _last_lines(same.stderr, 1).rsplit(": ", 1)[-1]
            raise RecoveryError(f"{path}: nothing of it could be recovered (Rerun: {why})")
        checked = _rrd("verify", tmp)
        if checked.returncode != 0:
            raise RecoveryError(f"{path}: the rewritten recording does not verify: {_last_lines(checked.stderr)}")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return Recovery(path, True, _last_time(sim_time_range(path)), metrics)


def _last_time(span: tuple[float, float] | None) -> float | None:
    return None if span is None else span[1]


def report(r: Recovery, out=sys.stderr) -> None:
    """What a person needs to know after a recovery, beyond the brief on stdout."""
    if r.rewritten:
        until = "no timed data" if r.sim_time_s is None else f"sim time up to {r.sim_time_s:g} s"
        print(f"{r.recording}: rewritten with its footer ({until}); every Rerun tool reads it now", file=out)
    else:
        print(f"{r.recording}: complete already, left as it was", file=out)
    if not r.metrics_written:
        scenario = r.recording.parent / "scenario.resolved.yaml"
        again = f"; `testbed run {scenario} --out NEW_FOLDER` makes the run again" if scenario.is_file() else ""
        print(f"{r.recording.parent / 'metrics.json'}: not written, the run was stopped before its end "
              f"(metrics are computed there, not from the recording){again}", file=out)
