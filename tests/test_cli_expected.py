"""After a run, `acrobike run` says whether it ended as its scenario's [regression] expects."""

import re

import pytest

from orchestrator.cli import expected_line
from orchestrator.config.scenario import load_scenario
from orchestrator.run import simulate

from conftest import cli as acrobike


def _expected(result):
    return [line for line in result.stdout.splitlines() if line.startswith("expected ")]


def test_a_run_that_ends_as_expected_says_so(tmp_path):
    result = acrobike("run", "fig4_24_1khz", "--direct", "--quiet", "--out", tmp_path)
    assert result.returncode == 0, result.stderr
    assert _expected(result) == ["expected (thesis Fig. 4.24): at −30° — matches"]


def test_a_run_that_ends_otherwise_says_how(tmp_path):
    result = acrobike("run", "fig4_24_1khz", "--direct", "--quiet", "--out", tmp_path, "--stop-time", "0.3")
    assert result.returncode == 0, result.stderr
    assert _expected(result) == ["expected (thesis Fig. 4.24): at −30° — differs (the run ends 'moving', "
                                 "expected 'at −30°')"]


def test_a_number_off_its_tolerance_is_named():
    scenario = load_scenario("fig4_24_1khz")
    scenario.stop_time = 0.05
    rows = simulate(scenario, direct=True)
    # 50 ms in, the bicycle still rests on its +30° stop
    scenario.regression = {"outcome": "at +30°", "numbers": {"max_theta_b_deg": {"here": 40.0, "tolerance": 1.0}}}
    assert expected_line(scenario, rows) == ("expected (thesis Fig. 4.24): at +30° — differs (max_theta_b_deg = 30, "
                                             "expected 40.0 ± 1.0)")


def test_where_the_thesis_says_otherwise_both_are_named():
    scenario = load_scenario("fig4_07_1khz")
    scenario.stop_time = 0.05
    rows = simulate(scenario, direct=True)
    scenario.regression = {k: v for k, v in scenario.regression.items() if k != "numbers"}  # the outcome only
    line = expected_line(scenario, rows)
    assert line == ("expected (the reference run of fig4_07_1khz): moving — matches; the thesis (Fig. 4.7) "
                    "says balanced")


def test_no_outcome_no_line():
    scenario = load_scenario("fig4_24_1khz")
    scenario.regression = {}
    assert expected_line(scenario, None) is None


def test_a_number_whose_window_starts_after_the_end_is_not_measured():
    """`default`'s min_theta_b_deg is measured after the push at 3 s: a 0.01 s run says so; its peaks, which the
    push makes, differ."""
    scenario = load_scenario("default")
    scenario.stop_time = 0.01
    rows = simulate(scenario, direct=True)
    line = expected_line(scenario, rows)
    found = re.fullmatch(r"expected \(the reference run of default\): balanced — differs \(peak_abs_tau = (\S+), "
                         r"expected 20.5894 ± 0.2; peak_abs_i_a = (\S+), expected 4.9824 ± 0.05\); not measured, their "
                         r"window starts after the run's end: min_theta_b_deg", line)
    assert found, line
    assert [float(v) for v in found.groups()] == pytest.approx([9.498, 2.131], abs=2e-3)  # N m, A
