"""The swing-up as an optimal-control problem (controller.optimal) and the momentum bound it is held against.

`make test-slow` adds the two-cycle and the minimum-energy solves (about 10 s each) and the swing-up's existence
at 24:1."""

import math

import numpy as np
import pytest

from controller.optimal import (
    DriveLimits,
    SwingupProblem,
    _phase_functions,
    momentum_bound,
    rocking_phases,
    solve,
)
from motor.params import MotorParams
from orchestrator.studies.optimal_study import drive_plant
from plant import Acrobot, BicyclePlant, PlantParams

THESIS = {"R": 72.0, "V_batt": 24.0, "I_max": 14.7}


def _problem(R, V_batt, I_max, **options):
    plant, drive = drive_plant(R, V_batt, I_max, options.pop("current_limit", True))
    return SwingupProblem(plant, drive, plant.theta_b_lim, plant.theta_p_lim, **options)


@pytest.mark.parametrize("limit_model", ["contact", "thesis"])
def test_the_problem_s_dynamics_are_the_plant_s(limit_model):
    """The CasADi flight and rest dynamics equal Acrobot's and the limit laws' to 1e-12, drive torque included."""
    problem = _problem(24.0, 48.0, 33.0, limit_model=limit_model)
    model = Acrobot(problem.plant)
    d = problem.drive
    flight, rest, pressing, torque, _ = _phase_functions(problem, model)
    rng = np.random.default_rng(3)
    for _ in range(20):
        x = rng.uniform([-0.5, -1.9, -3.0, -20.0], [0.5, 1.9, 3.0, 20.0])
        i_a = rng.uniform(-33.0, 33.0)
        tau = d.R * (d.phi_m * i_a - d.k * d.R * x[3])
        assert float(torque(x, i_a)) == pytest.approx(tau, abs=1e-12)
        ab, ap = model.accelerations(x, tau)
        assert np.allclose(np.array(flight(x, i_a)).ravel(), [x[2], x[3], ab, ap], rtol=0, atol=1e-9)
        on_stop = np.array([0.5235987755982988, x[1], 0.0, x[3]])
        m11, m12, m22 = model.mass_terms(x[1])
        n1, n2 = model.bias_forces(on_stop)
        ap_rest = (tau - n2) / m22 if limit_model == "contact" else model.accelerations(on_stop, tau)[1]
        assert float(rest(on_stop, i_a)[3]) == pytest.approx(ap_rest, rel=1e-12, abs=1e-9)
        if limit_model == "contact":  # the stop's reaction, as plant.kernels.release computes it
            assert float(pressing(on_stop, i_a)) == pytest.approx(m12 * ap_rest + n1, rel=1e-12, abs=1e-9)


def _momentum_drift(limit_model):
    """|L − (L0 + ∫ gravity torque dt)| after a flight whose pendulum hits its stop, L = m11·ωb + m12·ωp."""
    params = PlantParams()
    plant = BicyclePlant(params, limit_model, 1e-5)
    model = Acrobot(params)
    c = model.constants
    plant.reset(0.1, math.radians(100.0), -0.2, 6.0)

    def momentum(x):
        m11, m12, _ = model.mass_terms(x[1])
        return m11 * x[2] + m12 * x[3]

    def gravity(x):
        return c.gb * math.sin(x[0]) + c.gp * math.sin(x[0] + x[1])

    L, hit = momentum(plant.x), False
    for _ in range(400):
        before = plant.x
        plant.step(1e-4, 0.0, 0.0)
        L += 1e-4 * 0.5 * (gravity(before) + gravity(plant.x))
        hit = hit or plant.at_limit_p != 0
    assert hit, "the pendulum reached its stop"
    return abs(momentum(plant.x) - L)


def test_a_pendulum_stop_impact_keeps_the_momentum_about_the_ground_joint():
    """The premise of the bound: with the contact law, L = m11·ωb + m12·ωp is continuous at a pendulum-stop
    impact and in flight changes at the gravity torque gb·sinθb + gp·sin(θb+θp); the thesis law, whose
    frame keeps its rate at the impact, loses m12·ωp there."""
    assert _momentum_drift("contact") < 2e-4
    assert _momentum_drift("thesis") > 0.1


def test_the_momentum_bound_excludes_the_thesis_drive():
    plant, drive = drive_plant(**THESIS)
    bound = momentum_bound(plant, drive)
    assert drive.speed_limit == pytest.approx(6.773, abs=1e-3)
    assert bound.L_available == pytest.approx(6.268, abs=1e-3)
    assert bound.L_needed == pytest.approx(7.309, abs=1e-3)
    assert not bound.possible
    assert math.degrees(bound.theta_b_min) == pytest.approx(9.95, abs=0.02)
    assert math.degrees(bound.theta_star) == pytest.approx(3.573, abs=1e-3)
    # what a resting frame lets the pendulum reach with the voltage alone bounding the current
    assert bound.rest_speed_limit == pytest.approx(5.497, abs=1e-3)
    # a drive with three times the voltage is not excluded
    assert momentum_bound(*drive_plant(72.0, 72.0, 14.7)).possible


def test_the_thesis_drive_gets_the_bicycle_1_degree_off_its_stop():
    """The reach problem: the highest the bicycle gets from (30°, 110°) is 29.02°, above the bound's 9.95°."""
    problem = _problem(**THESIS, goal="reach")
    sol = solve(problem, guesses=1)
    s = sol.summary()
    assert sol.feasible, s["solver_status"]
    assert s["final_theta_b_deg"] == pytest.approx(29.02, abs=0.05)
    assert s["final_theta_b_deg"] > math.degrees(momentum_bound(problem.plant, problem.drive).theta_b_min)
    assert s["peak_i_a"] <= 14.7 + 1e-5 and s["peak_v_a"] <= 24.0 + 1e-5
    # the frame rests while the pendulum is thrown, its stop's reaction λ = m12·θ̈p + n1 pushing into it
    model = Acrobot(problem.plant)
    rest = sol.phase == 0
    assert rest.sum() > 10
    for x, tau in zip(sol.x[rest], sol.tau[rest], strict=True):
        assert x[0] == pytest.approx(problem.plant.theta_b_lim, abs=1e-6) and x[2] == pytest.approx(0, abs=1e-6)
        _, m12, m22 = model.mass_terms(x[1])
        n1, n2 = model.bias_forces(x)
        assert m12 * (tau - n2) / m22 + n1 <= 1e-6


def test_without_a_current_limit_the_thesis_drive_still_stays_near_its_stop():
    problem = _problem(**THESIS, goal="reach", current_limit=False)
    s = solve(problem, guesses=1).summary()
    assert s["feasible"]
    assert s["final_theta_b_deg"] == pytest.approx(27.18, abs=0.05)
    assert s["peak_i_a"] > 14.7 * 5  # the current the voltage allows at standstill


@pytest.mark.slow
def test_a_swing_up_exists_at_24_to_1_48_v_33_a_and_not_at_30_v():
    """Two swing-up solves, the infeasible one to the solver's end (`make test` solves the thesis drive's reach
    problems above and flies the shipped swing-up, tests/test_tracking.py)."""
    sol = solve(_problem(24.0, 48.0, 33.0), guesses=1)
    s = sol.summary()
    assert sol.feasible, s["solver_status"]
    assert s["duration"] == pytest.approx(0.874, abs=0.005)
    assert np.allclose(sol.x[-1], 0.0, atol=1e-8)
    assert s["peak_i_a"] <= 33.0 + 1e-5 and s["peak_v_a"] <= 48.0 + 1e-5
    low = solve(_problem(24.0, 30.0, 33.0), guesses=1)
    assert not low.feasible and low.status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@pytest.mark.slow
def test_rocking_cycles_do_not_get_the_thesis_drive_higher():
    """Each landing resets L to m12·ωp: two cycles reach what one does (the bound holds for any count)."""
    one = solve(_problem(**THESIS, goal="reach"), guesses=1).summary()["final_theta_b_deg"]
    two = solve(_problem(**THESIS, goal="reach", phases=rocking_phases(2)), guesses=1).summary()
    assert two["feasible"]
    assert two["final_theta_b_deg"] == pytest.approx(one, abs=0.05)


@pytest.mark.parametrize("changes, message", [
    ({"phases": ("flight",)}, "phases must start with a rest"),
    ({"phases": ("rest", "rest", "flight")}, "two rests in a row"),
    ({"phases": ("rest", "jump")}, "unknown phase 'jump'"),
    ({"phases": ("rest",)}, "the last phase must be a flight"),
    ({"goal": "top"}, "goal must be one of"),
    ({"theta_b0": 0.1}, "the start must rest on a stop"),
    ({"objective": "energy", "drive": None}, "the energy objective needs a drive"),
])
def test_a_bad_problem_is_refused_with_its_reason(changes, message):
    plant = PlantParams()
    base = dict(plant=plant, drive=DriveLimits.from_motor(MotorParams()), theta_b0=plant.theta_b_lim,
                theta_p0=plant.theta_p_lim)
    with pytest.raises(ValueError, match=message):
        SwingupProblem(**{**base, **changes})


@pytest.mark.slow
def test_the_minimum_energy_swing_up_costs_less_than_the_fastest():
    fast = solve(_problem(24.0, 48.0, 33.0), guesses=1)
    frugal = solve(_problem(24.0, 48.0, 33.0, objective="energy"), guesses=1)
    assert fast.feasible and frugal.feasible
    assert frugal.energy < 0.6 * fast.energy  # 122 J in 4.3 s against 238 J in 0.87 s
    assert frugal.duration > fast.duration
    assert frugal.energy == pytest.approx(frugal.objective, rel=1e-3)
