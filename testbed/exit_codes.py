"""Exit codes of the `testbed` command (documented in the README; tests hold each)."""

OK = 0
CRASH = 1          # an unexpected error: a bug, reported with its traceback
BAD_INPUT = 2      # a scenario, command line or output folder that cannot be used; nothing was written
RUN_FAILED = 3     # the run could not start, or lost a vital process
WARNINGS = 4       # --strict, and the run finished with warnings (listed on stderr and in metrics.json)
INTERRUPTED = 130  # Ctrl-C or SIGTERM; the outputs were still written
