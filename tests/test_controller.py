"""Controllers of thesis ch. 4: LQR designs, swing-up laws, supervisor, sampling."""

import math

import numpy as np
import pytest

from controller import (
    MODE_BALANCE,
    MODE_SWING_UP_1,
    MODE_SWING_UP_2,
    ControllerParams,
    Supervisor,
    laws,
    pfl_lqr,
    upright_lqr,
    wrap_angle,
)
from plant import Acrobot, linearize_pfl, linearize_upright

MODEL = Acrobot()


def _constants(params):
    """The laws' constants of a controller with these parameters and MODEL as its model."""
    return Supervisor(params, MODEL.params).constants


def test_lqr_on_eq_3_28_gives_eq_4_16_and_poles_eq_4_17():
    K, poles = upright_lqr(MODEL, q=0.1, r=1.0)
    np.testing.assert_allclose(K.ravel(), [-975.63, -57.24, -227.34, -19.74], atol=0.006)
    np.testing.assert_allclose(np.sort(poles.real), [-10.99, -8.09, -4.20, -4.16], atol=0.006)
    A, B = linearize_upright(MODEL)
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(A - B @ K).real), np.sort(poles.real), atol=1e-9)


def test_pfl_lqr_on_eq_3_32_gives_ten_times_eq_4_40b_and_poles_eq_4_42():
    """Erratum 2: the listing's −1000·[−9.1805 …] and the poles of Eq. 4.42, not Eq. 4.40b's print."""
    K, poles = pfl_lqr(MODEL, q=1000.0, r=1.0)
    np.testing.assert_allclose(K.ravel(), [-9180.5, -570.2, -2154.8, -173.9], atol=0.06)
    np.testing.assert_allclose(np.sort_complex(poles), [-31.767, -4.253 - 0.088j, -4.253 + 0.088j, -1.001],
                               atol=6e-4)
    A, B = linearize_pfl(MODEL)
    eig_printed_gain = np.linalg.eigvals(A - B @ (K / 10.0))
    assert not np.allclose(np.sort_complex(eig_printed_gain), np.sort_complex(poles), atol=0.1)


@pytest.mark.parametrize("model", ["upright", "pfl"])
def test_lqr_designs_equal_python_controls_lqr_and_dlqr(model):
    """Our Riccati designs (scipy's solvers, our weights, sign and ZOH model) against python-control's
    lqr, and dlqr on its c2d(…, "zoh") model, for both linearisations of the thesis plant."""
    import control

    from controller import design_lqr

    A, B = linearize_upright(MODEL) if model == "upright" else linearize_pfl(MODEL)
    q, r = (0.1, 2.0) if model == "upright" else (1000.0, 0.5)  # r ≠ 1, so that R counts
    K, poles = design_lqr(A, B, q, r)
    K_ref, _, poles_ref = control.lqr(A, B, q * np.eye(4), r * np.eye(1))
    np.testing.assert_allclose(K, K_ref, rtol=1e-8)
    np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(poles_ref), rtol=1e-8)
    sampled = control.c2d(control.ss(A, B, np.eye(4), np.zeros((4, 1))), 1e-3, "zoh")
    Kd, poles_d = design_lqr(A, B, q, r, sample_period=1e-3)
    Kd_ref, _, poles_d_ref = control.dlqr(sampled.A, sampled.B, q * np.eye(4), r * np.eye(1))
    np.testing.assert_allclose(Kd, Kd_ref, rtol=1e-8)
    np.testing.assert_allclose(np.sort_complex(poles_d), np.sort_complex(poles_d_ref), rtol=1e-8)


def test_sampled_lqr_scalar_integrator_closed_form():
    """ẋ = u held over T: x[n+1] = x + T·u; the discrete Riccati equation gives T²P² = qr + qT²P,
    K = TP/(r + T²P), and K → √(q/r) as T → 0."""
    from controller import design_lqr
    q, r, T = 4.0, 1.0, 0.1
    P = (q * T**2 + math.sqrt(q**2 * T**4 + 4 * T**2 * q * r)) / (2 * T**2)
    K, poles = design_lqr(np.array([[0.0]]), np.array([[1.0]]), q, r, sample_period=T)
    assert K[0, 0] == pytest.approx(T * P / (r + T**2 * P), rel=1e-12)
    assert poles[0] == pytest.approx(1.0 - T * K[0, 0], rel=1e-12)
    K_fine, _ = design_lqr(np.array([[0.0]]), np.array([[1.0]]), q, r, sample_period=1e-6)
    assert K_fine[0, 0] == pytest.approx(2.0, rel=1e-5)


def test_the_supervisor_designs_for_its_sample_period_with_lqr_discrete():
    c = ControllerParams(strategy="lqr", lqr_discrete=True)
    sampled, continuous = Supervisor(c), Supervisor(c.with_(lqr_discrete=False))
    assert sampled.K == tuple(upright_lqr(MODEL, 0.1, 1.0, 1e-3)[0].ravel())
    assert sampled.K_pfl == tuple(pfl_lqr(MODEL, 1000.0, 1.0, 1e-3)[0].ravel())
    assert sampled.K[0] == pytest.approx(continuous.K[0] * 0.98857, rel=1e-4), "1.1 % below the continuous gain"


def test_wrap_angle_and_sat():
    assert wrap_angle(2 * math.pi + 0.01) == pytest.approx(0.01)
    assert wrap_angle(-2 * math.pi + 0.01) == pytest.approx(0.01)
    assert wrap_angle(math.pi) == math.pi and wrap_angle(-math.pi) == math.pi
    assert (laws.sat(3.0), laws.sat(-0.4), laws.sat(-7.0)) == (1.0, -0.4, -1.0)


def _lyapunov_rate(model, x, tau, V):
    f = np.array(model.derivative(x, tau))
    eps = 1e-7
    return (V(np.array(x) + eps * f) - V(np.array(x) - eps * f)) / (2 * eps)


@pytest.mark.parametrize("x", [(0.3, -0.4, 0.5, 2.0), (-1.0, 0.8, -1.2, -3.0), (2.0, 0.2, 0.1, 0.7)])
def test_lai_law_1_makes_v1_decrease_as_eq_4_8(x):
    """τ of Eq. 4.8b gives V̇1 = −λ1·θ̇p·sat(θ̇p/φ1) for V1 = ½(kp1θp² + kd1θ̇p² + ke1(E − E0)²)."""
    c = ControllerParams(strategy="lai")
    E0 = MODEL.upright_energy

    def V1(y):
        return 0.5 * (c.k_p1 * y[1] ** 2 + c.k_d1 * y[3] ** 2 + c.k_e1 * (MODEL.energy(y) - E0) ** 2)

    tau = laws.lai_law_1(_constants(c), x)
    expected = -c.lambda_1 * x[3] * laws.sat(x[3] / c.phi_1)
    assert _lyapunov_rate(MODEL, x, tau, V1) == pytest.approx(expected, rel=1e-5, abs=1e-6)


@pytest.mark.parametrize("x", [(0.3, -0.4, 0.5, 2.0), (-1.0, 0.8, -1.2, -3.0)])
def test_lai_law_2_makes_v2_decrease_as_eq_4_8d(x):
    """τ of Eq. 4.8d (proportional term on θp) gives V̇2 = −kd2·bη·λ2·θ̇p·sat(θ̇p/φ2) ≤ 0."""
    c = ControllerParams(strategy="lai")

    def V2(y):
        return 0.5 * (c.k_p2 * y[1] ** 2 + c.k_d2 * y[3] ** 2)

    tau = laws.lai_law_2(_constants(c), x)
    _, b_eta = laws.lai_f_b(_constants(c), x)
    expected = -c.k_d2 * b_eta * c.lambda_a * (1 + c.r) * x[3] * laws.sat(x[3] / c.phi_2)
    assert _lyapunov_rate(MODEL, x, tau, V2) == pytest.approx(expected, rel=1e-5, abs=1e-6)


def test_kobayashi_law_drives_energy_error_down_eq_4_23():
    c = ControllerParams(strategy="kobayashi")
    x = (0.2, -0.3, 0.4, 1.5)
    tau = laws.kobayashi_law(_constants(c), x)
    e_z = MODEL.energy(x) - MODEL.upright_energy
    e_dot = _lyapunov_rate(MODEL, x, tau, MODEL.energy)
    assert e_dot == pytest.approx(-c.mu * e_z * x[3] / (x[3] + c.epsilon), rel=1e-5)


@pytest.mark.parametrize("u0_mode", ["zero", "sat", "atan"])
def test_pfl_pd_gives_the_commanded_pendulum_acceleration(u0_mode):
    c = ControllerParams(u0_mode=u0_mode)
    x = (0.3, 0.5, -0.4, 1.1)
    u0 = {"zero": 0.0,
          "sat": 97.0 * laws.sat((MODEL.energy(x) - MODEL.upright_energy) * x[2]),
          "atan": 700.0 * (105 * math.pi / 180) * math.atan(x[2])}[u0_mode]
    u = -c.kp * x[1] - c.kd * x[3] + u0
    assert MODEL.accelerations(x, laws.pfl_pd_law(_constants(c), x))[1] == pytest.approx(u, rel=1e-10)


def test_sat2_readings_bound_the_reference_input_eq_4_48():
    """u0 = 97·sat2(E_z ω_b): clipped at ±L·97 (sat), smooth below it (tanh), linear far inside."""
    x = (0.3, 0.5, -0.4, 1.1)
    v = (MODEL.energy(x) - MODEL.upright_energy) * x[2]
    assert abs(v) > 2.0, "a state whose E_z ω_b exceeds the levels tried"
    for level in (1.0, 2.0):
        sat_c = ControllerParams(u0_mode="sat", u0_limit=level)
        tanh_c = ControllerParams(u0_mode="tanh", u0_limit=level)
        assert laws.pd_reference(_constants(sat_c), x) == pytest.approx(97.0 * level * math.copysign(1.0, v))
        assert laws.pd_reference(_constants(tanh_c), x) == pytest.approx(97.0 * level * math.tanh(v / level))
    unsaturated = ControllerParams(u0_mode="sat", u0_limit=1e9)
    assert laws.pd_reference(_constants(unsaturated), x) == pytest.approx(97.0 * v)


def test_listing_inertia_replaces_eq_3_19_j_tot_in_the_pfl_torque_errata_5():
    """pfl_inertia = listing: τ = (J_listing·u − T_pc − T_pg)/K_pτ, J_listing = m_b r_b² + m_p l sin²θp."""
    p = MODEL.params
    x = (0.3, 1.0, -0.4, 1.1)
    u = 37.0
    terms = MODEL.torque_terms(x, 0.0)
    j_listing = p.m_b * p.r_b**2 + p.m_p * p.l * math.sin(x[1]) ** 2
    expected = (j_listing * u - terms["T_pc"] - terms["T_pg"]) / MODEL.k_ptau(x[1])
    c = ControllerParams(pfl_inertia="listing", kp=0.0, kd=0.0, u0_mode="zero")
    listing, exact = _constants(ControllerParams(pfl_inertia="listing")), _constants(ControllerParams())
    assert laws.pfl_torque(listing, x, u) == pytest.approx(expected, rel=1e-10)
    assert laws.pfl_torque(exact, x, u) == pytest.approx(MODEL.pfl_torque(x, u), rel=1e-12)
    assert abs(laws.pfl_torque(listing, x, u) - MODEL.pfl_torque(x, u)) > 0.5, "the two J_tot differ"
    assert laws.pfl_pd_law(_constants(c), x) == pytest.approx(laws.pfl_torque(listing, x, 0.0))
    with pytest.raises(ValueError, match="pfl_inertia"):
        ControllerParams(pfl_inertia="table")


def test_supervisor_engages_in_roa_and_stays_in_workspace():
    s = Supervisor(ControllerParams(strategy="pfl_pd"))
    d = math.radians
    s.sample(0.0, (d(2.0), d(2.0), 0.0, 0.0))
    assert s.mode == MODE_SWING_UP_1
    s.sample(0.001, (d(0.5), d(1.0), 0.0, 0.0))
    assert s.mode == MODE_BALANCE
    s.sample(0.002, (d(25.0), d(95.0), 0.0, 0.0))
    assert s.mode == MODE_BALANCE, "inside β1 = 30°, β2 = 100°"
    s.sample(0.003, (d(25.0), d(101.0), 0.0, 0.0))
    assert s.mode == MODE_SWING_UP_1
    s.sample(0.004, (d(25.0), d(95.0), 0.0, 0.0))
    assert s.mode == MODE_SWING_UP_1, "re-engages only inside the region of attraction"
    assert s.lqr_first_time == 0.001


def test_lai_switches_to_law_2_by_eq_4_19():
    c = ControllerParams(strategy="lai", balance=False)
    s = Supervisor(c)
    low = (math.pi, 0.0, 0.0, 0.0)  # hanging: E − E0 = −2U0 < 0, so the Eq. 4.19 function is negative
    assert laws.lai_denominator(_constants(c), low) <= c.zeta
    s.sample(0.0, low)
    assert s.mode == MODE_SWING_UP_2
    s.sample(0.001, (0.3, 0.1, 0.5, 1.0))
    assert s.mode == MODE_SWING_UP_1


def test_output_is_held_between_samples_and_fractional_steps_agree():
    """Stepping at T or at T/10 samples at the same instants n·T and gives the same outputs."""
    def trajectory(t):
        return (0.01 * math.sin(3 * t), 0.02 * math.cos(2 * t), 0.03 * math.cos(3 * t), -0.04 * math.sin(2 * t))

    coarse, fine = Supervisor(ControllerParams(strategy="lqr")), Supervisor(ControllerParams(strategy="lqr"))
    out_coarse = [coarse.do_step(n * 1e-3, 1e-3, trajectory(n * 1e-3)) for n in range(200)]
    out_fine = []
    for k in range(2000):
        t = k * 1e-4
        x = trajectory((k // 10) * 1e-3) if k % 10 == 0 else trajectory(t)  # same input at each n·T
        tau = fine.do_step(t, 1e-4, x)
        if k % 10 == 9:
            out_fine.append(tau)
    assert out_coarse == out_fine
    held = Supervisor(ControllerParams(strategy="lqr"))
    first = held.do_step(0.0, 1e-4, trajectory(0.0))
    assert all(held.do_step(k * 1e-4, 1e-4, trajectory(k * 1e-4)) == first for k in range(1, 10))


def test_a_long_step_samples_at_every_instant_it_spans_with_the_inputs_held():
    """One 7 ms step = seven 1 ms steps with the same held input (Lai: the mode evolves per sample)."""
    x = (0.3, 0.1, 0.5, 1.0)
    one, seven = Supervisor(ControllerParams(strategy="kobayashi")), Supervisor(ControllerParams(strategy="kobayashi"))
    tau = one.do_step(0.0, 7e-3, x)
    for n in range(7):
        tau_n = seven.do_step(n * 1e-3, 1e-3, x)
    assert (tau, one.mode, one.get_state()) == (tau_n, seven.mode, seven.get_state())
    assert one.do_step(7e-3, 2.5e-3, x) == seven.do_step(7e-3, 2.5e-3, x)  # not a whole number of samples
    assert one.get_state()[4] == 10  # samples at 7, 8, 9 ms: the next is at 10 ms


def test_a_step_spanning_more_samples_than_allowed_is_refused():
    from controller.sampling import MAX_SAMPLES_PER_STEP

    s = Supervisor(ControllerParams(sample_period=1e-6))
    with pytest.raises(ValueError, match=f"spans {MAX_SAMPLES_PER_STEP + 1} samples"):
        s.do_step(0.0, (MAX_SAMPLES_PER_STEP + 1) * 1e-6, (0.0, 0.0, 0.0, 0.0))
    assert s.get_state() == Supervisor(ControllerParams(sample_period=1e-6)).get_state()


def test_balance_off_never_hands_over_to_lqr():
    on, off = Supervisor(ControllerParams()), Supervisor(ControllerParams(balance=False))
    x = (0.001, 0.002, 0.0, 0.0)  # inside the region of attraction
    on.sample(0.0, x)
    off.sample(0.0, x)
    assert (on.mode, off.mode) == (MODE_BALANCE, MODE_SWING_UP_1)


def test_torque_limit():
    s = Supervisor(ControllerParams(strategy="lqr", limit_torque=True, tau_max=5.0))
    assert s.sample(0.0, (0.01, 0.0, 0.0, 0.0)) == 5.0
    assert Supervisor(ControllerParams(strategy="lqr", tau_max=5.0)).sample(0.0, (0.01, 0.0, 0.0, 0.0)) > 9.0
    torque = Supervisor(ControllerParams(strategy="lqr")).sample(0.0, (0.01, 0.0, 0.0, 0.0))
    assert torque == pytest.approx(9.7563, abs=1e-3)


def test_gains_are_computed_from_the_plant_model():
    from plant import PlantParams
    heavier = Supervisor(ControllerParams(strategy="lqr"), PlantParams(m_p=6.0))
    assert heavier.K[0] != pytest.approx(-975.63, abs=1.0)


@pytest.mark.parametrize("change, message", [({"strategy": "pid"}, "strategy"), ({"zeta": 1.0}, "zeta"),
                                             ({"sample_period": 0.0}, "sample_period = 0.0 s is outside its bounds"),
                                             ({"tau_max": 0.0}, "tau_max"), ({"balance": 1}, "balance"),
                                             ({"kq": 1.0}, "unknown controller parameter 'kq'")])
def test_bad_controller_parameters(change, message):
    with pytest.raises(ValueError, match=message):
        ControllerParams.from_dict(change)
