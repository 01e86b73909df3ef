"""The robustness benchmark (orchestrator.studies.benchmark): its fixed, seeded cases, and a quick score."""

from __future__ import annotations

import math

import pytest

from orchestrator.studies import benchmark

from conftest import cli


@pytest.fixture(scope="module")
def cases():
    return {c.category: c for c in benchmark.cases()}


def test_the_cases_are_the_documented_counts_and_the_same_every_time(cases):
    assert list(cases) == list(benchmark.CATEGORIES)
    assert [len(c.points) for c in cases.values()] == [46, 100, 100, 100, 100, 100, 46, 46, 100, 100]
    again = {c.category: c.points for c in benchmark.cases()}
    assert again == {name: c.points for name, c in cases.items()}


def test_the_model_cases_perturb_the_plant_within_their_spread_and_keep_the_controller_nominal(cases):
    for name, spread in (("model ±10 %", 0.10), ("model ±20 %", 0.20)):
        case = cases[name]
        assert case.scenario.controller_model == "nominal"
        nominal = case.scenario.params["plant"]
        ratios = [float(a.split("=")[1]) / nominal[a.split("=")[0].split(".")[1]]
                  for point in case.points for a in point if a.split(".")[1].split("=")[0] in benchmark.MODEL_FIELDS]
        assert len(ratios) == 5 * benchmark.DRAWS
        assert max(abs(r - 1.0) for r in ratios) <= spread
        assert max(abs(r - 1.0) for r in ratios) > 0.9 * spread   # the draws fill the range


def test_the_bicycle_drive_case_is_table_2_2_s_drive(cases):
    setup = cases["bicycle drive"].scenario.with_set(list(cases["bicycle drive"].points[0])).to_setup()
    assert (setup.motor.R, setup.motor.V_batt, setup.motor.I_max) == pytest.approx((72.0, 24.0, 14.7), abs=1e-9)
    own = cases["swingup_motor drive"].scenario.to_setup().motor
    assert (own.R, own.V_batt) == pytest.approx((24.0, 48.0), abs=0)


def test_the_sensor_and_delay_cases_run_on_the_sensors_system(cases):
    assert cases["sensors"].scenario.system == cases["delay"].scenario.system == "ideal_sensors"
    delays = [int(a.split("=")[1]) for p in cases["delay"].points for a in p if a.startswith("sensors.delay=")]
    assert min(delays) >= 1 and max(delays) <= 20 and len(set(delays)) > 10


def test_up_is_near_upright_off_the_stops_and_not_an_error():
    up = {"error": 0, "late_theta_b_deg": 0.1, "late_theta_p_deg": 1.4}
    assert benchmark.is_up(up)
    assert not benchmark.is_up(up | {"late_theta_p_deg": 5.1})
    assert not benchmark.is_up(up | {"late_theta_b_deg": 1.01})
    assert not benchmark.is_up(up | {"error": 1})
    assert not benchmark.is_up(up | {"late_theta_b_deg": math.nan})


def test_a_quick_look_at_the_learned_throw(dask_client):
    """Two runs of each category: the throw swings up from the first two rest starts and not through the
    bicycle's own drive (the momentum bound of docs/optimal_swingup.md)."""
    result = benchmark.score("learned_throw", client=dask_client, progress=False, limit=2)
    scores = {name: c["up"] for name, c in result["categories"].items()}
    assert all(c["runs"] == 2 for c in result["categories"].values())
    assert scores["nominal"] == 2 and scores["swingup_motor drive"] == 2 and scores["bicycle drive"] == 0
    assert "nominal" in benchmark.table(result).splitlines()[1]


def test_a_part_of_the_benchmark_runs_only_its_categories_and_an_unknown_one_is_one_line(dask_client):
    """On the session's in-process cluster: run_points on worker processes has its own tests
    (tests/test_sweep_commands.py)."""
    result = benchmark.score("lqr", client=dask_client, progress=False, limit=1, categories=["torque response"])
    assert list(result["categories"]) == ["torque response"] and result["categories"]["torque response"]["runs"] == 1
    run = cli("benchmark", "lqr", "--category", "torque nois")
    assert run.returncode == 2
    assert "unknown category 'torque nois'; did you mean `torque noise`?" in run.stderr, run.stderr
    assert len(run.stderr.strip().splitlines()) == 1


def test_an_unknown_controller_is_one_line_and_exit_code_2():
    run = cli("benchmark", "lqrr")
    assert run.returncode == 2
    assert "unknown controller 'lqrr'" in run.stderr and "Traceback" not in run.stderr


@pytest.mark.slow
def test_the_learned_throw_s_row_of_the_leaderboard_reproduces():
    """docs/benchmark.md's row of learned_throw, run again: the same score in every category (seeded cases, the
    batch engine's deterministic runs)."""
    from pathlib import Path

    row = next(line for line in (Path(__file__).parent.parent / "docs" / "benchmark.md").read_text().splitlines()
               if line.startswith("| `learned_throw` |"))
    published = [int(cell.strip(" %*")) for cell in row.split("|")[2:-2]]
    result = benchmark.score("learned_throw", workers=2, progress=False)
    assert [round(100 * result["categories"][c]["score"]) for c in benchmark.CATEGORIES] == published
