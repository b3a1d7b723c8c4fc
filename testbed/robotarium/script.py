"""`testbed robotarium SCRIPT.py`: a script written for the Robotarium, unchanged, on the testbed.

The script's ``rps.robotarium`` is this package's (its ``Robotarium`` class); the rest of the
user's installed ``rps`` (utilities, barrier certificates, controllers) is theirs, untouched.
Without ``rps`` installed, only ``rps.robotarium`` exists, and a script that imports anything
else of it gets one line on how to install it.
"""

from __future__ import annotations

import importlib.abc
import importlib.util
import runpy
import sys
import traceback
import types
from pathlib import Path

import numpy as np

from .. import exit_codes
from ..scenario.loader import Override

INSTALL = "pip install git+https://github.com/robotarium/robotarium_python_simulator"


class RpsMissing(ModuleNotFoundError):
    """A script imported a part of the Robotarium's own package, which is not installed."""


class _NoRps(importlib.abc.MetaPathFinder):
    """Answers every ``rps.*`` import but ``rps.robotarium`` with the line that says what to do."""

    def find_spec(self, name, path=None, target=None):
        if name.startswith("rps.") and name != "rps.robotarium":
            raise RpsMissing(f"{name} is part of the Robotarium's own package (rps), which is not installed: {INSTALL} "
                             "(testbed robotarium provides rps.robotarium's Robotarium only)", name=name)
        return None


def install_shim() -> types.ModuleType:
    """Make ``rps.robotarium`` this package's API module; returns it."""
    from . import api
    shim = types.ModuleType("rps.robotarium", "The Robotarium API on the testbed (testbed.robotarium).")
    shim.Robotarium = api.Robotarium
    shim.__file__ = api.__file__
    try:
        have_rps = importlib.util.find_spec("rps") is not None
    except ValueError:  # a half-imported rps already in sys.modules
        have_rps = "rps" in sys.modules
    if have_rps:
        import rps
    else:
        rps = types.ModuleType("rps", "A stand-in: the Robotarium's own package is not installed.")
        rps.__path__ = []
        sys.modules["rps"] = rps
        if not any(isinstance(f, _NoRps) for f in sys.meta_path):
            sys.meta_path.insert(0, _NoRps())
    rps.robotarium = shim
    sys.modules["rps.robotarium"] = shim
    return shim


def run_script(script: Path, out: Path | None, seed: int | None, realtime: bool, overrides: list[Override],
               overwrite: bool = False) -> int:
    """Run ``script`` as ``python SCRIPT.py`` would, its Robotarium on the testbed; the exit code
    (0 passed, 5 a check failed, 1 the script raised, 2 bad input, 130 interrupted)."""
    from ..run_folder import RunFolderError, prepare_run_folder
    from . import api
    from .session import Options
    if not script.is_file():
        print(f"testbed robotarium: {script}: no such script", file=sys.stderr)
        return exit_codes.BAD_INPUT
    out = out or Path("runs") / "robotarium" / script.stem
    from ..scenario import ScenarioError
    from .session import build_scenario
    try:
        # The flags checked before the script runs: a bad --set is the command line's fault.
        build_scenario(1, np.zeros((3, 1)), Options(seed=seed or 0, overrides=overrides, name=script.stem))
    except ScenarioError as exc:
        print(exc, file=sys.stderr)
        return exit_codes.BAD_INPUT
    try:
        prepare_run_folder(out, overwrite=overwrite)
    except RunFolderError as exc:
        print(exc, file=sys.stderr)
        return exit_codes.BAD_INPUT
    # The folder is now empty or new: the session may use it as it is.
    api.OPTIONS = Options(out=out, seed=seed or 0, realtime=True if realtime else False, overrides=overrides,
                          name=script.stem, overwrite=True)
    install_shim()
    before = api.last_result()
    argv, path0 = sys.argv, sys.path[0]
    sys.argv, sys.path[0] = [str(script)], str(script.resolve().parent)
    error = None
    try:
        runpy.run_path(str(script), run_name="__main__")
    except RpsMissing as exc:
        print(f"testbed robotarium: {exc}", file=sys.stderr)
        error = f"{type(exc).__name__}: {exc}"
        code = exit_codes.BAD_INPUT
    except KeyboardInterrupt:
        api.finish_all(interrupted=True)
        return exit_codes.INTERRUPTED
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        if code:
            error = f"SystemExit: {exc.code}"
    except BaseException as exc:  # the user's script failed: its run is still written, marked so
        traceback.print_exc()
        frame = traceback.extract_tb(exc.__traceback__)[-1]
        error = f"{type(exc).__name__}: {exc} ({Path(frame.filename).name}:{frame.lineno})"
        code = exit_codes.CRASH
    else:
        code = exit_codes.OK
    finally:
        sys.argv, sys.path[0] = argv, path0
    api.finish_all(error=error)
    result = api.last_result()   # one Robotarium per script: the one this script ended, if any
    if result is None or result is before:
        if code == exit_codes.OK:
            print(f"testbed robotarium: {script} never built a Robotarium: nothing was run", file=sys.stderr)
            return exit_codes.BAD_INPUT
        return code
    if code == exit_codes.OK and not result["robotarium"]["passed"]:
        return exit_codes.EXPECTATIONS_FAILED
    return code
