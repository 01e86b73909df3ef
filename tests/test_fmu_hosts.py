"""The FMUs in other hosts: a C program (with `acrobike host-env`) and libcosim."""

from __future__ import annotations

import math
import os
import subprocess
import zipfile
from pathlib import Path

import pytest

from fmus import Fmu, host_env_lines

from conftest import host_environment

PLANT_OUT = ("theta_b", "theta_p", "omega_b", "omega_p", "energy")


def test_host_env_lines():
    lines = host_env_lines()
    assert [line.split("=", 1)[0] for line in lines] == ["LD_PRELOAD", "PYTHONPATH"]
    assert os.path.isfile(lines[0].split("=", 1)[1])
    import numpy

    assert any(Path(numpy.__file__).is_relative_to(p) for p in lines[1].split("=", 1)[1].split(os.pathsep))


def test_c_host_gets_the_same_numbers_as_fmpy(chost, fmu_paths, tmp_path):
    path = fmu_paths["BicycleAcrobot"]
    n, h = 200, 1e-3
    params = {"theta_b0": 0.0, "theta_p0": 1.0}  # the pendulum reaches its stop; the bicycle keeps moving
    with Fmu(path, "py") as f:
        f.init(params)
        t = 0.0
        for _ in range(n):
            f.set(tau=40.0 * math.sin(3.0 * t))
            assert f.step(t, h) == 0
            t = t + h
        expected = f.get(*PLANT_OUT)
        vr = {name: v.valueReference for name, v in f.vars.items()}
        guid = f.md.guid
    unzip = tmp_path / "fmu"
    with zipfile.ZipFile(path) as z:
        z.extractall(unzip)
    env = host_environment()
    args = [str(chost), str(unzip), "BicycleAcrobot", guid, str(n), repr(h), str(vr["tau"]),
            ",".join(str(vr[o]) for o in PLANT_OUT), *(f"{vr[k]}={v!r}" for k, v in params.items())]
    r = subprocess.run(args, env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    assert tuple(float(v) for v in r.stdout.split()) == expected
    assert expected[1] == pytest.approx(1.9198621771937625) and abs(expected[2]) > 0.1


def test_c_host_needs_the_host_env(chost, fmu_paths, tmp_path):
    unzip = tmp_path / "fmu"
    with zipfile.ZipFile(fmu_paths["BicycleAcrobot"]) as z:
        z.extractall(unzip)
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH", "PYTHONHOME")}
    r = subprocess.run([str(chost), str(unzip), "BicycleAcrobot", "{x}", "1", "0.001", "0", "2"], env=env,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "undefined symbol" in r.stderr


#: Against a reference with a fixed h = 1 ms; libcosim keeps time in integer nanoseconds and steps
#: by h_k = t(k+1) - t(k) with t(k) = k*ns/1e9, which differs from 1e-3 in the last bits.
LIBCOSIM_TOLERANCE = 1e-10


def _fmpy_jacobi(fmu_paths, params, h, n, libcosim_clock):
    """Supervisor and plant both step from t, then outputs go to inputs (libcosim's fixed-step order)."""
    states = ("theta_b", "theta_p", "omega_b", "omega_p")
    p, s = Fmu(fmu_paths["BicycleAcrobot"], "plant"), Fmu(fmu_paths["Supervisor"], "ctrl")
    ns = int(round(h * 1e9))
    try:
        for f in (p, s):
            f.fmu.setupExperiment(startTime=0.0)
            f.fmu.enterInitializationMode()
        p.set(**params)
        p.fmu.exitInitializationMode()
        s.fmu.exitInitializationMode()
        s.set(**dict(zip(states, p.get(*states), strict=True)))
        p.set(tau=s.get("tau_ref"))
        rows, t = [], 0.0
        for k in range(n):
            if libcosim_clock:
                t, dt = k * ns / 1e9, (k + 1) * ns / 1e9 - k * ns / 1e9
            else:
                dt = h
            assert p.step(t, dt) == 0 and s.step(t, dt) == 0
            t += dt
            s.set(**dict(zip(states, p.get(*states), strict=True)))
            p.set(tau=s.get("tau_ref"))
            rows.append((*p.get(*states), s.get("tau_ref"), s.get("mode")))
        vrs = {k: v.valueReference for k, v in p.vars.items()}, {k: v.valueReference for k, v in s.vars.items()}
    finally:
        p.close()
        s.close()
    return rows, vrs


def test_closed_loop_in_libcosim_matches_fmpy(fmu_paths):
    """Supervisor -> plant (ideal actuator) and plant -> supervisor, both at 1 ms, in libcosim."""
    pytest.importorskip("libcosimpy")
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    h, n = 1e-3, 400
    params = {"theta_b0": 0.005, "theta_p0": 0.01, "omega_p0": -0.05}
    states = ("theta_b", "theta_p", "omega_b", "omega_p")
    fixed, (vp, vs) = _fmpy_jacobi(fmu_paths, params, h, n, libcosim_clock=False)
    exact, _ = _fmpy_jacobi(fmu_paths, params, h, n, libcosim_clock=True)

    ex = CosimExecution.from_step_size(step_size=int(round(h * 1e9)))
    ip = ex.add_local_slave(CosimLocalSlave(fmu_path=str(fmu_paths["BicycleAcrobot"]), instance_name="plant"))
    ic = ex.add_local_slave(CosimLocalSlave(fmu_path=str(fmu_paths["Supervisor"]), instance_name="ctrl"))
    for name in states:
        ex.connect_real_variables(ip, vp[name], ic, vs[name])
    ex.connect_real_variables(ic, vs["tau_ref"], ip, vp["tau"])
    for k, v in params.items():
        ex.real_initial_value(ip, vp[k], v)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    worst = 0.0
    try:
        for k in range(n):
            assert ex.step()
            got = (*obs.last_real_values(ip, [vp[x] for x in states]), obs.last_real_values(ic, [vs["tau_ref"]])[0],
                   obs.last_integer_values(ic, [vs["mode"]])[0])
            assert got == exact[k], k  # bit-identical with libcosim's clock
            worst = max(worst, max(abs(a - b) / max(1.0, abs(b)) for a, b in zip(got[:5], fixed[k][:5], strict=True)))
            assert got[5] == fixed[k][5]
    finally:
        del obs, ex
    assert fixed[-1][5] == 3  # balanced by the LQR
    assert worst <= LIBCOSIM_TOLERANCE, worst
    print(f"libcosim vs fmpy with fixed h: max relative deviation {worst:.3g}")
