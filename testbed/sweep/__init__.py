"""Many runs of a scenario: `testbed sweep` over seeds and parameters (spec, plan, backends,
tables, figure; `command` ties them together)."""
