"""Strategy optimal_tracking (controller.tracking): the shipped plan, its reference, and its flight."""

import math
import runpy

import numpy as np
import pytest

from controller import ControllerParams, Supervisor
from controller.tracking import reference, shipped_trajectory
from orchestrator import evaluate, load_scenario, simulate
from orchestrator.studies.optimal_check import deviation
from orchestrator.studies.optimal_study import TRAJECTORY_MODULE, ship
from plant import PlantParams

MODEL = PlantParams(J_rotor=7.5e-5, gear_ratio=24.0)


@pytest.fixture(scope="module")
def nominal():
    scenario = load_scenario("swingup_optimal")
    return scenario, simulate(scenario, direct=True)


def test_the_flight_follows_the_plan_and_balances(nominal):
    scenario, rows = nominal
    ev = evaluate(rows)
    assert ev["balanced"] == 1
    assert ev["peak_i_a"] <= 33.0 * 1.05  # the drive's limit, and what the current loop overshoots
    dev = deviation(rows, shipped_trajectory(), MODEL)
    assert dev["max_dtheta_b_deg"] < 0.1, dev
    assert dev["max_dtheta_p_deg"] < 1.0, dev
    # the hand-over to the balance LQR at the plan's end
    balance = rows["time"][rows["mode"] == 3]
    assert balance[0] == pytest.approx(math.floor(shipped_trajectory().t_end / 1e-3) * 1e-3 + 1e-3, abs=1.1e-3)


def test_the_other_stop_flies_the_mirrored_plan(nominal):
    scenario, rows = nominal
    mirrored = simulate(scenario.with_set(["plant.theta_b0_deg=-30", "plant.theta_p0_deg=-110"]), direct=True)
    assert evaluate(mirrored)["balanced"] == 1
    assert np.max(np.abs(mirrored["theta_b_deg"] + rows["theta_b_deg"])) < 1e-6
    assert np.max(np.abs(mirrored["tau"] + rows["tau"])) < 1e-6


def test_the_reference_passes_through_the_plan_s_nodes():
    plan = shipped_trajectory()
    x_ref, tau_ff, K = reference(plan, MODEL, 1e-3, 100.0, 1.0, 0.01)
    assert len(x_ref) == math.floor(plan.t_end / 1e-3) + 1
    nodes = np.asarray(plan.x)
    for j in range(0, len(plan.t), 7):
        k = round(plan.t[j] / 1e-3)
        if abs(k * 1e-3 - plan.t[j]) < 2e-4:  # a sample close to the node
            rates = np.abs(nodes[j, 2:]).max() + 1.0
            assert np.abs(x_ref[k, :2] - nodes[j, :2]).max() < 2e-4 * rates * 5, j
    assert np.all(np.isfinite(K))
    assert np.abs(tau_ff).max() <= plan.torque_constant * 33.0


def test_the_state_restores_the_tracker_mid_flight():
    params = ControllerParams(strategy="optimal_tracking")
    a = Supervisor(params, MODEL)
    x = (math.radians(30.0), math.radians(110.0), 0.0, 0.0)
    for n in range(300):
        a.do_step(n * 1e-3, 1e-3, x)
    saved = a.get_state()
    first = [a.do_step(n * 1e-3, 1e-3, x) for n in range(300, 1100)]
    a.set_state(saved)
    assert [a.do_step(n * 1e-3, 1e-3, x) for n in range(300, 1100)] == first
    assert a.mode == 3
    with pytest.raises(ValueError, match="optimal_tracking supervisor state has 8 numbers"):
        a.set_state(saved[:-1])


@pytest.mark.slow
def test_the_shipped_plan_is_the_optimiser_s(tmp_path):
    """controller/optimal_trajectory.py is what `python -m orchestrator.studies.optimal_study --ship` writes for its
    drive (six guesses of the swing-up solve: `make test-slow`; tests/test_optimal.py solves swing-ups in
    `make test`): the same optimum, to the duration's 1e-6 s. IPOPT's iterates follow the machine's rounding, so
    the nodes are compared to 1e-3 rad and 1e-2 A (1.1e-4 rad and 6.4e-4 A apart between two machines; the
    next-best throw lasts 7 ms longer and its nodes lie far further off)."""
    shipped = runpy.run_path(str(TRAJECTORY_MODULE))
    drive = shipped["DRIVE"]
    path = tmp_path / "plan.py"
    ship(drive["R"], drive["V_batt"], drive["I_max"], drive["margin"], path=path)
    again = runpy.run_path(str(path))
    assert again["REST"] == shipped["REST"]
    assert again["T_END"] == pytest.approx(shipped["T_END"], abs=1e-6)
    for name, tolerance in (("T", 1e-5), ("X", 1e-3), ("U", 1e-2)):
        assert np.allclose(again[name], shipped[name], rtol=0, atol=tolerance), name
