"""The `testbed` command line."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from . import exit_codes
from .scenario import ScenarioError, load_scenario
from .scenario.loader import Override, SweepFileError


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="testbed", description="Physics-simulated multi-robot testbed.")
    sub = ap.add_subparsers(dest="cmd", required=True)

    run = sub.add_parser("run", help="run a scenario headless")
    run.add_argument("scenario", type=Path)
    run.add_argument("--out", type=Path, default=None, help="output directory (default: runs/<scenario name>)")
    run.add_argument("--duration", type=float, default=None, metavar="S", help="override duration_s [s]")
    run.add_argument("--seed", type=int, default=None, metavar="N", help="override seed")
    run.add_argument("--set", dest="overrides", action="append", default=[], metavar="PATH=VALUE",
                     help="override any scenario value, e.g. --set physics.hz=500 --set robots.r0.pose=[1,1,0]")
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    run.add_argument("--overwrite", action="store_true", help="replace an earlier run in --out (otherwise a non-empty folder is refused)")
    run.add_argument("--strict", action="store_true", help=f"exit {exit_codes.WARNINGS} when the run finished with warnings (for CI)")
    run.add_argument("--viewer", nargs="?", const="spawn", default=None, metavar="URL",
                     help="also stream the recording live to a Rerun viewer: without URL, spawn a local one; "
                          "or a viewer or server's gRPC URL, e.g. rerun+http://127.0.0.1:9876/proxy")

    val = sub.add_parser("validate", help="check scenario files and report every problem")
    val.add_argument("files", type=Path, nargs="+")
    val.add_argument("--set", dest="overrides", action="append", default=[], metavar="PATH=VALUE")

    sch = sub.add_parser("schema", help="print the scenario reference (every key, unit and default) as Markdown")
    sch.add_argument("--plugin", metavar="NAME", help="instead, a controller plug-in's parameters (an installed name or module:Class)")
    sch.add_argument("--estimator", metavar="NAME", help="instead, an estimator plug-in's parameters")
    sch.add_argument("--python-path", metavar="DIR", action="append", default=[],
                     help="a folder to import plug-ins from (as a scenario's python_path; default: the current folder)")

    met = sub.add_parser("metrics", help="list the metrics and time series a run of a scenario produces (for expect:)")
    met.add_argument("scenario", type=Path)
    met.add_argument("--set", dest="overrides", action="append", default=[], metavar="PATH=VALUE")

    tst = sub.add_parser("test", help="run every scenario with expectations as a test (exit 5 when one fails)")
    tst.add_argument("paths", type=Path, nargs="*", default=[Path("scenarios")], help="scenario files or folders (default: scenarios)")
    tst.add_argument("--out", type=Path, default=Path("runs/test"), help="where the run folders go (default: runs/test)")
    tst.add_argument("-k", dest="keywords", action="append", default=[], metavar="TEXT",
                     help="only scenarios whose name contains TEXT (repeat for several)")
    tst.add_argument("--duration", type=float, default=None, metavar="S", help="override duration_s [s] of every scenario")
    tst.add_argument("--set", dest="overrides", action="append", default=[], metavar="PATH=VALUE",
                     help="override a value in every scenario")
    tst.add_argument("--workers", type=float, default=None, metavar="CORES",
                     help="cores the runs may use together (default: all of this machine's)")
    tst.add_argument("--junit", type=Path, default=None, metavar="FILE", help="write JUnit XML here")
    tst.add_argument("--keep-passing", action="store_true", help="keep the run folders of passing scenarios too")
    tst.add_argument("--inprocess", action="store_true",
                     help="run every scenario that can in-process (runtime.transport inprocess: bit-identical to the "
                          "UDP lockstep run, one core each); those that need processes of their own keep UDP")

    br = sub.add_parser("mocap-bridge", help="read a NatNet (OptiTrack Motive) stream and publish the thesis mocap packets")
    src = br.add_mutually_exclusive_group(required=True)
    src.add_argument("--config", type=Path, help="bridge configuration (YAML: server, robots by name or id, destinations)")
    src.add_argument("--scenario", type=Path, help="take the robots (names = robot ids) from a scenario")
    br.add_argument("--server", default=None, metavar="HOST:PORT", help="the NatNet server's command port (overrides the file's)")
    br.add_argument("--to", action="append", default=[], metavar="HOST:PORT", help="also send every robot's packet here")
    br.add_argument("--send-from", default=None, metavar="HOST:PORT",
                    help="send the packets from this address (the mocap's entry in the agents' endpoints.json)")
    br.add_argument("--duration", type=float, default=None, metavar="S", help="stop after S seconds of wall time")
    br.add_argument("--stats", type=Path, default=None, metavar="FILE", help="write the bridge's counters here (JSON) at the end")

    swp = sub.add_parser("sweep", help="many runs of a scenario over seeds and parameters, tabulated (see sweeps/)")
    swp.add_argument("sweep", type=Path, help="the sweep file")
    swp.add_argument("--out", type=Path, default=None, help="the sweep's folder (default: runs/sweeps/<sweep name>)")
    swp.add_argument("--workers", type=float, default=None, metavar="CORES",
                     help="cores the runs may use together (default: all of this machine's; ray: the private Ray's CPUs, "
                          "not read with --address)")
    swp.add_argument("--backend", choices=("local", "ray"), default="local",
                     help="local: child processes on this machine; ray: Ray tasks (pip install -e '.[ray]')")
    swp.add_argument("--address", default=None, metavar="HOST:PORT",
                     help="ray: the cluster to join (`ray start --head` prints it; `auto`: the one running on this machine); "
                          "default: a private Ray for this sweep, even when a cluster runs here")
    swp.add_argument("--shared", action="store_true",
                     help="ray: --out is on a filesystem every node sees; runs write there instead of sending their folders back")
    swp.add_argument("--resume", action="store_true",
                     help="continue the sweep in --out: runs already complete for the same resolved scenario are kept")
    swp.add_argument("--set", dest="overrides", action="append", default=[], metavar="PATH=VALUE",
                     help="override a value in every run, over the sweep file's own `set` and `recording` (e.g. --set duration_s=60)")
    swp.add_argument("--no-progress", action="store_true", help="no progress bar")

    rob = sub.add_parser("robotarium", help="run a Robotarium script, unchanged, on the testbed's physics, mocap and recording")
    rob.add_argument("script", type=Path, help="the script (its rps.robotarium is the testbed's)")
    rob.add_argument("--out", type=Path, default=None, help="output directory (default: runs/robotarium/<script name>)")
    rob.add_argument("--seed", type=int, default=None, metavar="N", help="seed of the testbed's noise and the initial poses it draws")
    rob.add_argument("--realtime", action="store_true",
                     help="step at the Robotarium's pace on the wall clock (default: as fast as the physics goes, "
                          "whatever the script's sim_in_real_time)")
    rob.add_argument("--set", dest="overrides", action="append", default=[], metavar="PATH=VALUE",
                     help="override a value of the run's scenario, e.g. --set mocap.latency_frames=3")
    rob.add_argument("--overwrite", action="store_true", help="replace an earlier run in --out")

    rcv = sub.add_parser("recover", help="rewrite the recording of a run that was killed outright so that every Rerun tool reads it")
    rcv.add_argument("run", type=Path, help="the run folder (or its recording.rrd)")

    args = ap.parse_args(argv)
    if args.cmd == "recover":
        from .recording.recover import RecoveryError, recover_run, report
        try:
            recovery = recover_run(args.run)
        except RecoveryError as exc:
            print(f"testbed recover: {exc}", file=sys.stderr)
            return exit_codes.BAD_INPUT
        print(json.dumps(recovery.brief(), indent=2))
        report(recovery)
        return exit_codes.OK
    if args.cmd == "mocap-bridge":
        return _mocap_bridge(args)
    if args.cmd == "robotarium":
        from .robotarium.script import run_script
        return run_script(args.script, args.out, args.seed, args.realtime, _set_flags(args.overrides), args.overwrite)
    if args.cmd == "sweep":
        from .sweep.command import run_sweep
        out = args.out or Path("runs") / "sweeps" / args.sweep.stem
        return run_sweep(args.sweep, out, args.workers, args.backend, args.address, args.resume, args.shared,
                         progress=not args.no_progress, overrides=args.overrides)
    if args.cmd == "schema":
        from .scenario.reference import plugin_markdown, reference_markdown
        if args.plugin or args.estimator:
            from .plugin import Controller, Estimator, PluginError
            try:
                print(plugin_markdown(args.plugin or args.estimator, Controller if args.plugin else Estimator,
                                      [str(Path(d).resolve()) for d in args.python_path or ["."]]))
            except PluginError as exc:
                print(f"testbed schema: {exc}", file=sys.stderr)
                return exit_codes.BAD_INPUT
            return exit_codes.OK
        print(reference_markdown())
        return 0
    if args.cmd == "metrics":
        try:
            scn = load_scenario(args.scenario, _set_flags(args.overrides))
        except ScenarioError as exc:
            print(exc, file=sys.stderr)
            return exit_codes.BAD_INPUT
        from .expectations.catalogue import metric_paths, series_names
        print("\n".join(sorted(metric_paths(scn)) + sorted(series_names(scn))))
        return exit_codes.OK
    if args.cmd == "test":
        from .scenario_tests import run_tests
        overrides = list(args.overrides) + ([f"duration_s={args.duration}"] if args.duration is not None else [])
        return run_tests(args.paths, args.out, args.keywords, overrides, args.workers, args.junit, args.keep_passing,
                         inprocess=args.inprocess)
    if args.cmd == "validate":
        bad = 0
        for f in args.files:
            try:
                scn = load_scenario(f, _set_flags(args.overrides))
            except SweepFileError:
                bad += _validate_sweep(f, args.overrides)
                continue
            except ScenarioError as exc:
                print(exc, file=sys.stderr)
                bad += 1
                continue
            from .runtime.run_signing import key_problem
            problem = key_problem(scn)
            if problem:
                print(f"{f}: {problem}", file=sys.stderr)
                bad += 1
                continue
            print(f"{f}: ok ({len(scn.robots)} robots, {len(scn.obstacles)} obstacles, {scn.duration_s:g} s)")
            from .scenario.checks import advisories
            for a in advisories(scn):
                print(f"{f}: warning: {a}", file=sys.stderr)
        return exit_codes.BAD_INPUT if bad else exit_codes.OK

    overrides = _set_flags(args.overrides)
    if args.duration is not None:
        overrides.append(Override(f"duration_s={args.duration}", f"--duration {args.duration:g}"))
    if args.seed is not None:
        overrides.append(Override(f"seed={args.seed}", f"--seed {args.seed}"))
    try:
        scn = load_scenario(args.scenario, overrides)
    except ScenarioError as exc:
        print(exc, file=sys.stderr)
        return exit_codes.BAD_INPUT
    from .runtime.run_signing import key_problem
    problem = key_problem(scn)
    if problem:
        print(f"{args.scenario}: {problem}", file=sys.stderr)
        return exit_codes.BAD_INPUT
    if args.viewer not in (None, "spawn") and not args.viewer.startswith(("rerun://", "rerun+http://", "rerun+https://")):
        print(f"--viewer: expected a Rerun gRPC URL such as rerun+http://127.0.0.1:9876/proxy, got {args.viewer!r}",
              file=sys.stderr)
        return exit_codes.BAD_INPUT
    if args.viewer and not scn.outputs.recording:
        print("--viewer: the scenario has outputs.recording: false, so there is nothing to view", file=sys.stderr)
        return exit_codes.BAD_INPUT
    from .run_folder import RunFolderError, prepare_run_folder
    out = args.out or Path("runs") / scn.name
    try:
        prepare_run_folder(out, overwrite=args.overwrite)
    except RunFolderError as exc:
        print(exc, file=sys.stderr)
        return exit_codes.BAD_INPUT
    from .run_warnings import format_warnings
    from .runner import run_scenario
    from .runtime.sim_node import RunError
    try:
        result = run_scenario(scn, out, progress=not args.no_progress, viewer=args.viewer)
    except RunError as exc:
        print(f"run failed: {exc}", file=sys.stderr)
        return exit_codes.RUN_FAILED
    brief = {k: result[k] for k in ("scenario", "interrupted", "sim_time_s", "wall_time_s", "real_time_factor")}
    brief["contact_events"] = len(result["contact_events"])
    brief["warnings"] = len(result["warnings"])
    if result.get("error"):
        brief["error"] = result["error"]
    if "expectations" in result:
        brief["expectations"] = {k: result["expectations"][k] for k in ("passed", "failed", "skipped")}
    # The headline figures of a coverage or tracking run; the rest is in metrics.json.
    if "coverage" in result:
        c = result["coverage"]
        brief["coverage"] = {"final_coverage_error": c["final_coverage_error"],
                             "time_to_satisfactory_s": c["time_to_satisfactory_s"], "time_inside_r_s": c["time_inside_r_s"]}
    if "tracking" in result and result["tracking"].get("estimates"):
        t = result["tracking"]
        brief["tracking"] = {k: t[k] for k in ("final_error_m", "rms_error_second_half_m", "mean_nees",
                                               "inside_3sigma_fraction")}
    brief["outputs"] = {name: str(out / name) for name in ("recording.rrd", "metrics.json", "scenario.resolved.yaml",
                                                           "summary.png") if (out / name).exists()}
    print(json.dumps(brief, indent=2))
    if result["warnings"]:
        print(format_warnings(result["warnings"]), file=sys.stderr)
    if "expectations" in result:
        from .expectations.evaluate import format_outcomes
        print(format_outcomes(result["expectations"]), file=sys.stderr)
    return exit_codes.of_run(result, args.strict)


def _set_flags(texts: list[str]) -> list[Override]:
    return [Override(t, f"--set {t!r}") for t in texts]


def _validate_sweep(f: Path, overrides: list[str]) -> int:
    """Check a sweep file as `testbed sweep` would before running it: 1 when it is not valid."""
    from .sweep.plan import check_sweep
    from .sweep.spec import SweepError
    try:
        spec, runs = check_sweep(f, overrides)
    except SweepError as exc:
        print(exc, file=sys.stderr)
        return 1
    n_seeds = len(spec.seed_list())
    n_points = len(runs) // n_seeds
    print(f"{f}: ok (a sweep: {len(runs)} run{'s' * (len(runs) != 1)}, {n_points} point{'s' * (n_points != 1)} "
          f"x {n_seeds} seed{'s' * (n_seeds != 1)})")
    return 0


def _mocap_bridge(args) -> int:
    from .natnet.bridge_config import BridgeConfigError, from_scenario, load_bridge_file
    from .natnet.bridge_loop import UnsupportedStream, run_bridge
    try:
        if args.config is not None:
            cfg = load_bridge_file(args.config)
        else:
            cfg = from_scenario(load_scenario(args.scenario))
        update = {"to": cfg.to + tuple(args.to)}
        if args.server:
            update["server"] = args.server
        if args.send_from:
            update["send_from"] = args.send_from
        cfg = type(cfg).model_validate({**cfg.model_dump(), **update})
    except (BridgeConfigError, ScenarioError, ValueError) as exc:
        print(exc, file=sys.stderr)
        return exit_codes.BAD_INPUT
    try:
        result = run_bridge(cfg, args.duration, args.stats)
    except OSError as exc:  # an address that cannot be bound, a group that cannot be joined
        print(f"mocap-bridge: {exc}", file=sys.stderr)
        return exit_codes.RUN_FAILED
    except UnsupportedStream as exc:
        print(exc, file=sys.stderr)
        return exit_codes.RUN_FAILED
    print(json.dumps(result, indent=2))
    return exit_codes.OK


if __name__ == "__main__":
    sys.exit(main())
