"""The FMI 2.0 state machine of a co-simulation FMU, call by call: each function called in each
state an instance can be in, against the table of the Reference-FMUs' fmi2Functions.c (its
MASK_fmi2* masks, the FMI 2.0 standard's state table); and Integer values that do not fit in
fmi2Integer."""

from __future__ import annotations

import gc
from ctypes import byref, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p

import pytest

from conftest import last_error

OK, DISCARD, ERROR = 0, 2, 3
I, INIT, STEP, TERM = "instantiated", "initialization mode", "step mode", "terminated"
ALL = {I, INIT, STEP, TERM}

#: the states each call is allowed in (Reference-FMUs' masks; stepFailed and stepCanceled are not
#: reachable here, fmi2Error's state is not tracked)
ALLOWED = {
    "fmi2SetDebugLogging": ALL,
    "fmi2SetupExperiment": {I},
    "fmi2EnterInitializationMode": {I},
    "fmi2ExitInitializationMode": {INIT},
    "fmi2Terminate": {STEP},
    "fmi2Reset": ALL,
    "fmi2GetReal": {INIT, STEP, TERM},
    "fmi2GetInteger": {INIT, STEP, TERM},
    "fmi2GetBoolean": {INIT, STEP, TERM},
    "fmi2GetString": {INIT, STEP, TERM},
    "fmi2SetReal": {I, INIT, STEP},
    "fmi2SetInteger": {I, INIT, STEP},
    "fmi2SetBoolean": {I, INIT, STEP},
    "fmi2SetString": {I, INIT, STEP},
    "fmi2GetFMUstate": ALL,
    "fmi2SetFMUstate": ALL,
    "fmi2GetDirectionalDerivative": {INIT, STEP, TERM},
    "fmi2SetRealInputDerivatives": {I, INIT, STEP},
    "fmi2GetRealOutputDerivatives": {STEP, TERM},
    "fmi2DoStep": {STEP},
    "fmi2CancelStep": set(),  # stepInProgress only, which fmi2DoStep never leaves an instance in
    "fmi2GetStatus": {STEP, TERM},
    "fmi2GetRealStatus": {STEP, TERM},
    "fmi2GetIntegerStatus": {STEP, TERM},
    "fmi2GetBooleanStatus": {STEP, TERM},
    "fmi2GetStringStatus": {STEP, TERM},
}

#: the status of an allowed call with these arguments on the plant (its reason is then not the state machine)
WHEN_ALLOWED = {
    "fmi2SetInteger": ERROR, "fmi2GetBoolean": ERROR, "fmi2GetString": ERROR, "fmi2SetBoolean": ERROR,  # tau is Real
    "fmi2SetString": ERROR,
    "fmi2GetDirectionalDerivative": ERROR, "fmi2SetRealInputDerivatives": ERROR,  # not supported
    "fmi2GetRealOutputDerivatives": ERROR,
    "fmi2GetStatus": DISCARD, "fmi2GetIntegerStatus": DISCARD, "fmi2GetStringStatus": DISCARD,  # no such status
}


def _in_state(load, state):
    f = load("BicycleAcrobot")
    if state != I:
        f.fmu.setupExperiment(startTime=0.0)
        f.fmu.enterInitializationMode()
    if state in (STEP, TERM):
        f.fmu.exitInitializationMode()
        assert f.step(0.0, 1e-3) == OK
    if state == TERM:
        f.fmu.terminate()
    return f


def _call(f, function):
    """``function`` on the plant with valid arguments (vr: tau, at_limit_b)."""
    c = c_void_p(f.fmu.component)
    raw = f.raw(function)
    tau, at_limit = (c_uint * 1)(f.vars["tau"].valueReference), (c_uint * 1)(f.vars["at_limit_b"].valueReference)
    real, integer = (c_double * 1)(0.0), (c_int * 1)(0)
    one = c_size_t(1)
    if function == "fmi2SetDebugLogging":
        return raw(c, 1, c_size_t(0), None)
    if function == "fmi2SetupExperiment":
        return raw(c, 0, c_double(0.0), c_double(0.0), 0, c_double(0.0))
    if function in ("fmi2GetReal", "fmi2SetReal"):
        return raw(c, tau, one, real)
    if function in ("fmi2GetInteger", "fmi2SetInteger"):
        return raw(c, at_limit if function == "fmi2GetInteger" else tau, one, integer)
    if function in ("fmi2GetBoolean", "fmi2SetBoolean"):
        return raw(c, tau, one, integer)
    if function in ("fmi2GetString", "fmi2SetString"):
        return raw(c, tau, one, (c_char_p * 1)(b"x"))
    if function == "fmi2GetFMUstate":
        state = c_void_p()
        status = raw(c, byref(state))
        f.fmu.freeFMUstate(state)
        return status
    if function == "fmi2SetFMUstate":
        state = c_void_p()
        assert f.raw("fmi2GetFMUstate")(c, byref(state)) == OK, f.log
        status = raw(c, state)
        f.fmu.freeFMUstate(state)
        return status
    if function == "fmi2GetDirectionalDerivative":
        return raw(c, tau, one, tau, one, real, (c_double * 1)())
    if function in ("fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives"):
        return raw(c, tau, one, (c_int * 1)(1), real)
    if function == "fmi2DoStep":
        return raw(c, c_double(1e-3), c_double(1e-3), 1)
    if function.endswith("Status"):
        kind = {"fmi2GetRealStatus": 2, "fmi2GetBooleanStatus": 3}.get(function, 0)
        return raw(c, c_int(kind), byref(c_double() if function == "fmi2GetRealStatus" else c_void_p()))
    return raw(c)  # EnterInitializationMode, ExitInitializationMode, Terminate, Reset, CancelStep


@pytest.mark.parametrize("state", [I, INIT, STEP, TERM])
def test_every_call_in_every_state_follows_the_fmi2_state_table(load, state):
    """Refused: fmi2Error, the reason "<call> is not allowed in <state>" logged. Allowed: the call's
    own answer, and no such reason."""
    wrong = []
    for function, states in ALLOWED.items():
        f = _in_state(load, state)
        f.log.clear()
        status = _call(f, function)
        refused = any("(FMI 2.0 state machine)" in m[3] for m in f.log)
        if state in states:
            expected = WHEN_ALLOWED.get(function, OK)
            if refused or status != expected:
                wrong.append((function, "allowed", status, f.log[-1:]))
        elif not (status == ERROR and refused and f"{function} is not allowed in {state}" in last_error(f)):
            wrong.append((function, "refused", status, f.log[-1:]))
    assert not wrong, wrong


def test_get_real_right_after_instantiate_is_an_error(load):
    f = load("BicycleAcrobot")
    value = (c_double * 1)(-7.0)
    vr = (c_uint * 1)(f.vars["theta_b"].valueReference)
    assert f.raw("fmi2GetReal")(c_void_p(f.fmu.component), vr, c_size_t(1), value) == ERROR
    assert last_error(f) == "fmi2GetReal is not allowed in instantiated (FMI 2.0 state machine)"
    assert value[0] == -7.0
    f.fmu.setupExperiment(startTime=0.0)
    f.fmu.enterInitializationMode()
    assert f.get("theta_b") == pytest.approx(0.0873, abs=1e-4)  # calculated from the start values


def _attributes(o) -> dict:
    """An object's own attributes (no __getattr__: ctypes' library loaders load a library by name); none for an
    object whose type reserves a __dict__ it does not have (asyncio's C futures)."""
    try:
        d = getattr(type(o), "__dictoffset__", 0) and object.__getattribute__(o, "__dict__")
    except AttributeError:
        return {}
    return d if isinstance(d, dict) else {}


def _slave(f):
    """The Python slave behind an instance (the FMU runs in this interpreter)."""
    found = [o for o in gc.get_objects()
             if "_values" in _attributes(o) and _attributes(o).get("instance_name") == f.name]
    assert len(found) == 1
    return found[0]


@pytest.mark.parametrize("value", [2**31, -2**31 - 1, 2**40, 2**70])
def test_an_integer_that_does_not_fit_in_fmi2_integer_is_an_error(load, value):
    """No output or parameter can exceed 32 bits through the FMI calls (the Integer variables are
    codes in [-1, 2] and fmi2SetInteger passes fmi2Integer), so the slave's value is put there
    directly: fmi2GetInteger refuses it with the reason, instead of a truncated number."""
    f = _in_state(load, STEP)
    getter = f.raw("fmi2GetInteger")
    vrs = (c_uint * 2)(f.vars["at_limit_b"].valueReference, f.vars["limit_model"].valueReference)
    out = (c_int * 2)(-7, -7)
    assert getter(c_void_p(f.fmu.component), vrs, c_size_t(2), out) == OK
    assert list(out) == [f.get("at_limit_b"), 1]
    _slave(f)._values["limit_model"] = value
    out = (c_int * 2)(-7, -7)
    assert getter(c_void_p(f.fmu.component), vrs, c_size_t(2), out) == ERROR
    assert f"value reference {vrs[1]} = {value} does not fit in fmi2Integer" in last_error(f)
    _slave(f)._values["limit_model"] = 2**31 - 1  # the largest that fits
    assert getter(c_void_p(f.fmu.component), vrs, c_size_t(2), out) == OK and out[1] == 2**31 - 1

