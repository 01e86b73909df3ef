"""The FMUs under fmusim, the Modelica Reference-FMUs' command-line C host (v0.0.39, built from
tests/hosts/fmusim by `make test`): its defaults, another output interval, start values, its FMI
call log, an explicit stop time and an initial FMU state, each giving the numbers of our own runs."""

from __future__ import annotations

import csv
import subprocess

import pytest

from fmus.docs import standalone_run

from conftest import host_environment

NAMES = ("BicycleAcrobot", "DCMotorDrive", "Supervisor", "Sensors", "TorqueActuator")


def _fmusim(fmusim, fmu, out, *options):
    """fmusim --interface-type cs OPTIONS FMU, its output in ``out``: (CompletedProcess, rows as
    {column: float})."""
    r = subprocess.run([str(fmusim), "--interface-type", "cs", *map(str, options), "--output-file", str(out),
                        str(fmu)], env=host_environment(), capture_output=True, text=True, timeout=120)
    rows = []
    if out.is_file():
        with open(out, newline="") as f:
            rows = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]
    return r, rows


def _assert_rows_match(rows, expected, rel=1e-9):
    """Each (t, values) of ``expected`` found in ``rows`` at t (within 1e-12 s), its values within rel."""
    times = [row["time"] for row in rows]
    for t, values in expected:
        row = rows[min(range(len(rows)), key=lambda i: abs(times[i] - t))]
        assert row["time"] == pytest.approx(t, abs=1e-12)
        for name, value in values.items():
            assert row[name] == pytest.approx(float(value), rel=rel, abs=1e-12), (t, name)


@pytest.mark.parametrize("name", NAMES)
def test_each_fmu_under_fmusim_with_its_defaults_gives_the_run_alone_numbers(fmusim, fmu_paths, tmp_path, name):
    """fmusim with every default (its DefaultExperiment): exit 0, a row per step up to the stop time, and
    the numbers of docs/fmus.md's "Run alone" table within 1e-9."""
    r, rows = _fmusim(fmusim, fmu_paths[name], tmp_path / "out.csv")
    assert r.returncode == 0, r.stderr[-2000:]
    expected = standalone_run(name)
    assert rows[-1]["time"] == pytest.approx(expected[-1][0], abs=1e-12)
    _assert_rows_match(rows, expected)


def test_the_drive_under_fmusim_at_an_output_interval_of_1_5e_4(fmusim, fmu_paths, tmp_path):
    """1.5e-4 s = T_s + T_s/2: every step is taken (exit 0, 66 steps and the last 1e-4 s to the stop
    time 0.01 s), and where the grids meet the numbers are the run-alone table's (steps of 1e-4 s):
    the drive samples at n*T_s however the host steps."""
    r, rows = _fmusim(fmusim, fmu_paths["DCMotorDrive"], tmp_path / "out.csv", "--output-interval", 1.5e-4)
    assert r.returncode == 0, r.stderr[-2000:]
    assert len(rows) == 1 + 66 + 1 and rows[-1]["time"] == pytest.approx(0.01, abs=1e-15)
    common = [(t, v) for t, v in standalone_run("DCMotorDrive") if t in (0.0, 1.5e-3, 3e-3, 1e-2)]
    assert len(common) == 4
    _assert_rows_match(rows, common)


def test_start_values_and_the_fmi_call_log_under_fmusim(fmusim, fmu_paths, tmp_path):
    """--start-value and --log-fmi-calls: exit 0, the calls logged, and the numbers of fmpy's
    simulate_fmu with the same start values to the 16 digits fmusim writes."""
    import fmpy

    path = fmu_paths["BicycleAcrobot"]
    r, rows = _fmusim(fmusim, path, tmp_path / "out.csv", "--start-value", "theta_b0", 0.02, "--start-value",
                      "theta_p0", 1.0, "--stop-time", 0.2, "--log-fmi-calls")
    assert r.returncode == 0, r.stderr[-2000:]
    log = r.stdout + r.stderr
    for call in ("fmi2Instantiate", "fmi2SetReal", "fmi2ExitInitializationMode", "fmi2DoStep", "fmi2Terminate"):
        assert call in log, call
    assert "Error" not in log and "Discard" not in log
    ours = fmpy.simulate_fmu(str(path), stop_time=0.2, start_values={"theta_b0": 0.02, "theta_p0": 1.0})
    assert len(rows) == len(ours) == 201
    for name in ("theta_b", "theta_p", "omega_b", "omega_p", "energy"):  # fmusim writes 16 digits
        assert [row[name] for row in rows] == pytest.approx(list(ours[name]), rel=1e-15, abs=1e-300), name
    assert rows[-1]["theta_p"] != rows[0]["theta_p"]


def test_an_explicit_stop_time_under_fmusim(fmusim, fmu_paths, tmp_path):
    """--set-stop-time: the FMU knows the stop time (0.0105 s, past its default) and fmusim's last step
    ends on it: exit 0, no step refused."""
    r, rows = _fmusim(fmusim, fmu_paths["DCMotorDrive"], tmp_path / "out.csv", "--stop-time", 0.0105,
                      "--set-stop-time", "--log-fmi-calls")
    assert r.returncode == 0, r.stderr[-2000:]
    assert "fmi2SetupExperiment(toleranceDefined=0, tolerance=0, startTime=0, stopTimeDefined=1, stopTime=0.0105)" \
        " -> OK" in r.stdout
    assert len(rows) == 106 and rows[-1]["time"] == pytest.approx(0.0105, abs=1e-15)
    assert "Error" not in r.stdout + r.stderr


def test_initial_and_final_fmu_state_files_under_fmusim(fmusim, fmu_paths, tmp_path, load):
    """--initial-fmu-state-file: a state our host serialised after 5 ms of the run alone; fmusim sets it
    right after instantiation (no initialisation) and steps on from 5 ms; at 10 ms the run-alone
    table's numbers, and --final-fmu-state-file holds a state that gives them in our host.
    fmusim passes the state itself to fmi2FreeFMUstate, not its address (its FMIUtil.c): the library
    frees it and says so in a warning to the logger (status fmi2OK, since fmusim gives up on any other)."""
    f = load("DCMotorDrive").init()
    for k in range(50):
        assert f.step(k * 1e-4, 1e-4) == 0
    state = f.fmu.getFMUstate()
    (tmp_path / "state.bin").write_bytes(bytes(f.fmu.serializeFMUstate(state)))
    f.fmu.freeFMUstate(state)
    r, rows = _fmusim(fmusim, fmu_paths["DCMotorDrive"], tmp_path / "out.csv", "--initial-fmu-state-file",
                      tmp_path / "state.bin", "--final-fmu-state-file", tmp_path / "final.bin",
                      "--start-time", 0.005, "--stop-time", 0.01)
    warning = "[Warning] fmi2FreeFMUstate: got an FMU state instead of the address of one; freed it"
    assert (r.returncode, r.stdout.splitlines(), r.stderr) == (0, [warning, warning], "")
    assert rows[0]["time"] == 0.005 and len(rows) == 51
    table = [(t, v) for t, v in standalone_run("DCMotorDrive") if t in (5e-3, 1e-2)]
    _assert_rows_match(rows, table)
    g = load("DCMotorDrive")
    restored = g.fmu.deSerializeFMUstate((tmp_path / "final.bin").read_bytes())
    g.fmu.setFMUstate(restored)
    g.fmu.freeFMUstate(restored)
    assert g.get("tau", "i_a", "v_a") == pytest.approx(tuple(table[-1][1].values()), rel=1e-9)
