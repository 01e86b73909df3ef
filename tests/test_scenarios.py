"""Every scenario against its reference trace (tests/reference), its outcome and its numbers.

Every scenario runs in full through the direct simulation (the batch engine where it compiles
the strategy: the scalar path's numbers to the last bit, tests/test_batch.py) and, but for the figures at the
thesis timing, for a window (at most 0.25 s and FMU_WINDOW_STEPS base steps) through the FMUs and the master,
which covers every strategy, the limit models in use and both systems; the FMUs run the same model code as
the direct simulation, held to 1e-9 below for 2 s (a figure at the thesis timing and the push among them).

`make test-slow` adds FMU_FULL (every strategy, the limit models in use and the push) and every other 1 kHz
scenario in full through the FMUs (the finer ones take minutes each through the FMUs), the windows of the
figures at the thesis timing (their 1 kHz twins' windows are in `make test`), the full direct runs below
100 µs of the figures other than those the thesis-timing work singles out, `swingup_motor`'s full direct
run (the scalar engine, 8 s) and the period-halving check.
"""

import numpy as np
import pytest

from orchestrator.config.scenario import load_scenario, scenario_names
from orchestrator.engines.batch import STRATEGIES_COMPILED, simulate_batch
from orchestrator.evaluation.compare import outcome_problems, trace_deviations
from orchestrator.run import simulate
from orchestrator.studies.references import read_reference
from orchestrator.studies.report import changed

#: Scenarios that run in full through the FMUs in `make test-slow`: the seven strategies, the three limit models,
#: the push (the motor system: `default` below, for 2 s, `swingup_optimal`, and in tests/test_libcosim_ssp.py);
#: `make test` runs their windows.
FMU_FULL = ("fig4_04_1khz", "fig4_07_1khz", "fig4_18b_1khz", "fig4_23_1khz", "fig4_24_1khz", "fig4_30_1khz",
            "swingup", "swingup_optimal")
#: Scenarios run for 2 s both ways and held to 1e-9.
AGREE_1E_9 = ("default", "fig4_24_1khz", "fig4_30")
#: `make test` runs each scenario through the FMUs for this many base steps at most, in whole output intervals,
#: at most 0.25 s.
FMU_WINDOW_STEPS = 2_000
FMU_WINDOW = 0.25  # [s]
#: Scenarios with a base step shorter than this run in full through the direct path only in `make test-slow`,
#: except the figures the thesis-timing work reproduces. [s]
SLOW_BELOW_BASE = 1e-4
FULL_IN_FAST_SUITE = ("fig4_07", "fig4_09", "fig4_27", "fig4_28", "fig4_36_tuned", "fig4_37_tuned")


def _check(name, rows, whole_run):
    scenario = load_scenario(name)
    reference = read_reference(name)[: len(rows)]
    problems = trace_deviations(rows, reference, scenario.regression.get("tolerance_deg"))
    if whole_run:
        problems += outcome_problems(rows, scenario.regression)
    return problems


def _co_simulation_problems(name, fmu_dir, whole_run):
    scenario = load_scenario(name)
    assert "outcome" in scenario.regression, "nothing checked"
    if not whole_run:
        out = scenario.rates.output
        steps = min(round(FMU_WINDOW / out), int(FMU_WINDOW_STEPS * scenario.rates.base / out))
        scenario.stop_time = min(scenario.stop_time, out * max(1, steps))
    return _check(name, simulate(scenario, fmu_dir=fmu_dir), whole_run)


def _at_thesis_timing(name):
    """A figure at the thesis timing (its 1 kHz twin's window runs through the FMUs in `make test`)."""
    return name.startswith("fig") and f"{name}_1khz" in scenario_names()


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow if _at_thesis_timing(n) else ())
                                  for n in scenario_names()])
def test_co_simulation_matches_reference(name, fmu_dir):
    problems = _co_simulation_problems(name, fmu_dir, whole_run=False)
    assert not problems, f"{name}: " + "; ".join(problems)


@pytest.mark.slow
@pytest.mark.parametrize("name", [n for n in scenario_names()
                                  if n in FMU_FULL or load_scenario(n).rates.base >= 1e-3])
def test_co_simulation_in_full_matches_reference_outcome_and_numbers(name, fmu_dir):
    problems = _co_simulation_problems(name, fmu_dir, whole_run=True)
    assert not problems, f"{name}: " + "; ".join(problems)


def test_the_fmus_run_in_full_cover_strategies_limits_systems_and_the_push():
    scenarios = [load_scenario(n) for n in FMU_FULL]
    assert {s.params["controller"]["strategy"] for s in scenarios} == set(range(1, 8))
    used = {load_scenario(n).params["plant"]["limit_model"] for n in scenario_names()}
    assert {s.params["plant"]["limit_model"] for s in scenarios} == used
    assert any(s.disturbance.duration > 0 for s in scenarios)
    assert {load_scenario(n).system for n in (*FMU_FULL, *AGREE_1E_9)} == {"ideal", "motor"}


#: Full direct runs on the scalar engine (no batch kernel for their strategy) too long for `make test`
#: (swingup_motor: 8 s); their FMU window stays in it.
SLOW_DIRECT = ("swingup_motor",)


def _marks(name):
    slow = (load_scenario(name).rates.base < SLOW_BELOW_BASE and name not in FULL_IN_FAST_SUITE) or name in SLOW_DIRECT
    return pytest.mark.slow if slow else ()


def _direct_rows(scenario):
    """The direct simulation's rows: through the batch engine, which repeats the scalar path to the
    last bit (tests/test_batch.py) some 20-80 times faster, for the strategies it compiles."""
    setup = scenario.to_setup()
    if setup.controller.strategy not in STRATEGIES_COMPILED:
        return simulate(scenario, direct=True)
    _, (rows,) = simulate_batch([setup], traces=True)
    return rows


@pytest.mark.parametrize("name", [pytest.param(n, marks=_marks(n)) for n in scenario_names()])
def test_direct_run_matches_reference_outcome_and_numbers(name):
    rows = _direct_rows(load_scenario(name))
    problems = _check(name, rows, whole_run=True)
    assert not problems, f"{name}: " + "; ".join(problems)


def test_every_figure_has_its_1khz_twin_and_the_twin_differs_only_in_timing():
    figures = [n for n in scenario_names() if n.startswith("fig") and not n.endswith(("_1khz", "_1ms", "_tuned"))]
    for name in figures:
        fast, slow = load_scenario(name), load_scenario(name + "_1khz")
        assert slow.rates.controller == 1e-3 and slow.params["controller"]["sample_period"] == 1e-3
        assert fast.rates.controller < 1e-3 and fast.params["controller"]["sample_period"] == fast.rates.controller
        assert fast.rates.plant == fast.rates.controller, f"{name}: plant at the controller's step"
        assert fast.params["plant"] == slow.params["plant"], name
        differing = {k for k in fast.params["controller"]
                     if fast.params["controller"][k] != slow.params["controller"][k]}
        assert differing <= {"sample_period", "pfl_inertia"}, f"{name}: {differing}"


def test_a_different_run_does_not_match_the_reference(fmu_dir):
    """Anti-test: kp = 710 instead of 700 leaves the 0.05° band of Fig. 4.24's reference within 0.5 s (θp by
    1.6° at 0.19 s)."""
    scenario = load_scenario("fig4_24_1khz").with_set(["controller.kp=710"])
    scenario.stop_time = 0.5
    rows = simulate(scenario, fmu_dir=fmu_dir)
    reference = read_reference("fig4_24_1khz")[: len(rows)]
    problems = trace_deviations(rows, reference, scenario.regression["tolerance_deg"])
    assert problems and all(" deviates by " in p for p in problems), problems


def test_a_wrong_outcome_or_number_is_reported():
    """Anti-test: Fig. 4.4 at 1 kHz against a wrong outcome and a number shifted by twice its tolerance."""
    scenario = load_scenario("fig4_04_1khz")
    rows = simulate(scenario, direct=True)
    assert not outcome_problems(rows, scenario.regression)
    wrong = dict(scenario.regression, outcome="at +30°")
    number, spec = next(iter(scenario.regression["numbers"].items()))
    wrong["numbers"] = {number: dict(spec, here=spec.get("here", spec.get("thesis")) + 2 * spec["tolerance"])}
    problems = outcome_problems(rows, wrong)
    assert len(problems) == 2 and "ends 'balanced'" in problems[0] and number in problems[1]


@pytest.mark.parametrize("name", AGREE_1E_9)
def test_direct_and_co_simulation_agree_to_1e_9(name, fmu_dir):
    """Same scenario, same rates: the FMUs run the same model code as the direct simulation."""
    scenario = load_scenario(name)
    scenario.stop_time = min(scenario.stop_time, 2.0)
    a = simulate(scenario, direct=True)
    b = simulate(scenario, fmu_dir=fmu_dir)
    assert len(a) == len(b)
    for column in a.dtype.names:
        np.testing.assert_allclose(b[column], a[column], rtol=0, atol=1e-9, err_msg=column)


@pytest.mark.slow
@pytest.mark.parametrize("name", [n for n in scenario_names() if n.startswith("fig") and not n.endswith("_1khz")])
def test_thesis_timing_is_converged_halving_the_period(name):
    """The thesis-timing period acts as continuous: at half of it the outcome is the same and every
    number moves by less than its tolerance (from its value at the thesis timing, which its regression test
    holds to the thesis's or the reference's)."""
    from orchestrator.evaluation.numbers import measure, outcome

    scenario = load_scenario(name)
    rows = simulate(scenario, direct=True)
    half = simulate(changed(scenario, period_factor=0.5), direct=True)
    assert outcome(half) == outcome(rows), name
    for number, spec in scenario.regression.get("numbers", {}).items():
        at = measure(rows, number, spec.get("after"), spec.get("before"))
        at_half = measure(half, number, spec.get("after"), spec.get("before"))
        assert abs(at_half - at) <= spec["tolerance"], f"{name} {number}: {at_half} at half the period, {at}"
