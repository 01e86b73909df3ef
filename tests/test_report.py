"""docs/reproduction.md is what `acrobike report` writes from the runs: a sample of its rows, run again."""

import pytest

from orchestrator.config.scenario import load_scenario
from orchestrator.studies import report

TEXT = report.REPORT.read_text(encoding="utf-8")


@pytest.mark.parametrize("claim", report.CLAIMS, ids=lambda c: c.key)
def test_claim_rows_equal_the_report(claim):
    assert claim.row() in TEXT, f"{claim.key}: the report's row differs from a run now; run `make report`"


def test_scenario_and_halving_rows_equal_the_report():
    name = "fig4_04"
    scenario = load_scenario(name)
    rows = report.run_rows(scenario)
    twin_rows = report.run_rows(load_scenario(report.twin_of(name)))
    half_rows = report.run_rows(report.changed(scenario, period_factor=0.5))
    lines = report.scenario_lines(name, rows, twin_rows) + report.halving_lines(name, rows, half_rows)
    assert len(lines) >= 4
    for line in lines:
        assert line in TEXT, f"{line!r} is not in the report; run `make report`"


def test_the_report_has_every_figure_and_a_plot_for_each():
    for name in report.figure_names():
        assert f"[{name}](figures/{name}.png)" in TEXT
        assert (report.FIGURES / f"{name}.png").is_file(), name
    assert "{{" not in TEXT, "a template marker was left unfilled"


def test_a_claim_that_is_not_met_says_no():
    """Anti-test: a thesis value the run does not give is reported as a mismatch."""
    wrong = report.Claim("x", "model", "c", "w", "t", lambda: ("1", False), "test")
    assert wrong.row().endswith("| **no** | `test` |")
