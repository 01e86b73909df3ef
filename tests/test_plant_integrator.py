"""Fixed-step integration with located limit crossings (plant.simulator)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from plant import Acrobot, BicyclePlant, PlantParams, kernels
from plant.limits import LIMIT_MODELS

#: fixed step (0.1 ms) vs solve_ivp (rtol = atol = 1e-12, events located): crossings are located
#: inside the sub-step (errors ~1e-11 rad); a release is decided at sub-step starts, up to 0.1 ms
#: late, which costs up to 4e-6 rad on the thesis model's release from the pendulum limit.
TOL_ANGLE = 1e-5  # rad
TOL_RATE = 5e-5  # rad/s
LIM = (PlantParams().theta_b_lim, PlantParams().theta_p_lim)


def run(plant, h, T, tau=0.0, every=0.01):
    n, k_rec = round(T / h), round(every / h)
    out = []
    for k in range(n):
        plant.step(h, tau)
        if (k + 1) % k_rec == 0:
            out.append(plant.x)
    return np.array(out)


@pytest.mark.parametrize("x0", [(0.1, 0.2, 0.0, 0.0), pytest.param((0.05, 0.0, 0.0, 0.0), marks=pytest.mark.slow),
                                pytest.param((math.pi - 0.3, 0.2, 0.0, 0.0), marks=pytest.mark.slow)])
def test_halving_the_step_changes_5s_trajectory_below_1e_6_rad(x0):
    """Pure Python, 150 000 steps a start: the first start in `make test`, all three in `make test-slow`."""
    plant_a = BicyclePlant(limit_model="none", max_substep=1e-4)
    plant_b = BicyclePlant(limit_model="none", max_substep=5e-5)
    plant_a.reset(*x0)
    plant_b.reset(*x0)
    a, b = run(plant_a, 1e-4, 5.0), run(plant_b, 5e-5, 5.0)
    assert np.abs(a[:, :2] - b[:, :2]).max() < 1e-6


def test_energy_drift_without_torque_below_1e_8():
    plant = BicyclePlant(limit_model="none")
    plant.reset(0.1, 0.2)
    e0 = plant.energy
    worst = 0.0
    for _ in range(50):
        run(plant, 1e-4, 0.1, every=0.1)
        worst = max(worst, abs(plant.energy - e0) / abs(e0))
    assert worst < 1e-8


def reference(limit_model, x0, tau, T):
    """Piecewise solve_ivp (rtol 1e-12) with terminal events at the limits and at releases."""
    model = Acrobot()
    lm = LIMIT_MODELS[limit_model]
    at = [0, 0]
    x = list(x0)
    for j in (0, 1):
        if abs(x[j]) >= LIM[j] * (1 - 1e-12):
            x[j], at[j] = math.copysign(LIM[j], x[j]), int(math.copysign(1, x[j]))
    t, ts, xs = 0.0, [], []
    for _ in range(100):
        if t >= T - 1e-12:
            break
        # release of resting links whose free acceleration points away
        free = model.accelerations(x, tau)
        constrained = kernels.limit_accelerations(model.constants, lm, x, tau, 0.0, 0, at[1]) if at[0] else None
        if at[0] and (free if limit_model == "thesis" else constrained)[0] * at[0] < 0:
            at[0] = 0
        constrained = kernels.limit_accelerations(model.constants, lm, x, tau, 0.0, at[0], 0) if at[1] else None
        if at[1] and (free if limit_model == "thesis" else constrained)[1] * at[1] < 0:
            at[1] = 0

        def f(_, y, at=tuple(at)):
            ab, ap = kernels.limit_accelerations(model.constants, lm, y, tau, 0.0, *at)
            return [0.0 if at[0] else y[2], 0.0 if at[1] else y[3], ab, ap]

        events = []
        for j in (0, 1):
            for side in (1, -1):
                if not at[j]:
                    def ev(_, y, j=j, side=side):
                        return y[j] - side * LIM[j]
                else:
                    def ev(_, y, j=j, side=side, at=tuple(at)):
                        free_acc = model.accelerations(y, tau)
                        if limit_model == "contact":
                            other = (0, at[1]) if j == 0 else (at[0], 0)
                            free_acc = kernels.limit_accelerations(model.constants, lm, y, tau, 0.0, *other)
                        return free_acc[j] * at[j] + 1e-300 * side
                ev.terminal = True
                ev.direction = side if not at[j] else -1
                events.append((ev, j, side))
        sol = solve_ivp(f, (t, T), x, rtol=1e-12, atol=1e-12, events=[e for e, _, _ in events], dense_output=True)
        ts.append(sol.t[-1])
        xs.append(sol.sol)
        if sol.status != 1:
            break
        hits = [(sol.t_events[i][0], j, side) for i, (_, j, side) in enumerate(events) if len(sol.t_events[i])]
        t, j, side = min(hits)
        x = list(sol.sol(t))
        if at[j]:
            at[j] = 0  # release event: the free acceleration turned away from the stop
        else:
            x[j] = side * LIM[j]
            hb, hp = (side, 0) if j == 0 else (0, side)
            x[2], x[3] = kernels.impact(model.constants, lm, x, hb, hp, at[0], at[1])
            at[j] = side
            if at[1 - j] and x[3 - j] != 0.0:
                at[1 - j] = 0
        t += 1e-13
    ends, pieces = np.array(ts), xs

    def x_at(times):
        """The reference state at the given times, from each segment's dense output."""
        k = np.minimum(np.searchsorted(ends, times), len(pieces) - 1)
        return np.array([pieces[i](s) for i, s in zip(k, times, strict=True)])

    return x_at


@pytest.mark.parametrize("limit_model", ["thesis", "contact"])
@pytest.mark.parametrize("x0, tau", [((0.01, 0.0, 0.0, 0.0), 0.0), ((LIM[0], LIM[1], 0.0, 0.0), -20.0),
                                     ((0.2, -0.5, 0.0, 2.0), 3.0)])
def test_fixed_step_agrees_with_solve_ivp_with_events(limit_model, x0, tau):
    """Tolerance over 2 s, impacts and releases included, every millisecond: TOL_ANGLE, TOL_RATE."""
    T = 2.0
    x_ref = reference(limit_model, x0, tau, T)
    plant = BicyclePlant(limit_model=limit_model)
    plant.reset(*x0)
    x_fix = run(plant, 1e-4, T, tau=tau, every=1e-3)
    ref = x_ref(np.arange(1, len(x_fix) + 1) * 1e-3)
    assert np.abs(x_fix[:, :2] - ref[:, :2]).max() < TOL_ANGLE, limit_model
    assert np.abs(x_fix[:, 2:] - ref[:, 2:]).max() < TOL_RATE, limit_model


@pytest.mark.parametrize("limit_model", ["thesis", "contact"])
def test_no_angle_ever_passes_its_limit_even_with_long_substeps(limit_model):
    plant = BicyclePlant(limit_model=limit_model, max_substep=0.02)
    plant.reset(0.01, 0.0, 0.0, 0.0)
    for k in range(400):
        x = plant.step(0.02, 30.0 * math.sin(7.0 * k * 0.02))
        assert abs(x[0]) <= LIM[0] and abs(x[1]) <= LIM[1]


def test_crossing_inside_a_long_step_is_located():
    """One 50 ms step that crosses the pendulum limit gives the same state as 500 steps of 0.1 ms."""
    x0 = (0.0, 1.8, 0.0, 3.0)
    coarse = BicyclePlant(max_substep=0.05)
    fine = BicyclePlant(max_substep=1e-4)
    coarse.reset(*x0)
    fine.reset(*x0)
    coarse.step(0.05, 0.0)
    for _ in range(500):
        fine.step(1e-4, 0.0)
    assert coarse.at_limit_p == fine.at_limit_p == 1
    np.testing.assert_allclose(coarse.x, fine.x, atol=2e-4)


def test_grazing_excursion_is_not_missed():
    """A sub-step whose end lies inside but whose path pokes past the limit still registers the hit."""
    lim, x0, tau = LIM[1], (0.0, LIM[1] - 0.002, 0.0, 0.35), -14.8
    free = BicyclePlant(limit_model="none")
    free.reset(*x0)
    peak = max(free.step(1e-4, tau)[1] for _ in range(200))
    assert peak > lim > free.x[1], "the unlimited path must poke past the limit and end inside"
    coarse, fine = BicyclePlant(max_substep=0.02), BicyclePlant(max_substep=1e-4)
    coarse.reset(*x0)
    fine.reset(*x0)
    coarse.step(0.02, tau)
    fine.step(0.02, tau)
    # the hit reset the pendulum's speed (thesis model) before it fell back: not the free path
    assert abs(coarse.x[3] - fine.x[3]) < 5e-3
    assert abs(coarse.x[3] - free.x[3]) > 0.05


def test_resting_on_a_stop_does_not_chatter():
    """Both links pressed onto their stops by gravity stay there exactly for 2 s."""
    for limit_model in ("thesis", "contact"):
        plant = BicyclePlant(limit_model=limit_model)
        plant.reset(LIM[0], LIM[1])
        for _ in range(20000):
            plant.step(1e-4, 0.0)
            assert (plant.at_limit_b, plant.at_limit_p) == (1, 1)
            assert plant.x == (LIM[0], LIM[1], 0.0, 0.0)


def test_thesis_and_contact_models_differ_while_the_bicycle_rests():
    """Same input, bicycle on its stop, pendulum free: θ̈p = (M⁻¹f)₂ (thesis) vs f₂/m22 (contact)."""
    model = Acrobot()
    x0, tau = (LIM[0], 0.3, 0.0, 0.0), 5.0
    m11, m12, m22 = model.mass_terms(0.3)
    n1, n2 = model.bias_forces(x0)
    a_thesis = model.accelerations(x0, tau)[1]
    a_contact = (tau - n2) / m22
    results = {}
    for limit_model in ("thesis", "contact"):
        plant = BicyclePlant(limit_model=limit_model)
        plant.reset(*x0)
        plant.step(1e-3, tau)
        results[limit_model] = plant.x
    assert results["thesis"][1] - 0.3 == pytest.approx(0.5 * a_thesis * 1e-6, rel=2e-3)
    assert results["contact"][1] - 0.3 == pytest.approx(0.5 * a_contact * 1e-6, rel=2e-3)
    assert abs(a_thesis - a_contact) > 0.3 * abs(a_contact)


def test_plastic_impact_never_raises_kinetic_energy():
    """q̇⁺ = (I − M⁻¹Jᵀ(JM⁻¹Jᵀ)⁻¹J)q̇⁻ at either stop, Sec. 'contact' of plant.limits."""
    model = Acrobot()
    rng = np.random.default_rng(7)
    for _ in range(200):
        x = list(rng.uniform([-0.5, -1.9, -5, -10], [0.5, 1.9, 5, 10]))
        hit = int(rng.integers(0, 2))
        side = 1 if x[2 + hit] > 0 else -1
        hit_b, hit_p = (side, 0) if hit == 0 else (0, side)
        wb, wp = kernels.impact(model.constants, kernels.CONTACT, x, hit_b, hit_p, 0, 0)
        after = [x[0], x[1], wb, wp]
        assert model.kinetic_energy(after) <= model.kinetic_energy(x) * (1 + 1e-12)
        m11, m12, m22 = model.mass_terms(x[1])
        if hit == 0:
            assert (wb, wp) == (0.0, pytest.approx(x[3] + m12 / m22 * x[2], rel=1e-12))
        else:
            assert (wb, wp) == (pytest.approx(x[2] + m12 / m11 * x[3], rel=1e-12), 0.0)


def test_thesis_model_blocks_torque_into_the_pendulum_limit():
    plant = BicyclePlant(limit_model="thesis")
    plant.reset(0.0, LIM[1])
    plant.step(1e-3, 50.0)
    assert plant.at_limit_p == 1 and plant.x[1] == LIM[1]
    plant.step(1e-3, -50.0)
    assert plant.at_limit_p == 0 and plant.x[1] < LIM[1]


def test_hysteresis_detector_sec_3_6():
    """On 0.01 rad before the limit, off only 0.02 rad under it."""
    plant = BicyclePlant(limit_model="none")
    lim = LIM[0]
    for theta, expected in ((lim - 0.009, 1), (lim - 0.015, 1), (lim - 0.021, 0), (lim - 0.015, 0),
                            (-lim + 0.005, -1), (-lim + 0.019, -1), (0.0, 0)):
        plant.set_state((theta, 0.0, 0.0, 0.0, 0, 0, *plant.limit_detect))
        plant._update_hysteresis()
        assert plant.limit_detect[0] == expected, theta


def test_state_save_restore_is_bit_exact():
    plant = BicyclePlant()
    plant.reset(0.3, 1.0, 0.2, -1.0)
    for _ in range(3000):
        plant.step(1e-4, 2.0)
    saved = plant.get_state()
    first = [plant.step(1e-4, 2.0) for _ in range(5000)]
    plant.set_state(saved)
    again = [plant.step(1e-4, 2.0) for _ in range(5000)]
    assert first == again


@pytest.mark.parametrize("args, message", [((0.0, 1.0), "h must be > 0"), ((1e-4, float("nan")), "tau"),
                                           ((-1e-4, 1.0), "h must be > 0"), ((1e-4, 0.0, float("inf")), "tau_d")])
def test_bad_step_input_raises(args, message):
    with pytest.raises(ValueError, match=message):
        BicyclePlant().step(*args)


def test_initial_state_beyond_limit_raises():
    with pytest.raises(ValueError, match="theta_p0"):
        BicyclePlant().reset(0.0, 2.0)
