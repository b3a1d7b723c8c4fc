"""Exit codes of the `testbed` command (documented in docs/getting-started.md; tests hold each)."""

OK = 0
CRASH = 1          # an unexpected error: a bug, reported with its traceback
BAD_INPUT = 2      # a scenario, command line or output folder that cannot be used; nothing was written
RUN_FAILED = 3     # the run could not start, lost a vital process, or a robot's plug-in (controller, estimator) failed
WARNINGS = 4       # --strict, and the run finished with warnings (listed on stderr and in metrics.json)
EXPECTATIONS_FAILED = 5  # the run finished and an expectation of the scenario failed (`testbed test`: one of the runs)
INTERRUPTED = 130  # Ctrl-C or SIGTERM; the outputs were still written


def of_run(result: dict, strict: bool = False) -> int:
    """The exit code of a finished (or interrupted) run, from its metrics: the worst first."""
    if result["interrupted"]:
        return INTERRUPTED
    if result.get("error") or any((r.get("agent") or {}).get("fault") for r in result.get("robots", {}).values()):
        return RUN_FAILED
    if result.get("expectations", {}).get("failed"):
        return EXPECTATIONS_FAILED
    return WARNINGS if strict and result["warnings"] else OK


def of_batch(codes: list[int | None], interrupted: bool, expectations_fail: bool = True) -> int:
    """The exit code of many runs (`testbed test`, `testbed sweep`) from each run's code (None:
    never ran). `testbed sweep` passes expectations_fail=False: a sweep measures, and a point
    that breaks a scenario's claims is a result, shown in its table."""
    if interrupted:
        return INTERRUPTED
    if any(c not in (OK, WARNINGS, EXPECTATIONS_FAILED) for c in codes):
        return RUN_FAILED
    if expectations_fail and EXPECTATIONS_FAILED in codes:
        return EXPECTATIONS_FAILED
    return OK
