"""The plant compiled by numba (plant.compiler; BicyclePlant(compiled=True), the plant FMU's ``compiled``):
the same numbers to the bit as the plant in Python, on every path, and a plain Python without numba still
runs it."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from orchestrator import load_scenario, simulate
from plant import BicyclePlant, compiler

from conftest import run_children

HOSTS = Path(__file__).parent / "hosts"


def _swing(plant: BicyclePlant) -> list[tuple]:
    """3 s of a torque that drives the pendulum into its stops and the bicycle onto one, 1 ms steps."""
    plant.reset(0.2, 0.5)
    out = []
    for k in range(3000):
        x = plant.step(1e-3, 14.0 * math.sin(2.0 * math.pi * 1.3 * k * 1e-3), 0.0)
        out.append((*x, plant.at_limit_b, plant.at_limit_p))
    return out


def test_the_compiled_plant_steps_to_the_bits_of_the_python_one_through_its_limits():
    assert compiler.available(), "the test environment has numba"
    for limit_model in ("thesis", "contact"):
        python = BicyclePlant(limit_model=limit_model)
        built = BicyclePlant(limit_model=limit_model, compiled=True)
        assert (python.compiled, built.compiled) == (False, True)
        rows = _swing(python)
        assert rows == _swing(built), limit_model
        assert {r[5] for r in rows} & {-1, 1} and {r[4] for r in rows} & {-1, 1}, \
            f"{limit_model}: the swing must reach a pendulum stop and a bicycle stop"


def test_plant_compiled_gives_the_same_run_through_the_fmus_and_in_process():
    """swingup from both stops, 2 s: the learned throw swings the pendulum off its stop, the bicycle leaves its
    stop and hits one again."""
    runs = {}
    for compiled in ("false", "true"):
        scenario = load_scenario("swingup").with_set(["plant.theta_b0_deg=30", "plant.theta_p0_deg=-110",
                                                      f"plant.compiled={compiled}"])
        scenario.stop_time = 2.0
        assert scenario.to_setup().compiled_plant == (compiled == "true")
        runs[compiled, "fmus"] = simulate(scenario)
        runs[compiled, "direct"] = simulate(scenario, direct=True)
    reference = runs["false", "fmus"]
    assert np.count_nonzero(np.diff(reference["at_limit_b"])) >= 2 and np.ptp(reference["theta_p_deg"]) > 100.0
    for key, rows in runs.items():
        for name in reference.dtype.names:
            assert np.array_equal(rows[name], reference[name]), (key, name)


def test_in_a_python_without_numba_the_fmu_logs_why_and_steps_as_python(fmu_dir):
    (r,) = run_children([[sys.executable, str(HOSTS / "without_numba.py"), str(fmu_dir)]], timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "done", (r.returncode, r.stdout[-500:], r.stderr[-500:])
