"""Plant model: matrix form vs the thesis's expanded equations, energy, PFL, parameters."""

import math

import numpy as np
import pytest

from plant import Acrobot, PlantParams

RNG = np.random.default_rng(20140609)


def random_states(n=20):
    for _ in range(n):
        x = RNG.uniform([-0.6, -2.0, -3.0, -8.0], [0.6, 2.0, 3.0, 8.0])
        yield tuple(x), RNG.uniform(-60, 60), RNG.uniform(-10, 10)


def test_matrix_form_matches_expanded_eq_3_20():
    """M⁻¹([τd, τ] − Cθ̇ − G) (Eq. 3.10) equals Eq. 3.20a/3.20b with Eq. 4.34's τd terms."""
    m = Acrobot()
    for x, tau, tau_d in random_states():
        ab, ap = m.accelerations(x, tau, tau_d)
        terms = m.torque_terms(x, tau, tau_d)
        J = m.j_tot(x[1])
        rhs_b = terms["T_bc"] + terms["T_bg"] + terms["T_btau"] + terms["T_bd"]
        rhs_p = terms["T_pc"] + terms["T_pg"] + terms["T_ptau"] + terms["T_pd"]
        assert J * ab == pytest.approx(rhs_b, rel=1e-11, abs=1e-9), f"Eq. 3.20a at {x}"
        assert J * ap == pytest.approx(rhs_p, rel=1e-11, abs=1e-9), f"Eq. 3.20b at {x}"


def test_matrix_form_uses_eq_3_9():
    """Mθ̈ + Cθ̇ + G = Fτ with the printed matrices of Eq. 3.9a-c."""
    m = Acrobot()
    p = m.params
    for x, tau, _ in random_states(5):
        tb, tp, wb, wp = x
        c = math.cos(tp)
        M = np.array([[p.m_b * p.r_b**2 + p.m_p * p.l**2 + p.m_p * p.r_p**2 + 2 * p.m_p * p.r_p * p.l * c,
                       p.m_p * p.r_p**2 + p.m_p * p.r_p * p.l * c],
                      [p.m_p * p.r_p**2 + p.m_p * p.r_p * p.l * c, p.m_p * p.r_p**2]])
        s = math.sin(tp)
        C = np.array([[-2 * p.m_p * p.r_p * p.l * wp * s, -p.m_p * p.r_p * p.l * wp * s],
                      [p.m_p * p.r_p * p.l * wb * s, 0.0]])
        G = np.array([-(p.m_b * p.r_b + p.m_p * p.l) * p.g * math.sin(tb) - p.m_p * p.r_p * p.g * math.sin(tb + tp),
                      -p.m_p * p.r_p * p.g * math.sin(tb + tp)])
        qdd = np.array(m.accelerations(x, tau))
        np.testing.assert_allclose(M @ qdd + C @ np.array([wb, wp]) + G, [0.0, tau], atol=1e-10)
        np.testing.assert_allclose(m.mass_matrix(tp), M, rtol=1e-15)


def test_j_tot_is_det_m_over_mp_rp2_eq_3_19():
    m = Acrobot()
    p = m.params
    for tp in np.linspace(-2, 2, 9):
        assert m.j_tot(tp) == pytest.approx(np.linalg.det(m.mass_matrix(tp)) / (p.m_p * p.r_p**2), rel=1e-12)


def test_energy_eq_3_3_and_eq_3_4_agree():
    """T of Eq. 3.3a (expanded, θ̇b squared) equals ½θ̇ᵀMθ̇ of Eq. 3.4; U of Eq. 3.3b; E0 at upright."""
    m = Acrobot()
    p = m.params
    for x, _, _ in random_states(10):
        tb, tp, wb, wp = x
        T_expanded = (0.5 * (p.m_b * p.r_b**2 + p.m_p * p.l**2) * wb**2
                      + p.m_p * p.r_p * p.l * wb * (wb + wp) * math.cos(tp) + 0.5 * p.m_p * p.r_p**2 * (wb + wp) ** 2)
        assert m.kinetic_energy(x) == pytest.approx(T_expanded, rel=1e-12)
        U = (p.m_b * p.r_b + p.m_p * p.l) * p.g * math.cos(tb) + p.m_p * p.r_p * p.g * math.cos(tb + tp)
        assert m.potential_energy(x) == pytest.approx(U, rel=1e-12)
    assert m.upright_energy == pytest.approx((p.m_b * p.r_b + p.m_p * p.l) * p.g + p.m_p * p.r_p * p.g, rel=1e-15)
    assert m.upright_energy == pytest.approx(m.energy((0, 0, 0, 0)), rel=1e-15)


def test_energy_rate_is_pendulum_power_eq_4_3():
    """Ė = θ̇p·τ + θ̇b·τd (Eq. 4.3 / 4.22 with the disturbance), by a central difference along ẋ."""
    m = Acrobot()
    for x, tau, tau_d in random_states(10):
        f = np.array(m.derivative(x, tau, tau_d))
        eps = 1e-6
        e_dot = (m.energy(np.array(x) + eps * f) - m.energy(np.array(x) - eps * f)) / (2 * eps)
        assert e_dot == pytest.approx(x[3] * tau + x[2] * tau_d, rel=1e-6, abs=1e-6)


def test_pfl_torque_gives_commanded_pendulum_acceleration():
    """τ of Eq. 4.31 makes θ̈p = u (Eq. 4.32b); the expanded Eq. 4.33 gives the same torque."""
    m = Acrobot()
    for x, _, _ in random_states():
        u = RNG.uniform(-500, 500)
        tau = m.pfl_torque(x, u)
        ab, ap = m.accelerations(x, tau)
        assert ap == pytest.approx(u, rel=1e-10, abs=1e-9)
        assert ab == pytest.approx(m.pfl_bicycle_acceleration(x, u), rel=1e-10, abs=1e-9), "Eq. 3.22c"
        assert m.pfl_torque_expanded(x, u) == pytest.approx(tau, rel=1e-10, abs=1e-9), "Eq. 4.33"


def test_pfl_with_link_inertias_uses_eq_3_11():
    """With I_b, I_p > 0 (Eq. 3.11) the matrix-form PFL still linearises the pendulum exactly."""
    m = Acrobot(PlantParams(I_b=0.3, I_p=0.05, J_rotor=7.5e-5))
    for x, _, _ in random_states(5):
        u = RNG.uniform(-100, 100)
        assert m.accelerations(x, m.pfl_torque(x, u))[1] == pytest.approx(u, rel=1e-10, abs=1e-9)


def test_rotor_inertia_adds_its_kinetic_energy():
    """J_rotor adds ½·J·(θ̇b + R·θ̇p)² to T."""
    p0, p1 = PlantParams(), PlantParams(J_rotor=7.5e-5)
    x = (0.1, 0.3, 0.7, -1.9)
    dT = Acrobot(p1).kinetic_energy(x) - Acrobot(p0).kinetic_energy(x)
    assert dT == pytest.approx(0.5 * 7.5e-5 * (x[2] + 72 * x[3]) ** 2, rel=1e-12)


def test_parameters_table_2_1_and_units():
    p = PlantParams()
    assert (p.m_b, p.m_p, p.r_b, p.r_p, p.l, p.g) == (31.118, 5.0, 0.4, 0.2, 0.72, 9.81)
    assert math.degrees(p.theta_b_lim) == pytest.approx(30.0)
    assert math.degrees(p.theta_p_lim) == pytest.approx(110.0)
    assert (p.hyst_on, p.hyst_off) == (0.01, 0.02)
    for name, default, unit, description, _, lo, hi in PlantParams.field_info():
        assert unit and description and lo <= default <= hi, name


@pytest.mark.parametrize("change, message", [
    ({"m_b": -1.0}, "m_b"), ({"theta_b_lim": 0.0}, "theta_b_lim"), ({"l": float("nan")}, "l"),
    ({"hyst_on": 0.03}, "hyst_on"), ({"I_p": -0.1}, "I_p"), ({"mass": 3.0}, "unknown plant parameter 'mass'"),
])
def test_bad_parameters_are_rejected(change, message):
    with pytest.raises(ValueError, match=message):
        PlantParams.from_dict(change)
