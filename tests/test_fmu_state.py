"""FMU state get/set and (de)serialisation carry the whole internal state, bit for bit."""

from __future__ import annotations

import math

import pytest

CASES = {
    "BicycleAcrobot": ({"theta_b0": 0.4, "theta_p0": -1.5, "omega_p0": -3.0},
                       lambda f, t: f.set(tau=30.0 * math.sin(4 * t), tau_d=5.0 * math.cos(t)),
                       ("theta_b", "theta_p", "omega_b", "omega_p", "at_limit_b", "at_limit_p", "energy"), 1e-3),
    "DCMotorDrive": ({}, lambda f, t: f.set(tau_ref=15.0 * math.sin(30 * t), omega_p=3.0 * math.sin(7 * t)),
                     ("tau", "i_a", "v_a", "omega_m"), 2.5e-5),
    "Supervisor": ({"strategy": 2}, lambda f, t: f.set(theta_b=0.3 * math.sin(3 * t), theta_p=2.0 * math.sin(5 * t),
                                                       omega_b=0.9 * math.cos(3 * t), omega_p=10 * math.cos(5 * t)),
                   ("tau_ref", "mode"), 2.5e-4),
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
    f = load(model).init(params)
    _, t = _run(f, drive, outputs, 0.0, h, 150)
    state = f.fmu.getFMUstate()
    first, t_end = _run(f, drive, outputs, t, h, 200)
    f.fmu.setFMUstate(state)
    again, _ = _run(f, drive, outputs, t, h, 200)
    assert again == first
    # a serialised state restores into another instance of the same FMU
    blob = f.fmu.serializeFMUstate(state)
    f.fmu.freeFMUstate(state)
    other = load(model).init(params)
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
