"""The output folder of a run: made before anything runs, refused when it cannot be used.

A run's files belong together (the recording, metrics.json and summary.png describe one run),
so a folder that already holds files is refused unless the user asks to overwrite it; and then
only a folder that looks like a run folder is cleared, never an arbitrary one (`--out .`).
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

RUN_MARKERS = ("scenario.resolved.yaml", "metrics.json", "recording.rrd")


class RunFolderError(ValueError):
    """The output folder cannot be used; the message says why and what to do."""


def prepare_run_folder(out: Path, overwrite: bool = False) -> Path:
    """Create `out` (or clear it, if `overwrite` and it holds an earlier run); return it."""
    try:
        if out.exists() and not out.is_dir():
            raise RunFolderError(f"--out {out}: exists and is not a folder")
        if out.is_dir() and any(out.iterdir()):
            if not overwrite:
                raise RunFolderError(f"--out {out}: the folder is not empty (an earlier run?); "
                                     "pass --overwrite to replace it, or choose another --out")
            if not any((out / m).exists() for m in RUN_MARKERS):
                raise RunFolderError(f"--out {out}: not empty and not a run folder (no {RUN_MARKERS[0]}); "
                                     "refusing to clear it")
            shutil.rmtree(out)
        out.mkdir(parents=True, exist_ok=True)
        if not os.access(out, os.W_OK | os.X_OK):
            raise RunFolderError(f"--out {out}: the folder is not writable")
    except RunFolderError:
        raise
    except ValueError as exc:  # e.g. an embedded NUL byte
        raise RunFolderError(f"--out {str(out)!r}: not a usable path ({exc})") from None
    except OSError as exc:
        raise RunFolderError(f"--out {out}: cannot create the folder ({exc.strerror})") from None
    return out
