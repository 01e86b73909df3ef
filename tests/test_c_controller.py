"""A user's controller FMU with no Python in it: an FMI 2.0 co-simulation FMU written by hand in C
(tests/user_controller/c_lqr: lqr.c on the standard FMI 2.0 headers, and its modelDescription.xml), as a tool
other than acrobike delivers one, compiled here with $CC (else cc) into binaries/linux64/c_lqr.so.

Its gain is the Supervisor's LQR gain, compiled in (-DLQR_K_1=… to -DLQR_K_4=…, with the same start values
written into the model description): the loop binds only the parameters named like the plant model's fields
or sample_period (external.controller_parameters) and sets no other start value, so an FMU starts from its
own. Its tau_ref is the Supervisor's sum in the Supervisor's order, so its run follows the Supervisor's to
the bit."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from ctypes import byref, c_double, c_int, c_void_p
from pathlib import Path

import numpy as np
import pytest

from orchestrator import load_scenario, simulate
from orchestrator.external import ControllerInterfaceError, check_controller_fmu
from orchestrator.output.recording import write_csv

from conftest import cli, cli_process
from test_external_controller import SCENARIO, STOP, _edited, _gain, _rename, _unit

SOURCE = Path(__file__).parent / "user_controller" / "c_lqr"
FMI2_HEADERS = Path(__file__).parent / "hosts" / "fmusim" / "include"
MODEL_IDENTIFIER = "c_lqr"
GAIN_NAMES = ("K_1", "K_2", "K_3", "K_4")


def build_c_fmu(out: Path, gain) -> Path:
    """lqr.c compiled with ``gain`` as its start values into binaries/linux64/c_lqr.so, zipped with its
    modelDescription.xml (the gain written into its start values) to ``out``/CLqr.fmu."""
    from lxml import etree

    cc = shutil.which(os.environ.get("CC") or "cc")
    if cc is None:
        pytest.skip(f"no C compiler {os.environ.get('CC') or 'cc'!r} on the PATH to build the C controller FMU")
    if not (sys.platform.startswith("linux") and sys.maxsize > 2**32):
        pytest.skip("the C controller FMU is built for linux64 only")
    library = out / "binaries" / "linux64" / f"{MODEL_IDENTIFIER}.so"
    library.parent.mkdir(parents=True, exist_ok=True)
    defines = [f"-DLQR_{name}={float(k)!r}" for name, k in zip(GAIN_NAMES, gain, strict=True)]
    # -ffp-contract=off: no fused multiply-add, so that the sum is rounded as the Supervisor's is
    r = subprocess.run([cc, "-shared", "-fPIC", "-O2", "-std=c99", "-Wall", "-Wextra", "-ffp-contract=off",
                        f"-I{FMI2_HEADERS}", *defines, "-o", str(library), str(SOURCE / "lqr.c")],
                       capture_output=True, text=True)
    assert r.returncode == 0, f"compiling lqr.c failed:\n{r.stderr}"
    assert r.stderr == "", r.stderr   # no warnings
    root = etree.parse(str(SOURCE / "modelDescription.xml")).getroot()
    variables = {v.get("name"): v for v in root.iter("ScalarVariable")}
    for name, k in zip(GAIN_NAMES, gain, strict=True):
        variables[name].find("Real").set("start", repr(float(k)))
    fmu = out / "CLqr.fmu"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("modelDescription.xml", etree.tostring(root, xml_declaration=True, encoding="UTF-8"))
        zf.write(library, f"binaries/linux64/{MODEL_IDENTIFIER}.so")
    return fmu


@pytest.fixture(scope="session")
def c_fmu(tmp_path_factory) -> Path:
    """The C controller FMU with the Supervisor's LQR gain of SCENARIO."""
    return build_c_fmu(tmp_path_factory.mktemp("c_fmu"), _gain(load_scenario(SCENARIO)))


@pytest.fixture(scope="module")
def scenario():
    s = load_scenario(SCENARIO)
    s.stop_time = STOP
    return s


@pytest.fixture(scope="module")
def supervisor_rows(scenario):
    return simulate(scenario, direct=True)


def test_the_c_fmu_is_one_library_with_no_python(c_fmu, tmp_path):
    with zipfile.ZipFile(c_fmu) as zf:
        assert sorted(zf.namelist()) == ["binaries/linux64/c_lqr.so", "modelDescription.xml"]
        zf.extractall(tmp_path)
    needed = subprocess.run(["readelf", "-d", str(tmp_path / "binaries/linux64/c_lqr.so")], capture_output=True,
                            text=True).stdout if shutil.which("readelf") else ""
    assert "python" not in needed.lower()
    fmu = check_controller_fmu(c_fmu, with_drive=False)
    assert fmu.model_name == "CLqr" and fmu.inputs == ("theta_b", "theta_p", "omega_b", "omega_p")
    assert fmu.has_mode and fmu.step == pytest.approx(1e-3, abs=0)
    assert fmu.parameters == ()   # K_1..K_4 are not names the loop binds


def test_the_c_fmu_balances_as_the_supervisor_s_lqr_to_the_bit(scenario, c_fmu, supervisor_rows, tmp_path):
    """The Supervisor's gain at its 1 ms step, its sum in its order: the same trace, every number equal."""
    ssp = tmp_path / "c.ssp"
    rows = simulate(scenario, controller=c_fmu, ssp=ssp)
    assert len(rows) == len(supervisor_rows) == int(round(STOP / 1e-3)) + 1
    for column in ("theta_b_deg", "theta_p_deg", "omega_b", "omega_p", "tau_ref", "tau"):
        assert np.array_equal(rows[column], supervisor_rows[column]), \
            (column, np.max(np.abs(rows[column] - supervisor_rows[column])))
    assert np.max(np.abs(rows["tau_ref"])) > 1.0   # it did act
    assert set(rows["mode"].tolist()) == {1}
    with zipfile.ZipFile(ssp) as zf:
        assert "resources/CLqr.fmu" in zf.namelist() and "resources/Supervisor.fmu" not in zf.namelist()


def test_the_cli_runs_the_c_fmu_and_writes_it_into_the_ssp(c_fmu, supervisor_rows, tmp_path):
    out = tmp_path / "out"
    run = cli_process("run", SCENARIO, "--stop-time", STOP, "--controller", c_fmu, "--out", out, "--quiet")
    assert run.returncode == 0, run.stderr
    table = np.genfromtxt(out / f"{SCENARIO}.csv", delimiter=",", names=True)
    ours = np.genfromtxt(write_csv(tmp_path / "supervisor.csv", supervisor_rows, with_motor=False), delimiter=",",
                         names=True)
    assert table.dtype.names == ours.dtype.names and len(table) == len(ours)
    for column in table.dtype.names:   # every number as written, to its 12 digits; the mode is the FMU's own
        if column != "mode":
            assert np.array_equal(table[column], ours[column]), column
    assert set(table["mode"].tolist()) == {1}
    with zipfile.ZipFile(out / f"{SCENARIO}.ssp") as zf:
        assert "resources/Supervisor.fmu" not in zf.namelist()
        assert zf.read("resources/CLqr.fmu") == c_fmu.read_bytes()


@pytest.mark.parametrize("edit, line", [
    (_unit("theta_p", "deg"), "'theta_p' is in 'deg', the loop gives and takes 'rad'"),
    (_unit("tau_ref", "N"), "'tau_ref' is in 'N', the loop gives and takes 'N.m'"),
    (_rename("tau_ref", "torque"), "no output 'tau_ref' (Real, N.m)"),
])
def test_a_c_fmu_that_does_not_fit_is_refused_in_one_line(scenario, c_fmu, tmp_path, edit, line):
    broken = _edited(c_fmu, tmp_path / "broken.fmu", edit)
    with pytest.raises(ControllerInterfaceError) as err:
        check_controller_fmu(broken, with_drive=False)
    assert str(err.value) == f"controller FMU broken.fmu: {line}"
    with pytest.raises(ControllerInterfaceError, match="^controller FMU broken.fmu: "):
        simulate(scenario, controller=broken)


def test_the_cli_refuses_a_c_fmu_without_tau_ref_before_it_runs(c_fmu, tmp_path):
    broken = _edited(c_fmu, tmp_path / "broken.fmu", _rename("tau_ref", "torque"))
    run = cli("run", SCENARIO, "--controller", broken, "--out", tmp_path / "out")
    assert run.returncode == 2
    assert run.stderr.strip().splitlines()[-1].endswith("controller FMU broken.fmu: no output 'tau_ref' (Real, N.m)")
    assert "Traceback" not in run.stderr and not (tmp_path / "out" / f"{SCENARIO}.csv").exists()


def test_a_model_description_that_does_not_validate_is_refused_before_the_run(c_fmu, tmp_path):
    """Its units used but not defined: fmpy's validation, which the run's reading of the FMU makes, refuses it,
    so check_controller_fmu does, one line per problem and exit code 2, not a failed run in the child."""
    from lxml import etree

    with zipfile.ZipFile(c_fmu) as zf:
        items = {name: zf.read(name) for name in zf.namelist()}
    root = etree.fromstring(items["modelDescription.xml"])
    root.remove(root.find("UnitDefinitions"))
    items["modelDescription.xml"] = etree.tostring(root, xml_declaration=True, encoding="UTF-8")
    broken = tmp_path / "broken.fmu"
    with zipfile.ZipFile(broken, "w") as zf:
        for name, data in items.items():
            zf.writestr(name, data)
    with pytest.raises(ControllerInterfaceError) as err:
        check_controller_fmu(broken, with_drive=False)
    lines = str(err.value).splitlines()
    assert len(lines) == 9 and all(row.startswith("controller FMU broken.fmu: its modelDescription.xml does not "
                                                  "validate: The unit ") for row in lines), lines
    assert 'The unit "N.m" of variable "tau_ref"' in lines[4]
    run = cli("run", SCENARIO, "--controller", broken, "--out", tmp_path / "out")
    assert run.returncode == 2 and lines[4] in run.stderr and "Traceback" not in run.stderr


# ----- the C FMU as an FMU: what a strict host may ask of it --------------------------------------------------
def test_two_instances_keep_their_own_gains_and_inputs(c_fmu):
    from fmus.host import Fmu

    a, b = Fmu(c_fmu, "a"), Fmu(c_fmu, "b")
    try:
        a.init()
        gain = tuple(a.get(*GAIN_NAMES))
        assert gain == _gain(load_scenario(SCENARIO))    # its own start values: the compiled-in gain
        b.init({"K_1": 2.0, "K_2": 0.0, "K_3": 0.0, "K_4": 0.0})
        assert a.get("tau_ref") == b.get("tau_ref") == 0.0 and a.get("mode") == 1
        x = (0.01, -0.02, 0.3, -0.4)
        a.set(**dict(zip(("theta_b", "theta_p", "omega_b", "omega_p"), x, strict=True)))
        b.set(theta_b=0.5)
        assert a.step(0.0, 1e-3) == 0 and b.step(0.0, 1e-3) == 0
        assert a.get("tau_ref") == -(gain[0] * x[0] + gain[1] * x[1] + gain[2] * x[2] + gain[3] * x[3])
        assert b.get("tau_ref") == -1.0
        a.set(theta_b=0.0)   # the output holds until the next step
        assert a.get("tau_ref") != 0.0
    finally:
        a.close()
        b.close()


def test_calls_out_of_order_or_unsupported_are_errors_with_a_message(c_fmu):
    from fmus.host import Fmu

    f = Fmu(c_fmu, "c")
    try:
        lib, inst = f.fmu.dll, c_void_p(f.fmu.component)
        lib.fmi2DoStep.argtypes = [c_void_p, c_double, c_double, c_int]
        assert lib.fmi2DoStep(inst, c_double(0.0), c_double(1e-3), c_int(1)) == 3   # before initialisation
        assert f.log[-1][1:] == ("ERROR", "logStatusError", "fmi2DoStep: not allowed in this state")
        state = c_void_p()
        lib.fmi2GetFMUstate.argtypes = [c_void_p, c_void_p]
        assert lib.fmi2GetFMUstate(inst, byref(state)) == 3
        assert f.log[-1][3] == "fmi2GetFMUstate: not supported by this FMU"
        f.init({"K_1": 7.0})
        f.set(theta_b=1.0)
        f.step(0.0, 1e-3)
        assert f.get("tau_ref") == -7.0
        lib.fmi2Reset.argtypes = [c_void_p]
        assert lib.fmi2Reset(inst) == 0     # back to instantiated, with its own start values
        f.init()
        assert f.get("K_1", "theta_b", "tau_ref") == (_gain(load_scenario(SCENARIO))[0], 0.0, 0.0)
    finally:
        f.close()


def test_the_c_fmu_runs_under_fmusim_without_python(fmusim, c_fmu, tmp_path):
    """The Reference-FMUs' C host with none of the Python environment our own FMUs need: its start values
    in, the gain's torque out after the first step."""
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH", "PYTHONHOME")}
    out = tmp_path / "out.csv"
    r = subprocess.run([str(fmusim), "--interface-type", "cs", "--stop-time", "0.003", "--start-value", "theta_b",
                        "0.01", "--start-value", "K_2", "0", "--start-value", "K_3", "0", "--start-value", "K_4", "0",
                        "--output-file", str(out), str(c_fmu)], env=env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr[-2000:]
    table = np.genfromtxt(out, delimiter=",", names=True)
    k_1 = _gain(load_scenario(SCENARIO))[0]
    assert table["time"].tolist() == pytest.approx([0.0, 0.001, 0.002, 0.003], abs=1e-15)
    assert table["tau_ref"].tolist() == pytest.approx([0.0, -k_1 * 0.01, -k_1 * 0.01, -k_1 * 0.01], rel=1e-12)
