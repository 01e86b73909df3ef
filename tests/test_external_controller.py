"""A controller of the user's in place of the Supervisor: an FMU built with plain pythonfmu from a class that
knows nothing of acrobike (tests/user_controller/lqr_controller.py), and a Python controller.

The user's controllers are the Supervisor's LQR, u = -K x, so that their runs must follow the Supervisor's
trace; built with faults written in, it fails, hangs or gives NaN from a time on."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from controller import Supervisor
from orchestrator import load_scenario, simulate
from orchestrator.engines.master import CoSimulationError
from orchestrator.external import ControllerInterfaceError, check_controller_fmu

from conftest import cli

HERE = Path(__file__).parent
SCENARIO = "fig4_04_1khz"   # LQR balance at 1 kHz, ideal actuator: the gain alone decides the trace
STOP = 0.5


def _gain(scenario) -> tuple[float, ...]:
    setup = scenario.to_setup()
    return tuple(float(k) for k in Supervisor(setup.controller, setup.controller_model or setup.plant).K)


def _build_fmu(tmp: Path, gain, **faults) -> Path:
    """The user's class with ``gain`` and ``faults`` (fail_at, hang_at, nan_at [s]) written in, built by pythonfmu's
    own builder."""
    source = (HERE / "user_controller" / "lqr_controller.py").read_text()
    default = '{"fail_at": -1.0, "hang_at": -1.0, "nan_at": -1.0}'
    assert "GAIN = (0.0, 0.0, 0.0, 0.0)" in source and default in source
    source = source.replace("GAIN = (0.0, 0.0, 0.0, 0.0)", f"GAIN = {tuple(gain)!r}")
    source = source.replace(default, repr({"fail_at": -1.0, "hang_at": -1.0, "nan_at": -1.0, **faults}))
    script = tmp / "lqr_controller.py"
    script.write_text(source)
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "-d", str(tmp)], check=True,
                   capture_output=True, cwd=tmp)
    return tmp / "LqrController.fmu"


def _edited(fmu: Path, out: Path, edit) -> Path:
    """A copy of the FMU whose modelDescription.xml ``edit`` (a function of the variables by name) has changed."""
    from lxml import etree

    with zipfile.ZipFile(fmu) as zf:
        items = {name: zf.read(name) for name in zf.namelist()}
    root = etree.fromstring(items["modelDescription.xml"])
    edit({v.get("name"): v for v in root.iter("ScalarVariable")})
    items["modelDescription.xml"] = etree.tostring(root, xml_declaration=True, encoding="UTF-8")
    with zipfile.ZipFile(out, "w") as zf:
        for name, data in items.items():
            zf.writestr(name, data)
    return out


def _rename(old, new):
    return lambda variables: variables[old].set("name", new)


def _unit(name, unit):
    return lambda variables: variables[name][0].set("unit", unit)


@pytest.fixture(scope="module")
def scenario():
    s = load_scenario(SCENARIO)
    s.stop_time = STOP
    return s


@pytest.fixture(scope="module")
def user_fmu(tmp_path_factory, scenario):
    return _build_fmu(tmp_path_factory.mktemp("user_fmu"), _gain(scenario))


@pytest.fixture(scope="module")
def supervisor_rows(scenario):
    return simulate(scenario, direct=True)


def test_the_interface_is_read_from_the_fmu(user_fmu):
    fmu = check_controller_fmu(user_fmu, with_drive=False)
    assert fmu.inputs == ("theta_b", "theta_p", "omega_b", "omega_p")
    assert fmu.has_mode and fmu.step == pytest.approx(1e-3, abs=0)
    assert fmu.parameters == ()   # it declares none of the plant model's names


def test_a_user_fmu_balances_as_the_supervisor_s_lqr(scenario, user_fmu, supervisor_rows, tmp_path):
    """The same gain at the same 1 ms step: the same trace to rounding, through the master and the user's FMU."""
    ssp = tmp_path / "user.ssp"
    rows = simulate(scenario, controller=user_fmu, ssp=ssp)
    assert len(rows) == len(supervisor_rows)
    for column in ("theta_b_deg", "theta_p_deg", "tau_ref"):
        assert np.max(np.abs(rows[column] - supervisor_rows[column])) < 1e-9, column
    assert set(rows["mode"].tolist()) == {1}    # the FMU's mode output is recorded
    with zipfile.ZipFile(ssp) as zf:   # the .ssp carries the user's FMU
        assert "resources/LqrController.fmu" in zf.namelist()
        assert "resources/Supervisor.fmu" not in zf.namelist()


@pytest.mark.parametrize("edit, line", [
    (_rename("tau_ref", "torque"), "no output 'tau_ref' (Real, N.m)"),
    (_rename("theta_p", "theta_pendulum"), "input 'theta_pendulum' is not one the loop provides"),
    (_unit("theta_b", "deg"), "'theta_b' is in 'deg', the loop gives and takes 'rad'"),
])
def test_a_mismatch_is_one_line_before_anything_runs(tmp_path, scenario, user_fmu, edit, line):
    broken = _edited(user_fmu, tmp_path / "broken.fmu", edit)
    with pytest.raises(ControllerInterfaceError) as err:
        simulate(scenario, controller=broken)
    lines = str(err.value).splitlines()
    assert any(line in row for row in lines), lines
    assert all(row.startswith("controller FMU broken.fmu: ") for row in lines)


@pytest.mark.parametrize("parameter, message", [
    ("fail_at", "fmi2DoStep"),
    ("nan_at", "output tau_ref is nan"),
])
def test_an_fmu_that_fails_ends_its_run_with_its_message(scenario, user_fmu, parameter, message, tmp_path):
    """The failure ends the run, not the process: the next run goes on."""
    broken = _build_fmu(tmp_path, _gain(scenario), **{parameter: 0.2})
    with pytest.raises(CoSimulationError, match=message):
        simulate(scenario, controller=broken)
    assert len(simulate(scenario, direct=True)) == int(round(STOP / 1e-3)) + 1


def test_an_fmu_that_hangs_is_ended(scenario, user_fmu, tmp_path, monkeypatch):
    import orchestrator.engines.isolated as isolated

    broken = _build_fmu(tmp_path, _gain(scenario), hang_at=0.1)
    monkeypatch.setattr(isolated, "HANG_TIMEOUT", 3.0)
    with pytest.raises(CoSimulationError, match="no progress for 3 s"):
        simulate(scenario, controller=broken)


def _python_controller(tmp: Path, gain) -> Path:
    """tests/user_controller/python_lqr.py with ``gain`` written in."""
    source = (HERE / "user_controller" / "python_lqr.py").read_text()
    assert "GAIN = (0.0, 0.0, 0.0, 0.0)" in source
    path = tmp / "python_lqr.py"
    path.write_text(source.replace("GAIN = (0.0, 0.0, 0.0, 0.0)", f"GAIN = {tuple(gain)!r}"))
    return path


def test_a_python_controller_runs_in_the_direct_loop(scenario, supervisor_rows, tmp_path):
    spec = f"{_python_controller(tmp_path, _gain(scenario))}:PythonLqr"
    rows = simulate(scenario, controller=spec)
    assert np.max(np.abs(rows["theta_b_deg"] - supervisor_rows["theta_b_deg"])) < 1e-9
    assert set(rows["mode"].tolist()) == {1}


def test_a_python_controller_is_told_the_plant_model_and_its_period(scenario):
    class Recorder:
        def reset(self, params):
            self.params = params

        def step(self, t, measurements):
            self.measured = measurements
            return 0.0

    controller = Recorder()
    simulate(scenario, controller=controller)
    assert controller.params["sample_period"] == pytest.approx(1e-3, abs=0)
    assert controller.params["m_p"] == pytest.approx(scenario.to_setup().plant.m_p, abs=0)
    assert sorted(controller.measured) == ["omega_b", "omega_p", "theta_b", "theta_p"]


def test_an_exported_python_controller_runs_as_an_fmu(scenario, supervisor_rows, tmp_path):
    """export-controller's FMU, through the master: the Supervisor's trace again."""
    spec = f"{_python_controller(tmp_path, _gain(scenario))}:PythonLqr"
    run = subprocess.run([sys.executable, "-m", "orchestrator", "export-controller", spec, "--out", str(tmp_path)],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    fmu = check_controller_fmu(tmp_path / "PythonLqr.fmu", with_drive=False)
    assert fmu.step == pytest.approx(1e-3, abs=0) and "m_p" in fmu.parameters and "sample_period" in fmu.parameters
    rows = simulate(scenario, controller=fmu.path)
    assert np.max(np.abs(rows["theta_b_deg"] - supervisor_rows["theta_b_deg"])) < 1e-9


@pytest.mark.slow
def test_a_roa_of_a_user_fmu_counts_a_failing_run_as_failed(scenario, user_fmu, tmp_path):
    """Two starts on one worker: the user's LQR balances both, as the Supervisor's does (from 1.94 s and
    2.01 s); the same FMU made to fail balances none, and every run is a row with error 1."""
    from orchestrator import roa_map
    from orchestrator.studies.sweeps import Cluster

    scenario = load_scenario(SCENARIO)
    scenario.stop_time = 2.6
    starts = {"theta_b_deg": [-0.6, 0.3], "theta_p_deg": [1.2]}
    failing = _build_fmu(tmp_path, _gain(scenario), fail_at=0.1)
    with Cluster(workers=1) as client:
        ours = roa_map(scenario, **starts, client=client, progress=False)
        theirs = roa_map(scenario, **starts, client=client, progress=False, controller=user_fmu)
        broken = roa_map(scenario, **starts, client=client, progress=False, controller=failing)
    assert ours["balanced"].tolist() == theirs["balanced"].tolist() == [1, 1]
    assert np.allclose(theirs["time_to_balance"], ours["time_to_balance"], rtol=0, atol=1e-9)
    assert broken["error"].tolist() == [1, 1] and broken["balanced"].tolist() == [0, 0]


def test_a_failing_user_fmu_is_a_failed_run_of_a_sweep(scenario, tmp_path):
    from orchestrator.studies.sweeps import run_controller_point

    failing = _build_fmu(tmp_path, _gain(scenario), nan_at=0.1)
    result = run_controller_point(scenario, ["plant.theta_b0_deg=0.3"], failing)
    assert result["error"] == 1 and result["balanced"] == 0 and math.isnan(result["peak_tau"])


@pytest.mark.slow
def test_the_sweep_command_takes_a_controller_fmu(user_fmu, tmp_path):
    run = subprocess.run([sys.executable, "-m", "orchestrator", "sweep", SCENARIO, "--controller", str(user_fmu),
                          "--vary", "plant.theta_b0_deg=-0.6:0.3:2", "--stop-time", "0.3", "--workers", "1",
                          "--out", str(tmp_path)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    table = np.genfromtxt(tmp_path / "sweep.csv", delimiter=",", names=True)
    assert table["error"].tolist() == [0, 0]   # both ran to the end (0.3 s is too short to be balanced)
    assert np.isfinite(table["final_theta_b_deg"]).all()


@pytest.mark.parametrize("command", [["roa", "--theta-b-deg", "0:1:2", "--theta-p-deg", "0"],
                                     ["sweep", "--vary", "plant.m_p=5:6:2"]])
def test_roa_and_sweep_refuse_a_controller_that_does_not_fit_before_they_start(user_fmu, tmp_path, command):
    broken = _edited(user_fmu, tmp_path / "broken.fmu", _rename("omega_p", "rate"))
    run = cli(command[0], SCENARIO, *command[1:], "--controller", broken, "--out", tmp_path)
    assert run.returncode == 2
    assert "controller FMU broken.fmu: no input 'omega_p' (Real, rad/s)" in run.stderr
    assert "Traceback" not in run.stderr and not (tmp_path / f"{command[0]}.csv").exists()


def test_the_cli_runs_a_user_fmu_and_records_it(scenario, user_fmu, tmp_path):
    out = tmp_path / "out"
    run = cli("run", SCENARIO, "--stop-time", STOP, "--controller", user_fmu, "--out", out, "--quiet")
    assert run.returncode == 0, run.stderr
    recorded = json.loads((out / f"{SCENARIO}.json").read_text())["controller"]
    assert recorded["kind"] == "fmu" and len(recorded["sha256"]) == 64
    again = cli("run", SCENARIO, "--direct", "--controller", user_fmu, "--out", out)
    assert again.returncode == 2 and "leave out --direct" in again.stderr


def _short(stop_time: float, theta_b0_deg: float = 0.3):
    s = load_scenario(SCENARIO).with_set([f"plant.theta_b0_deg={theta_b0_deg!r}"])
    s.stop_time = stop_time
    return s


def _child_pid() -> int:
    import orchestrator.engines.isolated as isolated

    return isolated._CHILDREN.child.process.pid


def test_runs_in_one_child_give_the_rows_of_a_child_each(user_fmu):
    """The child stays for the next runs of the same FMUs; each run's rows are those of a run in a new child, to
    the bit, whatever ran before it."""
    import orchestrator.engines.isolated as isolated

    starts = (0.3, -0.6, 0.3)
    isolated._end_child()
    shared = [simulate(_short(0.2, start), controller=user_fmu) for start in starts]
    pids = {_child_pid()}
    alone = []
    for start in starts:
        isolated._end_child()
        alone.append(simulate(_short(0.2, start), controller=user_fmu))
        pids.add(_child_pid())
    assert len(pids) == 4   # one child for the three shared runs, one for each lone run
    assert [r.tobytes() for r in shared] == [r.tobytes() for r in alone]
    assert shared[0].tobytes() != shared[1].tobytes()


def test_a_failed_run_leaves_its_child_to_the_next_run(scenario, tmp_path):
    """An FMU that fails from 0.1 s: the runs that end before it go on in the same child, with the same rows."""
    failing = _build_fmu(tmp_path, _gain(scenario), fail_at=0.1)
    before = simulate(_short(0.05), controller=failing)
    pid = _child_pid()
    with pytest.raises(CoSimulationError, match="fmi2DoStep"):
        simulate(_short(0.2), controller=failing)
    assert simulate(_short(0.05), controller=failing).tobytes() == before.tobytes()
    assert _child_pid() == pid


@pytest.mark.parametrize("how", ["hangs", "dies"])
def test_a_run_that_hangs_or_kills_its_child_ends_only_that_run(scenario, tmp_path, monkeypatch, how):
    """A run of a child that has run others hangs (the FMU stops returning from 0.1 s) or its process is killed:
    that run ends with CoSimulationError, and the next run goes on in a new child, with the rows it had before."""
    import os
    import signal

    import orchestrator.engines.isolated as isolated

    fmu = _build_fmu(tmp_path, _gain(scenario), hang_at=0.1)
    before = simulate(_short(0.05), controller=fmu)
    pid = _child_pid()
    if how == "hangs":
        # the child has started and loaded the FMUs (the run before): 1 s without progress finds the hang; a
        # child's start-up keeps the usual timeout, which a loaded machine can need
        monkeypatch.setattr(isolated, "HANG_TIMEOUT", 1.0)
        with pytest.raises(CoSimulationError, match=r"no progress for 1 s after t = 0\.098 s"):   # its last report
            simulate(_short(0.2), controller=fmu)
        monkeypatch.undo()
    else:
        with pytest.raises(CoSimulationError, match="process ended with exit code -9"):
            # a run that cannot end before the kill lands: it would hang at 0.1 s
            simulate(_short(0.2), controller=fmu, progress=lambda fraction: os.kill(pid, signal.SIGKILL))
    assert simulate(_short(0.05), controller=fmu).tobytes() == before.tobytes()
    assert _child_pid() != pid
