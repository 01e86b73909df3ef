"""Bad inputs, parameters and steps: fmi2Discard with a logged message naming the variable and value."""

from __future__ import annotations

import math

import pytest

DISCARD = 2
OUTPUTS = {"BicycleAcrobot": ("theta_b", "theta_p", "omega_b", "omega_p", "energy"),
           "DCMotorDrive": ("tau", "i_a", "v_a", "omega_m"), "Supervisor": ("tau_ref",)}
H = {"BicycleAcrobot": 1e-3, "DCMotorDrive": 1e-4, "Supervisor": 1e-3}


def _last_error(f):
    errors = [m for m in f.log if m[1] == "ERROR"]
    assert errors, f.log
    return errors[-1][3]


@pytest.mark.parametrize("model,name,value", [
    ("BicycleAcrobot", "tau", math.nan), ("BicycleAcrobot", "tau_d", math.inf),
    ("DCMotorDrive", "tau_ref", math.nan), ("DCMotorDrive", "omega_p", -math.inf),
    ("Supervisor", "theta_p", math.nan), ("Supervisor", "omega_b", math.inf),
])
def test_non_finite_input_is_discarded_and_leaves_the_state(load, model, name, value):
    f = load(model).init({"theta_b0": 0.1} if model == "BicycleAcrobot" else None)
    h = H[model]
    assert f.step(0.0, h) == 0
    before = f.get(*OUTPUTS[model])
    f.set(**{name: value})
    assert f.step(h, h) == DISCARD
    message = _last_error(f)
    assert f"input {name}" in message and repr(value) in message
    assert f.get(*OUTPUTS[model]) == before  # no half-done step
    f.set(**{name: 0.0})
    assert f.step(h, h) == 0  # the instance stays usable


BAD_PARAMETERS = [
    ("BicycleAcrobot", "m_b", -1.0), ("BicycleAcrobot", "theta_b_lim", 0.0), ("BicycleAcrobot", "g", math.nan),
    ("BicycleAcrobot", "max_substep", 0.0), ("BicycleAcrobot", "theta_b0", 1.0), ("BicycleAcrobot", "limit_model", 7),
    ("BicycleAcrobot", "I_p", -0.5),
    ("DCMotorDrive", "I_an", -1.0), ("DCMotorDrive", "T_s", 0.0), ("DCMotorDrive", "L_a", math.inf),
    ("DCMotorDrive", "control_mode", 0), ("DCMotorDrive", "I_max", 40.0),
    ("Supervisor", "m_p", -2.0), ("Supervisor", "sample_period", 0.0), ("Supervisor", "kp", -1.0),
    ("Supervisor", "K_3", math.nan), ("Supervisor", "strategy", 9), ("Supervisor", "u0_mode", -1),
    ("Supervisor", "r", 1.5),
]


@pytest.mark.parametrize("model,name,value", BAD_PARAMETERS)
def test_bad_parameter_is_caught_at_initialisation(load, model, name, value):
    f = load(model).init({name: value})
    message = _last_error(f)
    assert message.startswith("exitInitializationMode") and name in message and repr(value) in message, message
    assert all(math.isnan(v) for v in (f.get(n) for n in OUTPUTS[model]))  # no silent wrong number
    assert f.step(0.0, H[model]) == DISCARD
    refused = _last_error(f)
    assert refused.startswith("doStep refused") and name in refused
    assert f.step(0.0, H[model]) == DISCARD  # sticky


@pytest.mark.parametrize("model", sorted(H))
@pytest.mark.parametrize("h", [0.0, -1e-3, math.nan])
def test_zero_negative_or_nan_step_is_discarded(load, model, h):
    f = load(model).init()
    assert f.step(0.0, h) == DISCARD
    assert "step size" in _last_error(f) and repr(h) in _last_error(f)
    assert f.step(0.0, H[model]) == 0


@pytest.mark.parametrize("model", sorted(H))
def test_step_at_the_wrong_time_is_discarded(load, model):
    f = load(model).init(start_time=1.0)
    h = H[model]
    assert f.step(0.0, h) == DISCARD
    assert "t = 0.0 s" in _last_error(f) and "at t = 1.0 s" in _last_error(f)
    assert f.step(1.0, h) == 0
    assert f.step(1.0, h) == DISCARD  # repeating a step is refused too
    assert f.step(1.0 + h, h) == 0


def test_supervisor_refuses_a_step_longer_than_its_sample_period(load):
    f = load("Supervisor").init({"sample_period": 2e-3})
    assert f.step(0.0, 3e-3) == DISCARD
    message = _last_error(f)
    assert "0.003" in message and "sample period 0.002" in message
    assert f.step(0.0, 2e-3) == 0


def test_motor_refuses_a_step_that_does_not_fit_its_sample_period(load):
    f = load("DCMotorDrive").init()
    assert f.step(0.0, 1.5e-4) == DISCARD
    assert "0.00015" in _last_error(f) and "T_s = 0.0001" in _last_error(f)
    assert f.step(0.0, 2e-4) == 0


def test_errors_are_not_delivered_without_logging_but_the_status_is(load):
    f = load("BicycleAcrobot", logging_on=False).init()
    f.set(tau=math.nan)
    assert f.step(0.0, 1e-3) == DISCARD
    assert f.log == []
    f.fmu.setDebugLogging(True, [])
    assert f.step(0.0, 1e-3) == DISCARD
    assert "input tau" in _last_error(f)
