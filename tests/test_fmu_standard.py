"""The FMI 2.0 standard to the letter: the stop time, FMU states before initialisation has ended,
the status inquiries, a host's rounding residue, the GUID and the resource location."""

from __future__ import annotations

from ctypes import byref, c_double, c_int, c_void_p
from pathlib import Path

import pytest

from conftest import last_error

OK, DISCARD, ERROR = 0, 2, 3
#: fmi2StatusKind
DO_STEP_STATUS, PENDING_STATUS, LAST_SUCCESSFUL_TIME, TERMINATED = 0, 1, 2, 3


def _setup(f, stop_time=None):
    """setupExperiment (start 0, the stop time if given), enter and exit initialisation mode."""
    f.fmu.setupExperiment(startTime=0.0, stopTime=stop_time)
    f.fmu.enterInitializationMode()
    f.fmu.exitInitializationMode()
    return f


# ----- 3. the stop time ------------------------------------------------------------------------
def test_a_step_past_the_stop_time_is_an_error(load):
    """stopTime = 0.01 s: a host that accumulates 100 steps of 0.1 ms gets there (its last bits off
    by far less than the tolerance of 1 ns); a step to 0.011 s or 0.511 s is fmi2Error with the reason."""
    f = _setup(load("DCMotorDrive"), stop_time=0.01)
    t = 0.0
    for _ in range(100):
        assert f.step(t, 1e-4) == OK, f.log
        t += 1e-4
    assert t != 0.01 and t == pytest.approx(0.01, abs=1e-15)
    assert f.step(t, 1e-3) == ERROR
    assert "ends past the stop time 0.01 s" in last_error(f)
    g = _setup(load("DCMotorDrive"), stop_time=0.01)
    assert g.step(0.0, 0.511) == ERROR and "past the stop time" in last_error(g)


def test_the_stop_time_tolerance_is_one_nanosecond(load):
    f = _setup(load("BicycleAcrobot"), stop_time=0.01)
    assert f.step(0.0, 0.01 + 0.9e-9) == OK, f.log
    g = _setup(load("BicycleAcrobot"), stop_time=0.01)
    assert g.step(0.0, 0.01 + 1.1e-9) == ERROR
    h = _setup(load("BicycleAcrobot"))  # no stop time: any length
    assert h.step(0.0, 0.511) == OK


def test_a_stop_time_before_the_start_time_is_refused(load):
    f = load("Sensors")
    status = f.raw("fmi2SetupExperiment")(c_void_p(f.fmu.component), 0, c_double(0.0), c_double(1.0), 1,
                                          c_double(0.5))
    assert status == ERROR and "before startTime" in last_error(f)


# ----- 4. FMU states before initialisation has ended ---------------------------------------------
@pytest.mark.parametrize("phase", ["instantiated", "initialization"])
def test_fmu_state_can_be_taken_and_set_before_initialisation_ends(load, phase):
    """Get, serialise, deserialise, set and free a state in the Instantiated and InitializationMode
    states; setting it returns the instance to the FMI state it was taken in, with its parameters."""
    f = load("BicycleAcrobot")
    if phase == "initialization":
        f.fmu.setupExperiment(startTime=0.0)
        f.fmu.enterInitializationMode()
    f.set(theta_p0=0.7)
    state = f.fmu.getFMUstate()
    data = f.fmu.serializeFMUstate(state)
    f.fmu.freeFMUstate(state)
    if phase == "instantiated":
        f.fmu.setupExperiment(startTime=0.0)
        f.fmu.enterInitializationMode()
    f.set(theta_p0=0.2)
    f.fmu.exitInitializationMode()
    assert f.step(0.0, 1e-3) == OK
    restored = f.fmu.deSerializeFMUstate(data)
    f.fmu.setFMUstate(restored)
    f.fmu.freeFMUstate(restored)
    assert f.step(0.0, 1e-3) == ERROR, "back in a state before stepping"
    assert f"not allowed in {'instantiated' if phase == 'instantiated' else 'initialization mode'}" in last_error(f)
    if phase == "instantiated":
        f.fmu.setupExperiment(startTime=0.0)
        f.fmu.enterInitializationMode()
    assert f.get("theta_p0") == 0.7
    f.fmu.exitInitializationMode()
    assert f.get("theta_p") == 0.7
    assert f.step(0.0, 1e-3) == OK


def test_a_state_taken_while_stepping_restores_step_mode_in_a_fresh_instance(load):
    """What fmusim's --initial-fmu-state-file does: instantiate, set a state saved after some steps,
    and step on from it without initialising (as the Reference-FMUs allow)."""
    a = _setup(load("DCMotorDrive"))
    a.set(tau_ref=4.0, omega_p=1.0)
    for k in range(20):
        assert a.step(k * 1e-4, 1e-4) == OK
    state = a.fmu.getFMUstate()
    data = a.fmu.serializeFMUstate(state)
    a.fmu.freeFMUstate(state)
    b = load("DCMotorDrive")
    restored = b.fmu.deSerializeFMUstate(data)
    b.fmu.setFMUstate(restored)
    b.fmu.freeFMUstate(restored)
    for f in (a, b):
        assert f.step(20e-4, 1e-4) == OK, f.log
    assert b.get("tau", "i_a", "v_a") == a.get("tau", "i_a", "v_a")
    assert abs(a.get("i_a")) > 0.5


# ----- 5. the status inquiries ---------------------------------------------------------------------
def _status(f, function, kind, ctype):
    value = ctype(-7)
    status = f.raw(function)(c_void_p(f.fmu.component), c_int(kind), byref(value))
    return status, value.value


def test_last_successful_time_and_terminated_after_a_discarded_step(load):
    """After a discarded doStep the host can ask where the FMU is (the time of its last good step)
    and whether it has terminated (no, until fmi2Terminate)."""
    f = _setup(load("DCMotorDrive"))
    for k in range(3):
        assert f.step(k * 1e-4, 1e-4) == OK
    assert f.step(3e-4, 1.37e-4) == DISCARD
    assert _status(f, "fmi2GetRealStatus", LAST_SUCCESSFUL_TIME, c_double) == (OK, pytest.approx(3e-4, abs=1e-18))
    assert _status(f, "fmi2GetBooleanStatus", TERMINATED, c_int) == (OK, 0)
    f.fmu.terminate()
    assert _status(f, "fmi2GetBooleanStatus", TERMINATED, c_int) == (OK, 1)


def test_status_kinds_of_an_asynchronous_step_are_discarded_with_a_reason(load):
    """fmi2DoStep never returns fmi2Pending here, so fmi2DoStepStatus and fmi2PendingStatus have no
    value: fmi2Discard, the reason logged, the value untouched (as the Reference-FMUs answer)."""
    f = _setup(load("Sensors"))
    assert _status(f, "fmi2GetStatus", DO_STEP_STATUS, c_int) == (DISCARD, -7)
    assert "fmi2GetStatus(fmi2DoStepStatus)" in last_error(f) and "fmi2Pending" in last_error(f)
    assert _status(f, "fmi2GetStringStatus", PENDING_STATUS, c_void_p)[0] == DISCARD
    assert _status(f, "fmi2GetIntegerStatus", LAST_SUCCESSFUL_TIME, c_int) == (DISCARD, -7)
    assert _status(f, "fmi2GetRealStatus", TERMINATED, c_double) == (DISCARD, -7.0)
    status = f.raw("fmi2GetRealStatus")(c_void_p(f.fmu.component), c_int(LAST_SUCCESSFUL_TIME), None)
    assert status == ERROR and "NULL value pointer" in last_error(f)


# ----- 6. a host's rounding residue ----------------------------------------------------------------
def test_the_drive_holds_through_a_rounding_residue_step(load):
    """OMSimulator's clock: 60,000 steps of 0.1 ms accumulate to 5.999999999999355 s, and the host
    steps the 6.45e-13 s left to reach 6 s. The drive takes that step (shorter than TIME_TOL = 1 ns)
    without integrating it: its outputs do not change, its time is the host's, and its next 0.1 ms
    step gives the numbers of a drive that never saw the residue."""
    from plant.tolerances import TIME_TOL

    t = 5.999999999999355
    residue = 6.0 - t
    assert 6e-13 < residue < 7e-13 < TIME_TOL
    a, b = load("DCMotorDrive"), load("DCMotorDrive")
    for f, start in ((a, t), (b, 0.0)):
        f.fmu.setupExperiment(startTime=start)
        f.fmu.enterInitializationMode()
        f.fmu.exitInitializationMode()
        f.set(tau_ref=3.0, omega_p=0.5)
    before = a.get("tau", "i_a", "v_a")
    assert a.step(t, residue) == OK, a.log
    assert a.get("tau", "i_a", "v_a") == before
    assert _status(a, "fmi2GetRealStatus", LAST_SUCCESSFUL_TIME, c_double) == (OK, 6.0)
    assert a.step(6.0, 1e-4) == OK and b.step(0.0, 1e-4) == OK
    assert a.get("tau", "i_a", "v_a") == b.get("tau", "i_a", "v_a")
    assert abs(a.get("i_a")) > 0.1


@pytest.mark.parametrize("name", ["BicycleAcrobot", "Supervisor", "Sensors"])
def test_the_other_fmus_take_a_rounding_residue_step(load, name):
    """The plant integrates the 6.45e-13 s, the Supervisor and the Sensors sample if an instant falls in
    it (none here): each returns fmi2OK and reaches 6 s; no output moves by more than 1e-10 (the plant's
    rates: its acceleration, below 10 rad/s^2 here, times 6.45e-13 s)."""
    t = 5.999999999999355
    f = load(name)
    f.fmu.setupExperiment(startTime=t)
    f.fmu.enterInitializationMode()
    f.fmu.exitInitializationMode()
    outputs = [v.name for v in f.md.modelVariables if v.causality == "output" and v.type == "Real"]
    before = f.get(*outputs)
    assert f.step(t, 6.0 - t) == OK, f.log
    assert _status(f, "fmi2GetRealStatus", LAST_SUCCESSFUL_TIME, c_double) == (OK, 6.0)
    assert f.get(*outputs) == pytest.approx(before, abs=1e-10)


def test_a_short_step_that_is_not_a_residue_is_still_refused(load):
    """2.3e-9 s is neither a residue (> TIME_TOL) nor T_s/m: refused, with the reason."""
    f = _setup(load("DCMotorDrive"))
    assert f.step(0.0, 2.3e-9) == DISCARD
    assert "step h = 2.3e-09 s is neither" in last_error(f)


# ----- 7. the GUID and the resource location -------------------------------------------------------
def _instantiate(f, guid, resources_uri, log):
    """A second instance of f's library by a raw fmi2Instantiate; the component or None."""
    from fmus.host import make_callbacks

    callbacks = make_callbacks(log)
    fn = f.fmu.dll.fmi2Instantiate
    fn.restype, fn.argtypes = c_void_p, None
    component = fn(b"second", c_int(1), guid, resources_uri, byref(callbacks), c_int(0), c_int(0))
    if component:
        f.fmu.dll.fmi2FreeInstance(c_void_p(component))
    return component


@pytest.mark.parametrize("guid", [None, b""], ids=["NULL", "empty"])
def test_a_null_or_empty_guid_is_refused(load, guid):
    f = load("Supervisor")
    log = []
    uri = Path(f.unzip_dir, "resources").as_uri().encode()
    assert _instantiate(f, guid, uri, log) is None
    assert f"fmuGUID is {'NULL' if guid is None else 'empty'}" in log[-1][3]


def test_a_wrong_guid_is_refused_after_a_good_instantiation(load, tmp_path):
    """The process already has a working instance (the script is loaded): a wrong GUID, and a
    resource location that does not exist, are each refused all the same."""
    f = _setup(load("BicycleAcrobot"))
    assert f.step(0.0, 1e-3) == OK
    uri = Path(f.unzip_dir, "resources").as_uri().encode()
    good = f.md.guid.encode()
    log = []
    assert _instantiate(f, good, uri, log) is not None, log
    assert _instantiate(f, b"{00000000-0000-0000-0000-00000000000f}", uri, log) is None
    assert "GUID {00000000-0000-0000-0000-00000000000f} does not match this FMU's " + f.md.guid in log[-1][3]
    missing = (tmp_path / "nowhere" / "resources").as_uri().encode()
    assert _instantiate(f, good, missing, log) is None
    assert "nowhere/resources is not a folder (No such file or directory)" in log[-1][3]
    assert _instantiate(f, b"{wrong}", missing, log) is None


def test_a_resources_folder_without_the_guid_is_refused(load, tmp_path):
    """A folder that is not this FMU's resources: the GUID cannot be checked, so no instance."""
    f = load("Sensors")
    (tmp_path / "resources").mkdir()
    for name in ("slavemodule.txt",):
        (tmp_path / "resources" / name).write_bytes(Path(f.unzip_dir, "resources", name).read_bytes())
    log = []
    assert _instantiate(f, f.md.guid.encode(), (tmp_path / "resources").as_uri().encode(), log) is None
    assert "guid.txt to check the GUID" in log[-1][3]
