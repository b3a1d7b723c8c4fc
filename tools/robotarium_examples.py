"""The Robotarium's own example scripts, on its kinematic simulator and on the testbed.

Needs the Robotarium's package installed beside the testbed (it is the user's package, never a
dependency of the project):

    git clone https://github.com/robotarium/robotarium_python_simulator && pip install ./robotarium_python_simulator
    python tools/robotarium_examples.py --examples robotarium_python_simulator/rps/examples --out runs/robotarium_examples

(a pip install of the package leaves most example folders out: they are not Python packages,
so the examples are taken from the clone). For each example script it runs the script twice, each in a
process of its own: on ``rps``'s own (kinematic) Robotarium, and with `testbed robotarium`'s.
Both runs start from the same poses (the ones the kinematic run's drive-on phase ended at are
given to the testbed's run when the script leaves them to the simulator) and draw the same
random numbers after the constructor (numpy's global generator is reseeded there in both), so
that goals drawn by the script are the same. Figures are drawn off-screen, and both run as fast
as they can. Prints JSON and writes DIR/examples.json and DIR/examples.md (the docs' table):
whether each finishes, its iterations on each (for a script that loops until converged, the
time to converge), the final positions' distance between the two, and the checks each trips.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

KINEMATIC = textwrap.dedent('''
    import json, runpy, sys
    import numpy as np
    import rps.robotarium as R
    out, script = sys.argv[1], sys.argv[2]
    state = {"finished": False}
    init0, debug0 = R.Robotarium.__init__, R.Robotarium.debug
    def init(self, **kw):
        kw["sim_in_real_time"] = False
        init0(self, **kw)
        state["start"] = self.get_poses().tolist(); self.step()   # where the drive-on phase ended
        state["init_iterations"] = self._iteration
        np.random.seed(1)
    def debug(self):
        state.update(final=self._poses.tolist(), iterations=self._iteration - state["init_iterations"],
                     errors={k: int(v) for k, v in self._errors.items()}, finished=True)
        debug0(self)
    R.Robotarium.__init__, R.Robotarium.debug = init, debug
    sys.argv = [script]
    try:
        runpy.run_path(script, run_name="__main__")
    except BaseException as exc:
        state["error"] = f"{type(exc).__name__}: {exc}"
    json.dump(state, open(out, "w"))
''')

TESTBED = textwrap.dedent('''
    import json, sys
    from pathlib import Path
    import numpy as np
    from testbed.robotarium import api
    from testbed.robotarium.script import run_script
    out, script, start, limit = sys.argv[1], sys.argv[2], json.loads(sys.argv[3]), int(sys.argv[4])
    init0, step0 = api.Robotarium.__init__, api.Robotarium.step
    class NotConverged(Exception):
        pass
    def step(self):
        if self._session.counts.iterations >= limit:
            raise NotConverged(f"still running after {limit} iterations")
        step0(self)
    api.Robotarium.step = step
    def init(self, **kw):
        if np.asarray(kw.get("initial_conditions", np.array([]))).size == 0 and start is not None:
            kw["initial_conditions"] = np.array(start)
        init0(self, **kw)
        np.random.seed(1)
    api.Robotarium.__init__ = init
    code = run_script(Path(script), Path(out), 1, False, [], overwrite=True)
    sys.exit(code)
''')


def examples(root: Path, only: list[str]) -> list[Path]:
    # uni_ekf.py is a module the EKF example imports, not a script.
    found = sorted(p for p in root.rglob("*.py") if p.name not in ("__init__.py", "uni_ekf.py"))
    return [p for p in found if not only or any(o in str(p) for o in only)]


def run_one(script: Path, out: Path) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "MPLBACKEND": "Agg", "RERUN_ANALYTICS": "0"}
    k = subprocess.run([sys.executable, "-c", KINEMATIC, str(out / "kinematic.json"), str(script)], cwd=script.parent,
                       capture_output=True, text=True, timeout=1800, env=env)
    kin = json.loads((out / "kinematic.json").read_text()) if (out / "kinematic.json").exists() else {"error": k.stderr[-500:]}
    # A script that loops until its robots converge may not converge on the physics: it is
    # stopped at three times the kinematic run's iterations (and counted as not finishing).
    limit = 3 * int(kin.get("iterations") or 1000) + 300
    t = subprocess.run([sys.executable, "-c", TESTBED, str(out / "testbed"), str(script), json.dumps(kin.get("start")),
                        str(limit)],
                       cwd=script.parent, capture_output=True, text=True, timeout=1800, env=env)
    (out / "testbed.log").write_text(t.stdout + t.stderr)
    row = {"example": f"{script.parent.name}/{script.name}", "kinematic": kin, "testbed_exit": t.returncode}
    mpath = out / "testbed" / "metrics.json"
    if mpath.exists():
        m = json.loads(mpath.read_text())
        rob = m.get("robotarium", {})
        row["testbed"] = {"iterations": rob.get("iterations"), "passed": rob.get("passed"),
                          "tripped": [c["name"] for c in rob.get("checks", []) if c["status"] != "pass"],
                          "script_error": m.get("script_error"), "sim_time_s": m.get("sim_time_s"),
                          "wall_time_s": m.get("wall_time_s")}
        if kin.get("final") and m.get("final_poses"):
            import numpy as np
            ours = np.array([m["final_poses"][f"r{i}"][:2] for i in range(len(m["final_poses"]))]) - np.array([1.6, 1.0])
            theirs = np.array(kin["final"])[:2].T
            if ours.shape == theirs.shape:
                d = np.hypot(*(ours - theirs).T)
                row["final_distance_m"] = {"mean": round(float(d.mean()), 3), "max": round(float(d.max()), 3)}
    else:
        row["testbed_error"] = (t.stderr.strip().splitlines() or ["(no output)"])[-1]
    return row


def _brief(error: str) -> str:
    """An error as a table cell: what the testbed refused, or the exception and its start."""
    if error.startswith("NotImplementedError: "):
        return f"refuses `{error.split(': ')[1]}`"
    return error.split(" (")[0][:70]


def markdown(rows: list[dict]) -> str:
    lines = ["| example | finishes (kinematic / testbed) | iterations (kinematic / testbed) | final positions apart (mean / max) | "
             "kinematic checks tripped | testbed checks tripped |", "| --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        kin, tb = r["kinematic"], r.get("testbed", {})
        err = tb.get("script_error") or r.get("testbed_error") or ""
        ours = ("yes" if r["testbed_exit"] in (0, 5) else f"no: not converged in {tb.get('iterations')} iterations"
                if "NotConverged" in err else f"no: {_brief(err)}")
        fin = f"{'yes' if kin.get('finished') else 'no: ' + str(kin.get('error'))} / {ours}"
        it = f"{kin.get('iterations', '-')} / {tb.get('iterations', '-')}"
        # Final positions compare only runs that both ended as their script meant them to.
        fd = r.get("final_distance_m") if kin.get("finished") and r["testbed_exit"] in (0, 5) else None
        far = f"{fd['mean']:.3f} / {fd['max']:.3f} m" if fd else "-"
        kt = ", ".join(f"{k} {v}" for k, v in sorted((kin.get("errors") or {}).items())) or "none"
        tt = ", ".join(tb.get("tripped", [])) or ("none" if tb else _brief(r.get("testbed_error", "-")))
        lines.append(f"| `{r['example']}` | {fin} | {it} | {far} | {kt} | {tt} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--examples", type=Path, required=True, help="the rps/examples folder of a clone of the Robotarium's simulator")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--only", nargs="*", default=[], help="examples whose path contains one of these")
    args = ap.parse_args(argv)
    try:
        import rps
    except ImportError:
        print("the Robotarium's package is not installed: pip install git+https://github.com/robotarium/robotarium_python_simulator",
              file=sys.stderr)
        return 2
    del rps
    rows = []
    for script in examples(args.examples, args.only):
        rows.append(run_one(script, args.out / script.stem))
        print(json.dumps(rows[-1]), file=sys.stderr)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "examples.json").write_text(json.dumps(rows, indent=1))
    (args.out / "examples.md").write_text(markdown(rows))
    print(markdown(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
