"""Every scenario through the FMUs and the master, against its reference trace (tests/reference)."""

import numpy as np
import pytest

from orchestrator.compare import outcome_problems, trace_deviations
from orchestrator.recording import read_csv
from orchestrator.references import REFERENCE_DIR
from orchestrator.run import simulate
from orchestrator.scenario import load_scenario, scenario_names


@pytest.mark.parametrize("name", scenario_names())
def test_co_simulation_matches_reference(name, fmu_dir):
    scenario = load_scenario(name)
    rows = simulate(scenario, fmu_dir=fmu_dir)
    reference = read_csv(REFERENCE_DIR / f"{name}.csv")
    assert {"tolerance_deg", "final_theta_b_deg", "lqr_engaged"} & set(scenario.regression), "nothing checked"
    problems = trace_deviations(rows, reference, scenario.regression.get("tolerance_deg"))
    problems += outcome_problems(rows, scenario.regression)
    assert not problems, f"{name}: " + "; ".join(problems)


def test_a_different_run_does_not_match_the_reference(fmu_dir):
    """Anti-test: kp = 710 instead of 700 leaves the 0.05° band of Fig. 4.24's reference."""
    scenario = load_scenario("fig4_24").with_set(["controller.kp=710"])
    rows = simulate(scenario, fmu_dir=fmu_dir)
    reference = read_csv(REFERENCE_DIR / "fig4_24.csv")
    assert trace_deviations(rows, reference, scenario.regression["tolerance_deg"])


@pytest.mark.parametrize("name", ["default", "fig4_24", "fig4_30"])
def test_direct_and_co_simulation_agree_to_1e_9(name, fmu_dir):
    """Same scenario, same rates: the FMUs run the same model code as the direct simulation."""
    scenario = load_scenario(name)
    scenario.stop_time = min(scenario.stop_time, 4.0)
    a = simulate(scenario, direct=True)
    b = simulate(scenario, fmu_dir=fmu_dir)
    assert len(a) == len(b)
    for column in a.dtype.names:
        np.testing.assert_allclose(b[column], a[column], rtol=0, atol=1e-9, err_msg=column)
