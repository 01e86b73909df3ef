"""The learned throw (controller.throw): its model pieces, its identification, its learning and its state."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controller import ControllerParams, Supervisor
from controller import throw as th
from orchestrator.config.scenario import load_scenario
from orchestrator.engines.blocks import build
from orchestrator.engines.direct import run_blocks, simulate_direct
from plant import Acrobot, PlantParams, linearize_upright

#: A plant within ±10 % of Table 2.1 (m_p, r_p up, r_b down) on which the LQR designed on
#: Table 2.1 does not stabilise the upright (docs/swingup.md).
FRAGILE = {"m_b": 31.19, "m_p": 5.45, "r_b": 0.3715, "r_p": 0.2179, "l": 0.6929}


def _swingup(plant: dict | None = None, stop_time: float = 10.0, **controller):
    """The swingup scenario on another plant, the controller's model kept at Table 2.1."""
    nominal = PlantParams()
    sets = [f"controller.{k}={getattr(nominal, k)!r}" for k in ("m_b", "m_p", "r_b", "r_p", "l")]
    sets += [f"plant.{k}={v!r}" for k, v in (plant or {}).items()]
    sets += [f"controller.{k}={v!r}" for k, v in controller.items()]
    scenario = load_scenario("swingup").with_set(sets)
    scenario.stop_time = stop_time
    return scenario.to_setup()


def _balanced(rows, last=0.5):
    tail = rows[rows["time"] >= rows["time"][-1] - last]
    return bool(np.all(np.abs(tail["theta_b_deg"]) < 0.05) and np.all(np.abs(tail["theta_p_deg"]) < 0.05))


def test_regression_rows_hold_on_the_equations_of_motion():
    model = Acrobot(PlantParams().with_(**FRAGILE))
    pi = model.constants
    rng = np.random.default_rng(3)
    for _ in range(20):
        x = tuple(rng.uniform(-1.5, 1.5, 4))
        tau = float(rng.uniform(-50, 50))
        ab, ap = model.accelerations(x, tau)
        row_b, row_p = th.regression_rows(x, ab, ap)
        assert abs(np.dot(row_b, pi)) < 1e-9 * model.upright_energy
        assert np.dot(row_p, pi) == pytest.approx(tau, abs=1e-9 * model.upright_energy)


def test_one_flight_identifies_the_plant_the_model_does_not_know():
    setup = _swingup(FRAGILE, stop_time=0.45)      # the first flight ends at 0.33 s: it goes over
    blocks = build(setup)
    run_blocks(blocks, setup.disturbance)
    learned = blocks.controller.throw
    assert learned.attempts == 1 and learned.phase == th.PREPARE, "the first flight ended in a measurement"
    truth, prior = Acrobot(setup.plant).constants, Acrobot(PlantParams()).constants

    def at_upright(pi):  # what the balance design reads: m11(0), m12(0), m22, g_b, g_p
        return (pi[0] + 2 * pi[3], pi[1] + pi[3], pi[2], pi[4], pi[5])

    for est, true, nom in zip(at_upright(learned.pi), at_upright(truth), at_upright(prior), strict=True):
        assert abs(est - true) < 0.1 * abs(true - nom), (est, true, nom)   # 90 % of the model's error gone
    A, B = linearize_upright(Acrobot(setup.plant))
    assert np.linalg.eigvals(A - B @ np.array(learned.K)[None, :]).real.max() < -1.0


def test_the_nominal_lqr_fails_on_the_fragile_plant_and_the_identified_one_holds():
    model = Acrobot(PlantParams().with_(**FRAGILE))
    A, B = linearize_upright(model)
    sup = Supervisor(ControllerParams(strategy="learned_throw", lqr_discrete=True), PlantParams())
    nominal_K = np.array(sup.throw.K)
    assert np.linalg.eigvals(A - B @ nominal_K[None, :]).real.max() > 0.1
    c = sup.params
    ok, *identified_K = th.redesign(model.constants, c.lqr_q, c.lqr_r, c.sample_period)
    assert ok == 1.0
    identified_K = np.array(identified_K)
    assert np.linalg.eigvals(A - B @ identified_K[None, :]).real.max() < -1.0


def test_a_plant_the_first_throw_misses_balances_after_learning():
    setup = _swingup(FRAGILE)
    rows = simulate_direct(setup)
    assert _balanced(rows)
    # the run took more than one throw: the bicycle landed on a stop in between
    on_stop = np.abs(np.abs(rows["theta_b_deg"]) - 30.0) < 1e-6
    assert np.count_nonzero(np.diff(on_stop.astype(int)) == 1) >= 2


def test_without_learning_the_same_plant_does_not_balance():
    # a slope so steep that every correction is nil: the throw repeats the first rate
    rows = simulate_direct(_swingup(FRAGILE, throw_slope=1.0))
    assert not _balanced(rows)


def test_state_restores_bit_for_bit_mid_flight():
    # saved in the first flight; the continuation measures it, identifies, redesigns K and throws again
    setup = _swingup(FRAGILE, stop_time=1.5)
    rows = simulate_direct(setup)
    states = [(r["time"], (math.radians(r["theta_b_deg"]), math.radians(r["theta_p_deg"]), r["omega_b"],
                           r["omega_p"])) for r in rows]
    a = Supervisor(setup.controller, setup.controller_model)
    for t, x in states[:300]:
        a.sample(t, x)
    saved, K_before = a.get_state(), a.throw.K
    first = [a.sample(t, x) for t, x in states[300:]]
    assert a.throw.attempts == 2 and a.throw.K != K_before
    b = Supervisor(setup.controller, setup.controller_model)
    b.set_state(saved)
    assert [b.sample(t, x) for t, x in states[300:]] == first
    with pytest.raises(ValueError, match="numbers"):
        b.set_state(saved[:-1])
    with pytest.raises(ValueError, match="phase"):
        b.set_state(saved[:5] + (7.5,) + saved[6:])


def test_sweeps_of_the_learned_throw_run_on_both_engines_alike(dask_client):
    """The session's in-process cluster (worker processes: tests/test_sweep_commands.py)."""
    from orchestrator.studies import sweeps

    scenario = load_scenario("swingup").with_set(["plant.theta_b0_deg=0.3", "plant.theta_p0_deg=0"])
    scenario.stop_time = 2.5
    point = [("plant.theta_p0_deg=0.5",)]
    runs = {engine: sweeps.run_points(scenario, point, client=dask_client, progress=False, engine=engine)
            for engine in ("batch", "scalar")}
    assert runs["batch"][0]["balanced"] == 1 and runs["batch"][0]["error"] == 0
    assert math.isnan(runs["batch"][0]["peak_i_a"])   # no drive: no current
    assert np.array_equal(list(runs["batch"][0].values()), list(runs["scalar"][0].values()), equal_nan=True)
    assert list(runs["batch"][0]) == list(runs["scalar"][0])
