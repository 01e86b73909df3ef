"""FMU state get/set and (de)serialisation carry the whole internal state, bit for bit."""

from __future__ import annotations

import math

import pytest

from conftest import last_error

CASES = {
    "BicycleAcrobot": ({"theta_b0": 0.4, "theta_p0": -1.5, "omega_p0": -3.0},
                       lambda f, t: f.set(tau=30.0 * math.sin(4 * t), tau_d=5.0 * math.cos(t)),
                       ("theta_b", "theta_p", "omega_b", "omega_p", "at_limit_b", "at_limit_p", "energy"), 1e-3),
    "DCMotorDrive": ({}, lambda f, t: f.set(tau_ref=15.0 * math.sin(30 * t), omega_p=3.0 * math.sin(7 * t)),
                     ("tau", "i_a", "v_a", "omega_m"), 2.5e-5),
    "Supervisor": ({"strategy": 2}, lambda f, t: f.set(theta_b=0.3 * math.sin(3 * t), theta_p=2.0 * math.sin(5 * t),
                                                       omega_b=0.9 * math.cos(3 * t), omega_p=10 * math.cos(5 * t)),
                   ("tau_ref", "mode"), 2.5e-4),
    # noise, a drifting bias, the filtered difference estimate and a delay queue
    "Sensors": ({"imu_drift": 1e-3, "delay": 3, "gyro_noise": 0.01, "rate_estimator": 2},
                lambda f, t: f.set(theta_b=0.3 * math.sin(3 * t), theta_p=2.0 * math.sin(5 * t),
                                   omega_b=0.9 * math.cos(3 * t), omega_p=10 * math.cos(5 * t)),
                ("theta_b_m", "theta_p_m", "omega_b_m", "omega_p_m"), 2.5e-4),
    # the lag's state and the held torque, with noise
    "TorqueActuator": ({"T_tau": 2e-3, "sigma_tau": 1.0, "seed": 3},
                       lambda f, t: f.set(tau_ref=15.0 * math.sin(30 * t)), ("tau", "tau_lag"), 2.5e-4),
    # the learned throw carries its identification (normal equations) and learning in the state
    "Supervisor/learned_throw": ({"strategy": 6},
                                 lambda f, t: f.set(theta_b=0.5 * math.sin(3 * t), theta_p=1.8 * math.sin(5 * t),
                                                    omega_b=1.5 * math.cos(3 * t), omega_p=9 * math.cos(5 * t)),
                                 ("tau_ref", "mode"), 1e-3),
}


def _run(f, drive, outputs, t, h, n):
    rows = []
    for _ in range(n):
        drive(f, t)
        assert f.step(t, h) == 0, f.log
        t += h
        rows.append(f.get(*outputs))
    return rows, t


@pytest.mark.parametrize("model", sorted(CASES))
def test_save_step_restore_step_is_bit_identical(load, model):
    params, drive, outputs, h = CASES[model]
    f = load(model.split("/")[0]).init(params)
    _, t = _run(f, drive, outputs, 0.0, h, 150)
    state = f.fmu.getFMUstate()
    first, t_end = _run(f, drive, outputs, t, h, 200)
    f.fmu.setFMUstate(state)
    again, _ = _run(f, drive, outputs, t, h, 200)
    assert again == first
    # a serialised state restores into another instance of the same FMU
    blob = f.fmu.serializeFMUstate(state)
    f.fmu.freeFMUstate(state)
    other = load(model.split("/")[0]).init(params)
    copied = other.fmu.deSerializeFMUstate(blob)
    other.fmu.setFMUstate(copied)
    other.fmu.freeFMUstate(copied)
    third, _ = _run(other, drive, outputs, t, h, 200)
    assert third == first
    # the clock is part of the state: the restored instance continues from t, not t_end
    assert other.step(t_end + 10 * h, h) == 2
    assert "FMU is at t" in other.log[-1][3]


def test_restored_state_includes_the_clock(load):
    f = load("BicycleAcrobot").init()
    assert f.step(0.0, 1e-3) == 0
    state = f.fmu.getFMUstate()
    assert f.step(1e-3, 1e-3) == 0
    f.fmu.setFMUstate(state)
    assert f.step(1e-3, 1e-3) == 0  # the clock went back with the state
    f.fmu.freeFMUstate(state)


def _deserialize_status(f, data: bytes):
    """(status of fmi2DeSerializeFMUstate, the state or None)."""
    from fmpy.fmi1 import FMICallException

    try:
        return 0, f.fmu.deSerializeFMUstate(data)
    except FMICallException as exc:
        return exc.status, None


def _outputs(f):
    return f.get("theta_b", "theta_p", "omega_b", "omega_p", "at_limit_b", "at_limit_p")


@pytest.fixture
def stepped_plant(load):
    f = load("BicycleAcrobot").init({"theta_b0": 0.1, "theta_p0": 0.5})
    for k in range(10):
        assert f.step(k * 1e-3, 1e-3) == 0
    return f


def test_state_bytes_have_a_versioned_header_naming_the_fmu(stepped_plant):
    from fmpy import read_model_description

    f = stepped_plant
    state = f.fmu.getFMUstate()
    data = bytes(f.fmu.serializeFMUstate(state))
    f.fmu.freeFMUstate(state)
    guid = read_model_description(str(f.path)).guid.encode()
    assert data.startswith(b"ACROBIKE\x02\x00") and b"BicycleAcrobot" in data[:40] and guid in data[:100]
    assert b"pickle" not in data and b"\x80\x04" not in data[:20]


def test_a_pickle_payload_never_runs_and_the_state_is_unchanged(stepped_plant, tmp_path):
    import os
    import pickle

    marker = tmp_path / "pwned"

    class Payload:
        def __reduce__(self):
            return os.system, (f"touch {marker}",)

    f = stepped_plant
    before = _outputs(f)
    status, state = _deserialize_status(f, pickle.dumps(Payload()))
    if state is not None:  # a library that accepts the bytes must refuse them at setFMUstate
        from fmpy.fmi1 import FMICallException

        with pytest.raises(FMICallException):
            f.fmu.setFMUstate(state)
        status = 3
    assert status == 3 and not marker.exists()
    assert "not a state of this FMU" in last_error(f)
    assert _outputs(f) == before


def test_another_fmus_state_is_refused(load, stepped_plant):
    sup = load("Supervisor").init()
    assert sup.step(0.0, 1e-3) == 0
    state = sup.fmu.getFMUstate()
    data = bytes(sup.fmu.serializeFMUstate(state))
    sup.fmu.freeFMUstate(state)
    f = stepped_plant
    before = _outputs(f)
    status, state = _deserialize_status(f, data)
    if state is not None:
        status = int(f.fmu.fmi2SetFMUstate(f.fmu.component, state))
    assert status == 3 and _outputs(f) == before
    assert "it belongs to 'Supervisor', this is 'BicycleAcrobot'" in last_error(f)


@pytest.mark.parametrize("damage", ["truncated", "garbage", "one byte changed", "empty", "other instance's guid"])
def test_damaged_state_bytes_are_refused(stepped_plant, damage):
    f = stepped_plant
    state = f.fmu.getFMUstate()
    data = bytearray(f.fmu.serializeFMUstate(state))
    f.fmu.freeFMUstate(state)
    if damage == "truncated":
        data = data[: len(data) // 2]
    elif damage == "garbage":
        data = bytearray(b"\x00\xff" * 100)
    elif damage == "one byte changed":
        data[len(data) // 2] ^= 0x01
    elif damage == "empty":
        data = bytearray()
    else:
        start = data.index(b"{")
        data[start + 1] = ord("0") if data[start + 1] != ord("0") else ord("1")
    before = _outputs(f)
    status, state = _deserialize_status(f, bytes(data))
    assert status == 3 and state is None, damage
    assert "not a state of this FMU" in last_error(f)
    assert _outputs(f) == before
    assert f.step(10e-3, 1e-3) == 0  # and it carries on
