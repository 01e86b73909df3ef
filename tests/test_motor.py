"""Tests of the DC motor drive against thesis Sec. 2.4-2.5 (Eq. 2.3-2.21)."""

import dataclasses
import math

import numpy as np
import pytest

from motor import DCMotorDrive, MotorParams

P = MotorParams()
T_S = P.T_s


def _cramer_Ra_phi():
    """Eq. 2.12a/b solved by hand (Cramer's rule) with omega = pi*N/30."""
    V, I0, Ian = 24.0, 0.4, 4.9
    w0, wn = math.pi * 3650 / 30, math.pi * 3350 / 30
    det = I0 * wn - w0 * Ian
    return (V * wn - w0 * V) / det, (I0 * V - V * Ian) / det


def _run(drive, h, t_end, tau_ref, omega_p):
    """Step to t_end with constant inputs; return times and currents."""
    n = round(t_end / h)
    i = np.empty(n)
    for k in range(n):
        i[k] = drive.step(h, tau_ref, omega_p).i_a
    return h * np.arange(1, n + 1), i


def _tau_for_current(i_a, p=P):
    """Pendulum torque reference giving current reference i_a (Eq. 2.18, 2.6)."""
    return i_a * p.R * p.phi_m


# ---------------------------------------------------------------- derived values
def test_eq_2_10_omega_0():
    assert P.omega_0 == pytest.approx(382.23, abs=0.005)


def test_eq_2_13_R_a_phi_m_printed_values():
    assert P.R_a == pytest.approx(0.435, rel=1e-2)
    assert P.phi_m == pytest.approx(0.062, rel=1e-2)


def test_eq_2_12_both_rows_satisfied():
    assert abs(P.R_a * P.I_0 + P.omega_0 * P.phi_m - P.V_an) < 1e-12
    assert abs(P.R_a * P.I_an + P.omega_n * P.phi_m - P.V_an) < 1e-12
    R_a, phi_m = _cramer_Ra_phi()
    assert P.R_a == pytest.approx(R_a, rel=1e-12)
    assert P.phi_m == pytest.approx(phi_m, rel=1e-12)


def test_eq_2_14_to_2_17_losses():
    assert P.P_r == pytest.approx(10.45, abs=0.005)  # Eq. 2.14
    assert P.P_total_loss == pytest.approx(22.87, abs=0.015)  # Eq. 2.15 (prints 22,87; 22.881)
    assert P.P_loss == pytest.approx(12.43, abs=0.005)  # Eq. 2.16
    assert P.k == pytest.approx(1.01e-4, rel=1e-2)  # Eq. 2.17


def test_eq_2_3_reproduces_nominal_torque():
    """Eq. 2.3 at the nominal point gives tau_n exactly (consequence of Eq. 2.14-2.17)."""
    assert P.phi_m * P.I_an - P.k * P.omega_n == pytest.approx(P.tau_n, abs=1e-12)


def test_sec_2_5_1_T_a():
    assert P.T_a == pytest.approx(0.9e-3, rel=3e-2)


def test_eq_2_7_tau_pn():
    assert P.tau_pn == pytest.approx(19.44, abs=1e-9)


def test_eq_2_21_uncontrolled_current():
    assert P.I_a_max_uncontrolled == pytest.approx(110.0, rel=1e-2)


def test_eq_2_20_full_current_speed_limit():
    R_a, phi_m = _cramer_Ra_phi()
    w_m = (24.0 - R_a * 3 * 4.9) / phi_m
    assert P.omega_m_full_current == pytest.approx(w_m, abs=1e-9)
    assert P.omega_p_full_current == pytest.approx(w_m / 72, abs=1e-9)


def test_reflected_inertia_is_what_the_rotor_adds_to_the_plant():
    """The drive's reflected inertia (what its FMU reports) equals what the rotor adds to the pendulum's
    entry of the plant's M(θ) when the plant models it (J_rotor, gear_ratio), Eq. 3.11."""
    from plant import Acrobot, PlantParams

    with_rotor = Acrobot(PlantParams(J_rotor=P.J_rotor, gear_ratio=P.R)).mass_terms(0.3)[2]
    without = Acrobot(PlantParams()).mass_terms(0.3)[2]
    assert with_rotor - without == pytest.approx(P.reflected_inertia, rel=1e-12)
    assert P.reflected_inertia == pytest.approx(0.3888, rel=1e-12)  # 750 g cm² × 72², Sec. 2.5


def test_defaults_are_the_thesis_values():
    assert P.I_max == pytest.approx(14.7, rel=1e-12)  # 3 × 4.9 A, Sec. 2.5
    assert P.T_sigma == pytest.approx(0.25e-3, rel=1e-12)  # 2 kHz PWM, Sec. 2.5.3


def test_sec_2_5_3_modulus_optimum_damping():
    """Continuous loop PI(T_i = T_a) * 1/(R_a(1+sT_a)(1+sT_small)): damping 1/sqrt(2).

    T_small = T_sigma + T_s/2 lumps the converter lag and the held command's delay.
    """
    assert P.T_small == pytest.approx(0.25e-3 + 0.05e-3, rel=1e-15)
    # closed loop: T_small s^2 + s + K_p/(R_a T_a) = 0
    poles = np.roots([P.T_small, 1.0, P.K_p / (P.R_a * P.T_a)])
    zeta = -poles[0].real / abs(poles[0])
    assert zeta == pytest.approx(1 / math.sqrt(2), rel=1e-12)


def test_every_field_documented():
    for f in dataclasses.fields(MotorParams):
        assert {"unit", "description", "source"} <= set(f.metadata), f.name
        assert f.name in MotorParams.__doc__, f.name


# ---------------------------------------------------------------- parameter checks
def test_from_dict_unknown_key_names_key():
    with pytest.raises(ValueError, match="L_aa"):
        MotorParams.from_dict({"L_aa": 1e-3})
    with pytest.raises(ValueError, match="Rgear"):
        P.with_(Rgear=50)


def test_from_dict_round_trip():
    assert MotorParams.from_dict(dataclasses.asdict(P)) == P
    assert MotorParams.from_dict({"L_a": 1}).L_a == 1.0


def test_negative_L_a_rejected():
    with pytest.raises(ValueError, match=r"L_a.*-0\.001"):
        P.with_(L_a=-1e-3)


@pytest.mark.parametrize("name", ["V_batt", "f_pwm", "T_s", "R", "I_max"])
def test_non_positive_values_rejected(name):
    with pytest.raises(ValueError, match=name):
        P.with_(**{name: 0.0})


def test_I_max_above_I_demag_rejected():
    with pytest.raises(ValueError, match="I_max"):
        P.with_(I_max=P.I_demag + 0.1)
    assert P.with_(I_max=P.I_demag).I_max == P.I_demag


def test_data_giving_non_positive_R_a_rejected():
    with pytest.raises(ValueError, match="N_0"):
        P.with_(N_0=3000.0)  # no-load speed below nominal speed
    with pytest.raises(ValueError, match="control_mode"):
        P.with_(control_mode="torque")


# ---------------------------------------------------------------- current loop
def test_sec_2_5_3_current_step_response_fig_2_8():
    """5 A step at omega = 0: rise and overshoot of the modulus-optimum loop (Fig. 2.8). The overshoot
    (5.2 %) pins T_i = T_a: 0.8·T_a gives 13 %, 1.25·T_a none."""
    d = DCMotorDrive(P)
    I = 5.0
    t, i = _run(d, T_S / 20, 0.012, _tau_for_current(I), 0.0)
    t10, t90, t100 = (t[np.argmax(i >= f * I)] for f in (0.1, 0.9, 1.0))
    assert 0.5e-3 <= t90 - t10 <= 1.5e-3
    assert 0.5e-3 <= t100 <= 2e-3
    overshoot = i.max() / I - 1
    assert 0.03 <= overshoot <= 0.08
    assert abs(i[-1] - I) < 1e-6


def test_eq_2_3_torque_output_in_steady_state():
    d = DCMotorDrive(P)
    w_p = 2.0
    _run(d, T_S, 0.02, 30.0, w_p)
    assert d.i_a == pytest.approx(30.0 / (P.R * P.phi_m), abs=1e-6)
    assert d.tau == pytest.approx(30.0 - P.R * P.k * P.R * w_p, abs=1e-6)
    assert d.omega_m == P.R * w_p


@pytest.mark.parametrize("mode", ["current", "voltage"])
@pytest.mark.parametrize("omega_m", [-300.0, -100.0, 0.0, 100.0, 300.0])
def test_current_never_exceeds_I_max(mode, omega_m):
    d = DCMotorDrive(P.with_(control_mode=mode))
    w_p = omega_m / P.R
    d.reset(w_p)
    i_max = v_max = i_ref_max = 0.0
    for tau_ref in (500.0, -500.0, 500.0):
        for _ in range(1000):
            d.step(T_S / 10, tau_ref, w_p)
            i_max = max(i_max, abs(d.i_a))
            v_max = max(v_max, abs(d.v_a), abs(d.v_cmd))
            i_ref_max = max(i_ref_max, abs(d.i_ref))
    assert i_max <= P.I_max + 1e-9
    assert i_ref_max <= P.I_max
    assert v_max <= P.V_batt
    assert i_max > 0.9 * P.I_max  # the limit is actually reached


def test_anti_windup_after_current_limit():
    """After 20 ms at the limit, a step down to 5 A behaves like a linear step (no windup)."""
    d = DCMotorDrive(P)
    _run(d, T_S, 0.02, 500.0, 0.0)
    t, i = _run(d, T_S / 10, 0.02, _tau_for_current(5.0), 0.0)
    assert i.min() > 5.0 - 0.1 * (P.I_max - 5.0)  # undershoot below 10 % of the step
    outside = np.nonzero(np.abs(i - 5.0) > 0.05)[0]
    assert t[outside[-1]] < 4e-3  # within 1 % after 4 ms
    assert abs(i[-1] - 5.0) < 1e-6


def test_eq_2_20_current_above_full_current_speed():
    d = DCMotorDrive(P)
    omega_m = P.omega_m_full_current + 50.0
    _run(d, T_S, 0.03, 500.0, omega_m / P.R)
    expected = (P.V_batt - P.phi_m * omega_m) / P.R_a
    assert d.i_a < P.I_max
    assert d.i_a == pytest.approx(expected, abs=1e-6)
    assert d.v_a == pytest.approx(P.V_batt, abs=1e-9)


def test_full_current_below_full_current_speed():
    d = DCMotorDrive(P)
    omega_m = P.omega_m_full_current - 10.0
    _run(d, T_S, 0.03, 500.0, omega_m / P.R)
    assert d.i_a == pytest.approx(P.I_max, abs=1e-6)


# ---------------------------------------------------------------- open loop
def test_eq_2_19_open_loop_steady_current():
    d = DCMotorDrive(P.with_(control_mode="voltage"))
    omega_m = 150.0
    d.reset(omega_m / P.R)
    _run(d, T_S, 0.04, _tau_for_current(3.0), omega_m / P.R)
    assert abs(d.i_a - 3.0) < 1e-9


def test_sec_2_5_3_open_loop_without_speed_is_limited():
    """Eq. 2.19 without omega*phi_m drives a large negative current, held at -I_max."""
    d = DCMotorDrive(P.with_(control_mode="voltage", feed_forward=False))
    omega_m = 150.0
    d.reset(omega_m / P.R)
    _run(d, T_S, 0.04, _tau_for_current(3.0), omega_m / P.R)
    assert d.i_a == pytest.approx(-P.I_max, abs=1e-9)


def test_eq_2_4_exact_against_closed_form():
    """Open loop at omega = 0: i(t) = I(1 - (T_a e^{-t/T_a} - T_s e^{-t/T_s})/(T_a - T_s))."""
    d = DCMotorDrive(P.with_(control_mode="voltage"))
    I = 2.0
    t, i = _run(d, T_S, 3e-3, _tau_for_current(I), 0.0)
    Ta, Tsig = P.T_a, P.T_sigma
    ref = I * (1 - (Ta * np.exp(-t / Ta) - Tsig * np.exp(-t / Tsig)) / (Ta - Tsig))
    np.testing.assert_allclose(i, ref, rtol=0, atol=1e-12)


# ---------------------------------------------------------------- time stepping
def test_exact_integration_independent_of_step():
    inputs = (20.0, 1.5)
    results = []
    for h in (T_S, T_S / 4, T_S / 3, 2 * T_S):
        d = DCMotorDrive(P)
        _run(d, h, 0.01, *inputs)
        assert d.time == pytest.approx(0.01, abs=1e-15)
        results.append(d.i_a)
    assert max(results) - min(results) < 1e-12


def test_steps_crossing_a_sample_instant():
    a, b = DCMotorDrive(P), DCMotorDrive(P)
    for _ in range(10):
        a.step(T_S / 4, 20.0, 1.0)
        a.step(T_S / 4, 20.0, 1.0)
        a.step(T_S, 20.0, 1.0)  # starts half-way between samples
        a.step(T_S / 2, 20.0, 1.0)
        _run(b, T_S / 4, 2 * T_S, 20.0, 1.0)
    assert a.time == b.time == 20 * T_S
    assert abs(a.i_a - b.i_a) < 1e-12


@pytest.mark.parametrize("h", [1.5 * T_S, 0.4 * T_S, 0.0, -T_S])
def test_step_not_commensurate_with_T_s_rejected(h):
    d = DCMotorDrive(P)
    with pytest.raises(ValueError, match="step"):
        d.step(h, 1.0, 0.0)


def test_state_save_restore_bit_exact():
    d = DCMotorDrive(P)
    _run(d, T_S / 4, 0.0013, 40.0, 2.0)  # stops between samples
    s = d.get_state()
    assert all(type(x) is float for x in s)
    first = [d.step(T_S / 4, -60.0, -1.0) for _ in range(40)]
    d.set_state(s)
    assert d.get_state() == s
    second = [d.step(T_S / 4, -60.0, -1.0) for _ in range(40)]
    assert first == second


def test_reset_restarts_time_and_state():
    d = DCMotorDrive(P)
    s0 = d.get_state()
    _run(d, T_S, 0.001, 40.0, 2.0)
    d.reset()
    assert d.get_state() == s0
    assert d.time == 0.0
