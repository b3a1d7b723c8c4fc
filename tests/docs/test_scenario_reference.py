"""The docs' scenario reference is what `testbed schema` prints (generated, never edited)."""

from pathlib import Path

from testbed.scenario.reference import reference_markdown

PAGE = Path(__file__).resolve().parents[2] / "docs" / "scenarios.md"


def test_the_docs_reference_is_the_generated_one():
    text = PAGE.read_text()
    ref = text[text.index("| key | type | default | meaning |", text.index("# Scenario reference")):]
    assert ref.strip() == reference_markdown().strip(), "regenerate it: testbed schema, pasted under # Scenario reference in docs/scenarios.md"


def test_every_coverage_parameter_has_a_description():
    from testbed.scenario.controller_params import CoverageParams
    assert all(f.description for f in CoverageParams.model_fields.values())
