"""What FMI 2.0 promises a host: the calling sequence, declared bounds, finite outputs,
explicit switches, any communication step."""

from __future__ import annotations

import math
import time
import xml.etree.ElementTree as ET
import zipfile

import pytest
from fmpy.fmi1 import FMICallException

from conftest import last_error

ERROR, DISCARD = 3, 2
H = {"BicycleAcrobot": 1e-3, "DCMotorDrive": 1e-4, "Supervisor": 1e-3, "Sensors": 1e-3, "TorqueActuator": 1e-4}
MODELS = sorted(H)


def _status(call, *args, **kwargs):
    try:
        call(*args, **kwargs)
        return 0
    except FMICallException as exc:
        return exc.status


# ----- point 7: the FMI 2.0 calling sequence ------------------------------------------------
@pytest.mark.parametrize("model", MODELS)
def test_calls_out_of_sequence_are_errors(load, model):
    f = load(model).init()
    fixed = {"BicycleAcrobot": "m_p", "DCMotorDrive": "L_a", "Supervisor": "kp", "Sensors": "imu_noise",
             "TorqueActuator": "T_tau"}[model]
    assert _status(f.set, **{fixed: 1.0}) == ERROR
    assert f"({fixed}) is a fixed parameter: set it before fmi2ExitInitializationMode" in last_error(f)
    assert _status(f.fmu.setupExperiment, None, 0.0) == ERROR
    assert "fmi2SetupExperiment is not allowed in step mode" in last_error(f)
    assert _status(f.fmu.enterInitializationMode) == ERROR
    assert "fmi2EnterInitializationMode is not allowed in step mode" in last_error(f)
    assert f.step(0.0, H[model]) == 0  # none of these changed anything
    f.fmu.terminate()
    assert f.step(H[model], H[model]) == ERROR
    assert "fmi2DoStep is not allowed in terminated" in last_error(f)
    first_input = next(v.name for v in f.md.modelVariables if v.causality == "input")
    assert _status(f.set, **{first_input: 0.0}) == ERROR
    f.fmu.reset()  # back to instantiated: a new run is possible
    f.init()
    assert f.step(0.0, H[model]) == 0


def test_a_fixed_parameter_set_during_initialisation_is_taken(load):
    f = load("BicycleAcrobot")
    f.fmu.setupExperiment(startTime=0.0)
    f.set(theta_p0=0.25)  # instantiated
    f.fmu.enterInitializationMode()
    f.set(theta_b0=0.1)  # initialization mode
    f.fmu.exitInitializationMode()
    assert f.get("theta_b", "theta_p") == (0.1, 0.25)


# ----- point 8: every parameter declared with bounds; no step runs unbounded ---------------
@pytest.mark.parametrize("model", MODELS)
def test_every_parameter_has_declared_bounds_around_its_start(fmu_paths, model):
    with zipfile.ZipFile(fmu_paths[model]) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    for sv in root.find("ModelVariables"):
        if sv.get("causality") != "parameter" or sv.find("Boolean") is not None:
            continue
        el = sv[0]
        lo, hi, start = (float(el.get(k)) for k in ("min", "max", "start"))
        assert math.isfinite(lo) and math.isfinite(hi) and lo <= start <= hi, (sv.get("name"), lo, start, hi)


@pytest.mark.parametrize("model, values, h, text", [
    ("BicycleAcrobot", {"max_substep": 1e-7}, 1.0, "would need 10000000 RK4 sub-steps"),
    ("DCMotorDrive", {"T_s": 1e-6}, 1.0, "spans 1000000 current-loop samples"),
    ("Supervisor", {"sample_period": 1e-6}, 1.0, "spans 1000000 samples"),
])
def test_a_step_that_would_need_too_many_sub_steps_is_refused_at_once(load, model, values, h, text):
    f = load(model).init(values)
    start = time.perf_counter()
    assert f.step(0.0, h) == DISCARD
    assert time.perf_counter() - start < 1.0
    assert text in last_error(f) and "at most 100000" in last_error(f)
    small = values.get("max_substep") or values.get("T_s") or values["sample_period"]
    assert f.step(0.0, 100 * small) == 0


# ----- point 9: every output finite ---------------------------------------------------------
@pytest.mark.parametrize("model, inputs, text", [
    ("DCMotorDrive", {"omega_p": 1e308}, "output tau would be -inf"),
    ("BicycleAcrobot", {"tau": 1e300}, "the state became non-finite"),
    ("BicycleAcrobot", {"tau": 1e300, "limit_model": 0}, "output theta_b would be nan"),
])
def test_a_step_that_would_give_a_non_finite_output_is_discarded(load, model, inputs, text):
    parameters = {k: v for k, v in inputs.items() if k == "limit_model"}
    inputs = {k: v for k, v in inputs.items() if k != "limit_model"}
    f = load(model).init(parameters)
    h = H[model]
    assert f.step(0.0, h) == 0
    outs = [v.name for v in f.md.modelVariables if v.causality == "output" and v.type == "Real"]
    before = f.get(*outs)
    f.set(**inputs)
    assert f.step(h, h) == DISCARD
    message = last_error(f)
    assert text in message, message
    assert f.get(*outs) == before
    assert all(math.isfinite(v) for v in before)
    f.set(**{name: 0.0 for name in inputs})
    assert f.step(h, h) == 0  # from the kept state, at the kept time


# ----- point 10: explicit switches ------------------------------------------------------------
def test_balance_and_torque_limit_are_explicit_switches(load):
    inside = {"theta_b": 0.001, "theta_p": 0.002, "omega_b": 0.0, "omega_p": 0.0}  # in the region of attraction
    modes = {}
    for balance in (True, False):
        f = load("Supervisor").init({"balance": balance})
        f.set(**inside)
        assert f.step(0.0, 1e-3) == 0
        modes[balance] = f.get("mode")
    assert modes == {True: 3, False: 1}
    f = load("Supervisor").init({"strategy": 1, "limit_torque": True, "tau_max": 5.0})
    f.set(theta_b=0.05)
    assert f.step(0.0, 1e-3) == 0 and f.get("tau_ref") == 5.0
    g = load("Supervisor").init({"strategy": 1, "tau_max": 5.0})  # limit_torque false: no clipping
    g.set(theta_b=0.05)
    assert g.step(0.0, 1e-3) == 0 and g.get("tau_ref") > 40.0


def test_the_integer_options_of_the_pd_reach_the_law_through_the_fmu(load):
    """pfl_inertia 2 (the listings' J_tot) and u0_mode 3 (tanh) set as FMI Integers give the law's torque."""
    from controller import ControllerParams, Supervisor, laws

    x = {"theta_b": 0.3, "theta_p": 1.0, "omega_b": -0.4, "omega_p": 1.1}
    torques = {}
    for inertia, u0_mode in ((1, 0), (2, 0), (2, 3)):
        f = load("Supervisor").init({"balance": False, "pfl_inertia": inertia, "u0_mode": u0_mode, "u0_limit": 2.0})
        f.set(**x)
        assert f.step(0.0, 1e-3) == 0
        expected = laws.pfl_pd_law(Supervisor(ControllerParams(
            pfl_inertia={1: "eq3_19", 2: "listing"}[inertia], u0_mode={0: "zero", 3: "tanh"}[u0_mode],
            u0_limit=2.0)).constants, tuple(x.values()))
        torques[inertia, u0_mode] = f.get("tau_ref")
        assert torques[inertia, u0_mode] == pytest.approx(expected, rel=1e-12)
    assert len(set(torques.values())) == 3, "each option changes the torque"


def test_the_region_of_attraction_cannot_be_abused_as_a_switch(load):
    f = load("Supervisor")
    f.fmu.setupExperiment(startTime=0.0)
    f.fmu.enterInitializationMode()
    assert _status(f.set, roa_b=math.radians(1e-9)) == ERROR
    assert "outside its bounds" in last_error(f)


# ----- point 11: any communication step -----------------------------------------------------
@pytest.mark.parametrize("model", MODELS)
def test_simulate_fmu_with_its_defaults_reaches_the_stop_time(fmu_paths, model):
    import fmpy

    messages = []
    result = fmpy.simulate_fmu(str(fmu_paths[model]), logger=lambda *m: messages.append(m))
    stop = fmpy.read_model_description(str(fmu_paths[model])).defaultExperiment.stopTime
    assert result["time"][-1] == pytest.approx(float(stop)) and len(result) > 100
    assert messages == []


def test_the_supervisor_samples_inside_long_and_uneven_steps(load):
    """Steps of 2.5, 0.5, 7 and 1 ms give the samples of 1 ms steps at every n*sample_period."""
    x = {"theta_b": 0.3, "theta_p": 0.1, "omega_b": 0.5, "omega_p": 1.0}
    uneven, regular = load("Supervisor").init({"strategy": 3}), load("Supervisor").init({"strategy": 3})
    uneven.set(**x)
    regular.set(**x)
    t = 0.0
    for h in (2.5e-3, 0.5e-3, 7e-3, 1e-3):
        assert uneven.step(t, h) == 0
        t += h
    for k in range(11):
        assert regular.step(k * 1e-3, 1e-3) == 0
    assert uneven.get("tau_ref", "mode") == regular.get("tau_ref", "mode")


def test_a_step_across_the_push_is_split_at_its_edges(load):
    """The plant's push (disturbance_*) acts over its own interval whatever the host's step: one 20 ms
    step equals the Python plant stepped over the three pieces, bit for bit, and the push adds to tau_d."""
    from plant import BicyclePlant

    push = {"disturbance_magnitude": 5.1, "disturbance_start": 0.0123, "disturbance_duration": 0.0031}
    f = load("BicycleAcrobot").init({"theta_b0": 0.0, **push})
    f.set(tau_d=0.5)
    assert f.step(0.0, 0.02) == 0
    ref = BicyclePlant()
    ref.reset(0.0, 0.0)
    for length, tau_d in ((0.0123, 0.5), (0.0031, 5.6), (0.02 - 0.0123 - 0.0031, 0.5)):
        ref.step(length, 0.0, tau_d)
    assert f.get("theta_b", "theta_p", "omega_b", "omega_p") == pytest.approx(ref.x, rel=1e-12, abs=1e-15)
    without = BicyclePlant()
    without.reset(0.0, 0.0)
    without.step(0.02, 0.0, 0.5 + 5.1)
    assert abs(f.get("omega_b") - without.x[2]) > 1e-3


def test_variable_steps_of_the_plant_and_the_drive(load):
    from plant import BicyclePlant

    f = load("BicycleAcrobot").init({"theta_b0": 0.0, "theta_p0": 0.5})
    ref = BicyclePlant()
    ref.reset(0.0, 0.5)
    t = 0.0
    for h in (1e-4, 3.7e-4, 1.3e-3, 2e-3, 5e-5):
        f.set(tau=20.0)
        assert f.step(t, h) == 0
        ref.step(h, 20.0)
        t += h
    assert f.get("theta_b", "theta_p", "omega_b", "omega_p") == ref.x
    d = load("DCMotorDrive").init()
    d.set(tau_ref=5.0)
    t = 0.0
    for h in (1e-4, 5e-4, 5e-5, 5e-5, 2.5e-5, 2.5e-5, 2.5e-5):  # multiples and fractions of T_s
        assert d.step(t, h) == 0
        t += h
    assert d.step(t, 1.37e-4) == DISCARD
    assert "neither an integer multiple nor an integer fraction of T_s = 0.0001 s, nor a sum m*T_s + T_s/k" \
        in last_error(d)


def test_the_drive_takes_a_multiple_plus_a_fraction_of_t_s_in_two_pieces(load):
    """1.5e-4 s = T_s + T_s/2 (T_s = 1e-4 s): the drive integrates it as those two steps, bit for bit,
    and (T_s/2 away from its grid) the next steps still sample at n*T_s."""
    a, b = load("DCMotorDrive").init(), load("DCMotorDrive").init()
    t = 0.0
    for k in range(6):
        for f in (a, b):
            f.set(tau_ref=5.0 * math.sin(40 * t), omega_p=2.0)
        assert a.step(t, 1.5e-4) == 0, a.log
        assert b.step(t, 1e-4) == 0 and b.step(t + 1e-4, 5e-5) == 0
        t = (k + 1) * 1.5e-4
    assert a.get("tau", "i_a", "v_a", "omega_m") == b.get("tau", "i_a", "v_a", "omega_m")
    assert abs(a.get("i_a")) > 0.1, "the drive drives"


@pytest.mark.parametrize("model", MODELS)
def test_variable_communication_steps_are_declared(fmu_paths, model):
    with zipfile.ZipFile(fmu_paths[model]) as z:
        cs = ET.fromstring(z.read("modelDescription.xml")).find("CoSimulation")
    assert cs.get("canHandleVariableCommunicationStepSize") == "true"


def test_a_wrong_guid_is_refused_at_instantiation(fmu_paths, tmp_path):
    import zipfile as zf

    from fmpy.fmi2 import FMU2Slave

    from fmus.host import make_callbacks

    with zf.ZipFile(fmu_paths["BicycleAcrobot"]) as z:
        z.extractall(tmp_path)
    log = []
    f = FMU2Slave(guid="{00000000-0000-0000-0000-000000000001}", unzipDirectory=str(tmp_path),
                  modelIdentifier="BicycleAcrobot", instanceName="wrong")
    with pytest.raises(Exception, match="Failed to instantiate"):
        f.instantiate(callbacks=make_callbacks(log))
    assert "GUID {00000000-0000-0000-0000-000000000001} does not match this FMU's" in log[-1][3]


# ----- display units: angles shown in degrees ------------------------------------------------
@pytest.mark.parametrize("name", ["BicycleAcrobot", "DCMotorDrive", "Supervisor", "Sensors"])  # TorqueActuator: none
def test_angles_and_rates_carry_degrees_as_their_display_unit(fmu_paths, name):
    from fmpy import read_model_description

    md = read_model_description(str(fmu_paths[name]))
    units = {u.name: {d.name: d.factor for d in u.displayUnits} for u in md.unitDefinitions}
    shown = {"rad": "deg", "rad/s": "deg/s"}
    angular = [v for v in md.modelVariables if (v.unit or (v.declaredType and v.declaredType.unit)) in shown]
    assert angular, "every FMU has an angle or a rate"
    for v in angular:
        unit = v.unit or v.declaredType.unit
        assert v.displayUnit == shown[unit], v.name
        assert units[unit] == {shown[unit]: pytest.approx(180.0 / math.pi, rel=1e-15)}
