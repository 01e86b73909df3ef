"""Several instances in one process, re-instantiation and fmi2Reset."""

from __future__ import annotations

import math

from fmus import Fmu
from plant import BicyclePlant, PlantParams

OUT = ("theta_b", "theta_p", "omega_b", "omega_p", "at_limit_b", "at_limit_p", "energy")


def _drive(f, n=200, h=1e-3, t0=0.0, gain=20.0):
    t = t0
    for _ in range(n):
        f.set(tau=gain * math.sin(5 * t))
        assert f.step(t, h) == 0, f.log
        t += h
    return f.get(*OUT)


def test_interleaved_instances_are_independent(load):
    a = load("BicycleAcrobot", "a").init({"m_p": 4.0, "theta_b0": 0.2})
    b = load("BicycleAcrobot", "b").init({"m_p": 6.0, "theta_b0": -0.1, "limit_model": 2})
    sup = [load("Supervisor", f"s{i}").init({"strategy": s}) for i, s in enumerate((1, 3))]
    mot = [load("DCMotorDrive", f"m{i}").init({"control_mode": c}) for i, c in enumerate((1, 2))]
    ra = BicyclePlant(PlantParams(m_p=4.0), "thesis")
    ra.reset(0.2)
    rb = BicyclePlant(PlantParams(m_p=6.0), "contact")
    rb.reset(-0.1)
    t, h = 0.0, 1e-3
    for _ in range(300):
        for f, r, g in ((a, ra, 20.0), (b, rb, -35.0)):
            f.set(tau=g * math.sin(5 * t))
            assert f.step(t, h) == 0
            r.step(h, g * math.sin(5 * t))
            assert f.get(*OUT) == (*r.x, r.at_limit_b, r.at_limit_p, r.energy)
        for s in sup:
            s.set(theta_b=a.get("theta_b"), theta_p=a.get("theta_p"))
            assert s.step(t, h) == 0
        for m in mot:
            m.set(tau_ref=sup[0].get("tau_ref") * 0.01)
            for k in range(10):
                assert m.step(t + k * 1e-4, 1e-4) == 0
        t += h
    assert sup[0].get("tau_ref") != sup[1].get("tau_ref")
    assert mot[0].get("i_a") != mot[1].get("i_a")


def test_reinstantiation_gives_the_same_run(fmu_paths):
    results = []
    for i in range(3):
        with Fmu(fmu_paths["BicycleAcrobot"], f"again{i}") as f:
            f.init({"theta_p0": 0.5})
            results.append(_drive(f))
    assert results[0] == results[1] == results[2]


def test_reset_returns_to_the_instantiated_state(load):
    f = load("BicycleAcrobot").init({"theta_p0": 0.5})
    first = _drive(f)
    f.fmu.reset()
    f.fmu.setupExperiment(startTime=0.0)
    f.fmu.enterInitializationMode()  # values can be read from initialisation mode on
    assert f.get("theta_p0") == 0.0  # parameters are back at their start values
    f.set(theta_p0=0.5)
    f.fmu.exitInitializationMode()
    assert _drive(f) == first
    f.fmu.reset()
    f.init({"theta_p0": 0.5}, start_time=2.0)
    assert _drive(f, t0=2.0) != first  # the input depends on t


def test_reset_of_motor_and_supervisor(load):
    for model, values, out in (("DCMotorDrive", {"tau_ref": 3.0}, "i_a"), ("Supervisor", {"theta_b": 0.3}, "tau_ref")):
        f = load(model).init()
        f.set(**values)
        h = 1e-4 if model == "DCMotorDrive" else 1e-3
        for k in range(20):
            assert f.step(k * h, h) == 0
        first = f.get(out)
        f.fmu.reset()
        f.init()
        assert f.get(out) == 0.0
        f.set(**values)
        for k in range(20):
            assert f.step(k * h, h) == 0
        assert f.get(out) == first
