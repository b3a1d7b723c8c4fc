"""The `testbed_run` pytest fixture (registered by the package's pytest11 entry point)::

    def test_exp4_converges(testbed_run):
        result = testbed_run("scenarios/thesis/exp4.yaml", duration_s=60)
        assert result.passed, result.report()

Each call runs into its own folder under the test's tmp_path; the arguments are those of
testbed.api.run.
"""

from __future__ import annotations

import pytest


@pytest.fixture
def testbed_run(tmp_path):
    """testbed.api.run into a fresh folder under tmp_path: ``testbed_run(scenario, duration_s=..., set=...)``."""
    from .api import run
    calls = [0]

    def _run(scenario, **kwargs):
        calls[0] += 1
        kwargs.setdefault("out", tmp_path / f"run{calls[0]}")
        return run(scenario, **kwargs)
    return _run
