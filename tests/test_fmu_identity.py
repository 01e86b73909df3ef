"""Each FMU stepped alone through fmpy gives bit-identical outputs to its Python model."""

from __future__ import annotations

import math

import pytest

from controller import STRATEGIES, ControllerParams, Supervisor
from motor import DCMotorDrive, MotorParams
from plant import LIMIT_MODELS, BicyclePlant, PlantParams

PLANT_OUT = ("theta_b", "theta_p", "omega_b", "omega_p", "at_limit_b", "at_limit_p", "energy")


def _steps(*segments):
    """(t, h) pairs for consecutive segments of (count, h); t accumulates exactly as the FMU's clock."""
    t = 0.0
    for n, h in segments:
        for _ in range(n):
            yield t, h
            t = t + h


@pytest.mark.parametrize("limit_model", sorted(LIMIT_MODELS))
def test_plant_bit_identical(load, limit_model):
    x0 = (math.radians(20.0), math.radians(-60.0), 0.3, -1.0)
    fmu = load("BicycleAcrobot").init({"limit_model": LIMIT_MODELS[limit_model], "theta_b0": x0[0],
                                       "theta_p0": x0[1], "omega_b0": x0[2], "omega_p0": x0[3], "m_p": 5.5})
    ref = BicyclePlant(PlantParams(m_p=5.5), limit_model, 1e-4)
    ref.reset(*x0)
    contacts = 0
    for t, h in _steps((300, 1e-3), (50, 1e-4), (40, 2.5e-3), (30, 3.3e-4)):
        tau, tau_d = 40.0 * math.sin(3.0 * t), (25.0 if 0.2 <= t < 0.3 else 0.0)
        fmu.set(tau=tau, tau_d=tau_d)
        assert fmu.step(t, h) == 0, fmu.log
        ref.step(h, tau, tau_d)
        expected = (*ref.x, ref.at_limit_b, ref.at_limit_p, ref.energy)
        assert fmu.get(*PLANT_OUT) == expected, t
        contacts += bool(ref.at_limit_b or ref.at_limit_p)
    if limit_model != "none":
        assert contacts > 0  # the run exercises the limit events


@pytest.mark.parametrize("mode,feed_forward", [(1, True), (2, True), (1, False)])
def test_motor_bit_identical(load, mode, feed_forward):
    fmu = load("DCMotorDrive").init({"control_mode": mode, "feed_forward": feed_forward, "L_a": 0.5e-3})
    params = MotorParams(control_mode=("current", "voltage")[mode - 1], feed_forward=feed_forward, L_a=0.5e-3)
    ref = DCMotorDrive(params)
    ref.reset(0.0)
    assert fmu.get("R_a", "phi_m", "k", "K_p", "T_i", "reflected_inertia") == (
        params.R_a, params.phi_m, params.k, params.K_p, params.T_i, params.reflected_inertia)
    for t, h in _steps((200, 1e-4), (20, 5e-4), (40, 5e-5), (10, 1e-3)):
        tau_ref, omega_p = 12.0 * math.sin(20.0 * t), 2.0 * math.cos(5.0 * t)
        fmu.set(tau_ref=tau_ref, omega_p=omega_p)
        assert fmu.step(t, h) == 0, fmu.log
        ref.step(h, tau_ref, omega_p)
        assert fmu.get("tau", "i_a", "v_a", "omega_m") == (ref.tau, ref.i_a, ref.v_a, ref.omega_m), t


def _measured(t):
    """A state trajectory that visits the LQR region and the swing-up region."""
    a = 2.5 if t < 0.15 else 0.004
    return (0.2 * a * math.sin(7 * t), a * math.sin(11 * t), 0.3 * math.cos(5 * t), 2.0 * math.cos(13 * t))


@pytest.mark.parametrize("strategy", sorted(STRATEGIES, key=STRATEGIES.get))
def test_supervisor_bit_identical(load, strategy):
    fmu = load("Supervisor").init({"strategy": STRATEGIES[strategy], "tau_max": 80.0})
    ref = Supervisor(ControllerParams(strategy=strategy, tau_max=80.0), PlantParams())
    assert fmu.get(*(f"K_active_{i}" for i in range(1, 5))) == ref.K
    assert fmu.get(*(f"K_pfl_active_{i}" for i in range(1, 5))) == ref.K_pfl
    modes = set()
    for t, h in _steps((200, 1e-3), (200, 5e-4), (100, 2e-4)):
        x = _measured(t)
        fmu.set(theta_b=x[0], theta_p=x[1], omega_b=x[2], omega_p=x[3])
        assert fmu.step(t, h) == 0, fmu.log
        expected = ref.do_step(t, h, x)
        assert fmu.get("tau_ref", "mode") == (expected, ref.mode), t
        modes.add(ref.mode)
    # lqr and pfl_lqr balance throughout; learned_throw starts in Eq. 4.18's region here and holds on
    # (its throws are checked through the FMU by the swingup scenarios); optimal_tracking tracks its plan
    # for the whole 0.5 s (its hand-over is checked by the swingup_optimal scenario)
    assert len(modes) >= (1 if strategy in ("lqr", "pfl_lqr", "learned_throw", "optimal_tracking") else 2)


@pytest.mark.parametrize("divisor", [2, 5])
def test_supervisor_same_result_at_fractions_of_its_period(load, divisor):
    T = 1e-3
    coarse, fine = load("Supervisor").init(), load("Supervisor").init()
    t = 0.0
    for k in range(150):
        x = _measured(k * T)
        coarse.set(theta_b=x[0], theta_p=x[1], omega_b=x[2], omega_p=x[3])
        fine.set(theta_b=x[0], theta_p=x[1], omega_b=x[2], omega_p=x[3])
        assert coarse.step(k * T, T) == 0
        held = []
        for _ in range(divisor):
            assert fine.step(t, T / divisor) == 0, fine.log
            t += T / divisor
            held.append(fine.get("tau_ref", "mode"))
        assert held == [coarse.get("tau_ref", "mode")] * divisor
