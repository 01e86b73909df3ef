"""Bad inputs, parameters and steps: a refusal with a logged message naming the variable and value.

Inputs and steps are checked at doStep (fmi2Discard, the state unchanged); a parameter outside
its declared bounds when it is set (fmi2Error, the value not taken); parameters that do not fit
together at exitInitializationMode (fmi2Error, the instance stays in initialisation mode).
"""

from __future__ import annotations

import math

import pytest

from controller.sensors import RATE_ESTIMATORS

from conftest import last_error

DISCARD = 2
OUTPUTS = {"BicycleAcrobot": ("theta_b", "theta_p", "omega_b", "omega_p", "energy"),
           "DCMotorDrive": ("tau", "i_a", "v_a", "omega_m"), "Supervisor": ("tau_ref",),
           "Sensors": ("theta_b_m", "theta_p_m", "omega_b_m", "omega_p_m"), "TorqueActuator": ("tau",)}
H = {"BicycleAcrobot": 1e-3, "DCMotorDrive": 1e-4, "Supervisor": 1e-3, "Sensors": 1e-3, "TorqueActuator": 1e-4}


@pytest.mark.parametrize("model,name,value", [
    ("BicycleAcrobot", "tau", math.nan), ("BicycleAcrobot", "tau_d", math.inf),
    ("DCMotorDrive", "tau_ref", math.nan), ("DCMotorDrive", "omega_p", -math.inf),
    ("Supervisor", "theta_p", math.nan), ("Supervisor", "omega_b", math.inf),
    ("Sensors", "theta_b", math.nan), ("Sensors", "omega_p", -math.inf),
    ("TorqueActuator", "tau_ref", math.nan), ("TorqueActuator", "tau_ref", -math.inf),
])
def test_non_finite_input_is_discarded_and_leaves_the_state(load, model, name, value):
    f = load(model).init({"theta_b0": 0.1} if model == "BicycleAcrobot" else None)
    h = H[model]
    assert f.step(0.0, h) == 0
    before = f.get(*OUTPUTS[model])
    f.set(**{name: value})
    assert f.step(h, h) == DISCARD
    message = last_error(f)
    assert f"input {name}" in message and repr(value) in message
    assert f.get(*OUTPUTS[model]) == before  # no half-done step
    f.set(**{name: 0.0})
    assert f.step(h, h) == 0  # the instance stays usable


OUT_OF_BOUNDS = [
    ("BicycleAcrobot", "m_b", -1.0), ("BicycleAcrobot", "m_b", 1e308), ("BicycleAcrobot", "theta_b_lim", 0.0),
    ("BicycleAcrobot", "g", math.nan), ("BicycleAcrobot", "max_substep", 1e-300), ("BicycleAcrobot", "limit_model", 7),
    ("BicycleAcrobot", "I_p", -0.5), ("BicycleAcrobot", "theta_p0", math.inf),
    ("DCMotorDrive", "I_an", -1.0), ("DCMotorDrive", "T_s", 1e-12), ("DCMotorDrive", "L_a", math.inf),
    ("DCMotorDrive", "V_an", 1e308), ("DCMotorDrive", "control_mode", 0),
    ("Supervisor", "m_p", -2.0), ("Supervisor", "sample_period", 0.0), ("Supervisor", "kp", -1.0),
    ("Supervisor", "K_3", math.nan), ("Supervisor", "strategy", 9), ("Supervisor", "u0_mode", -1),
    ("Supervisor", "pfl_inertia", 3), ("Supervisor", "r", 1.5), ("Supervisor", "roa_b", 1e-11),
    ("Sensors", "imu_noise", -1e-3), ("Sensors", "sample_period", 0.0),
    ("Sensors", "rate_estimator", len(RATE_ESTIMATORS)), ("Sensors", "delay", -1), ("Sensors", "filter_time", math.nan),
    ("TorqueActuator", "T_tau", -1e-3), ("TorqueActuator", "sigma_tau", -0.5), ("TorqueActuator", "noise_period", 0.0),
    ("TorqueActuator", "seed", -1), ("TorqueActuator", "T_tau", math.nan),
]


def _set_status(f, name, value):
    """The fmi2Status of setting one parameter in its declared type."""
    from fmpy.fmi1 import FMICallException

    try:
        f.set(**{name: value})
        return 0
    except FMICallException as exc:
        return exc.status


@pytest.mark.parametrize("model,name,value", OUT_OF_BOUNDS)
def test_a_value_outside_the_declared_bounds_is_refused_when_set(load, model, name, value):
    """fmi2Error at once, naming the variable and its bounds; the value is not taken."""
    f = load(model)
    f.fmu.setupExperiment(startTime=0.0)
    f.fmu.enterInitializationMode()
    before = f.get(name)
    assert _set_status(f, name, value) == 3
    message = last_error(f)
    v = f.vars[name]
    assert f"({name})" in message and "outside its bounds" in message, message
    assert f"[{v.min!r}, {v.max!r}]".replace("'", "") in message.replace("'", ""), (message, v.min, v.max)
    assert f.get(name) == before
    f.fmu.exitInitializationMode()
    assert f.step(0.0, H[model]) == 0  # the defaults stand, the instance works


INCONSISTENT = [  # each value within its bounds, but not together with the others
    ("BicycleAcrobot", {"theta_b0": 1.0}, "beyond its limit"), ("BicycleAcrobot", {"hyst_on": 0.05}, "hyst_on"),
    ("DCMotorDrive", {"I_max": 40.0}, "I_demag"), ("DCMotorDrive", {"N_0": 3000.0}, "N_0"),
    ("Supervisor", {"K_2": -50.0}, "design_K is true"),
]


@pytest.mark.parametrize("model,values,text", INCONSISTENT)
def test_inconsistent_parameters_fail_exit_initialization_and_can_be_corrected(load, model, values, text):
    from fmpy.fmi1 import FMICallException

    f = load(model)
    f.fmu.setupExperiment(startTime=0.0)
    f.fmu.enterInitializationMode()
    f.set(**values)
    with pytest.raises(FMICallException) as exc:
        f.fmu.exitInitializationMode()
    assert exc.value.status == 3
    message = last_error(f)
    assert message.startswith("fmi2ExitInitializationMode: invalid parameters") and text in message, message
    assert f.step(0.0, H[model]) == 3  # still in initialization mode: no step
    assert "not allowed in initialization mode" in last_error(f)
    f.set(**{name: f.vars[name].start for name in values})  # corrected: back to the start values
    f.fmu.exitInitializationMode()
    assert f.step(0.0, H[model]) == 0


@pytest.mark.parametrize("model", sorted(H))
@pytest.mark.parametrize("h", [0.0, -1e-3, math.nan])
def test_zero_negative_or_nan_step_is_discarded(load, model, h):
    f = load(model).init()
    assert f.step(0.0, h) == DISCARD
    assert "step size" in last_error(f) and repr(h) in last_error(f)
    assert f.step(0.0, H[model]) == 0


@pytest.mark.parametrize("model", sorted(H))
def test_step_at_the_wrong_time_is_discarded(load, model):
    f = load(model).init(start_time=1.0)
    h = H[model]
    assert f.step(0.0, h) == DISCARD
    assert "t = 0.0 s" in last_error(f) and "at t = 1.0 s" in last_error(f)
    assert f.step(1.0, h) == 0
    assert f.step(1.0, h) == DISCARD  # repeating a step is refused too
    assert f.step(1.0 + h, h) == 0


def test_motor_refuses_a_step_that_does_not_fit_its_sample_period(load):
    """1.37e-4 s is neither m*T_s, T_s/m nor m*T_s + T_s/k (T_s = 1e-4 s)."""
    f = load("DCMotorDrive").init()
    assert f.step(0.0, 1.37e-4) == DISCARD
    assert "0.000137" in last_error(f) and "T_s = 0.0001" in last_error(f)
    assert f.step(0.0, 2e-4) == 0


def test_errors_reach_the_logger_even_with_logging_off(load):
    """loggingOn switches debug messages; a refusal's reason always reaches the host."""
    f = load("BicycleAcrobot", logging_on=False).init()
    f.set(tau=math.nan)
    assert f.step(0.0, 1e-3) == DISCARD
    assert "input tau" in last_error(f)
