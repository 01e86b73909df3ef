"""libcosim runs our own .ssp (parameters as ParameterBindings, steps as osp:StepSizeHint)."""


import numpy as np
import pytest
from fmpy import read_model_description

from orchestrator.config.scenario import load_scenario
from orchestrator.config.ssp import make_ssp
from orchestrator.run import simulate
from plant import Pulse

libcosim = pytest.importorskip("libcosimpy.CosimExecution", reason="libcosimpy is a test dependency")


@pytest.mark.parametrize("name", ["fig4_04_1khz", pytest.param("default", marks=pytest.mark.slow)])
def test_libcosim_runs_our_system_file(name, fmu_dir, tmp_path):
    """libcosim couples Jacobi-style (each FMU sees the others' outputs of the previous point),
    our master Gauss-Seidel: over 2.1 s, with the push moved to 0.5 s (the plant's parameters in the
    file), the angles agree within 0.3° until the push, dip alike and end within 0.01°. `default`'s three FMUs
    at 0.1 ms in `make test-slow` only (tests/test_cli.py checks its .ssp's members and bindings)."""
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    scenario = load_scenario(name)
    scenario.stop_time, scenario.disturbance = 2.1, Pulse(5.1, 0.5, 0.1)
    ssp = make_ssp(scenario, fmu_dir, tmp_path / f"{name}.ssp")
    execution = libcosim.CosimExecution.from_ssp_file(str(ssp))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    plant = {info.name.decode() if isinstance(info.name, bytes) else info.name: info.index
             for info in execution.slave_infos()}["plant"]
    vr = {v.name: v.valueReference for v in read_model_description(str(fmu_dir / "BicycleAcrobot.fmu")).modelVariables}
    rows = simulate(scenario, fmu_dir=fmu_dir)
    theirs = []
    for k in range(1, 211):
        execution.simulate_until(target_time=int(round(k * 0.01 * 1e9)))
        theirs.append(observer.last_real_values(plant, [vr["theta_b"], vr["theta_p"]]))
    theirs = np.degrees(np.array(theirs))
    ours = np.column_stack([rows["theta_b_deg"][10::10], rows["theta_p_deg"][10::10]])
    before = slice(0, 49)  # up to 0.49 s, before the push
    assert np.abs(theirs[before] - ours[before]).max() < 0.3
    assert theirs[:, 0].min() == pytest.approx(ours[:, 0].min(), abs=0.25), "the push's dip"
    assert ours[:, 0].min() < -3.0, "the push shows"
    assert theirs[-1, 0] == pytest.approx(ours[-1, 0], abs=0.01)


def _fmpy_run(name, fmu_dir, tmp_path, step, **changes):
    """fmpy's simulate_ssp on the .ssp of scenario ``name`` and our master's rows of the same run."""
    from fmpy.ssp.simulation import simulate_ssp

    from orchestrator.config.ssp import fmpy_parameter_set

    scenario = load_scenario(name)
    for key, value in changes.items():
        setattr(scenario, key, value)
    ssp = make_ssp(scenario, fmu_dir, tmp_path / f"{name}.ssp")
    fmpy_rows = simulate_ssp(str(ssp), stop_time=scenario.stop_time, step_size=step,
                             parameter_set=fmpy_parameter_set(ssp))
    return scenario, ssp, fmpy_rows, simulate(scenario, fmu_dir=fmu_dir)


def _fmpy_on_output_grid(fmpy_rows, step, output):
    """fmpy's row k holds the values after the step from t_k: every n-th row from n - 1 is the state
    at the output instants t = output, 2·output, … (n = output/step)."""
    n = int(round(output / step))
    return {v: np.degrees(fmpy_rows[f"plant.{v}"][n - 1::n]) for v in ("theta_b", "theta_p")}


def test_fmpy_simulate_ssp_reproduces_the_push(fmu_dir, tmp_path):
    """fig4_30_1khz (ideal actuator, 5.1 N m for 100 ms at 1 s) through fmpy's simulate_ssp with
    ``fmpy_parameter_set``: the push comes from the plant's parameters in the file. Until the push the
    run equals the master's; after it, fmpy's Jacobi coupling (the plant gets the torque one 1 ms step
    late) deepens the dip by 0.16° and both balance. The helper also fixes the Booleans that fmpy would
    read as true."""
    from fmpy.ssp.simulation import simulate_ssp

    from orchestrator.config.ssp import fmpy_parameter_set

    scenario, ssp, fmpy_rows, rows = _fmpy_run("fig4_30_1khz", fmu_dir, tmp_path, 1e-3)
    values = {p.name: p.value for p in fmpy_parameter_set(ssp).parameters}
    assert values["controller.limit_torque"] is False and values["controller.balance"] is True
    assert float(values["plant.disturbance_magnitude"]) == pytest.approx(5.1)
    without = simulate_ssp(str(ssp), stop_time=0.01, step_size=1e-3)
    start = read_model_description(str(fmu_dir / "BicycleAcrobot.fmu")).modelVariables
    theta_b0 = next(v.start for v in start if v.name == "theta_b0")
    assert float(values["plant.theta_b0"]) != pytest.approx(float(theta_b0))
    assert without["plant.theta_b"][0] == pytest.approx(float(theta_b0), abs=1e-3), "fmpy ignores the bindings"
    fmpy_deg = _fmpy_on_output_grid(fmpy_rows, 1e-3, scenario.rates.output)
    n = len(fmpy_deg["theta_b"])
    ours = rows["theta_b_deg"][1:n + 1]
    before = rows["time"][1:n + 1] < 1.0  # the push begins at 1 s
    assert np.abs(fmpy_deg["theta_b"] - ours)[before].max() < 1e-6
    assert fmpy_deg["theta_b"].min() == pytest.approx(ours.min(), abs=0.2), "the push's dip"
    assert ours.min() < -4.0, "the push shows"
    assert abs(fmpy_deg["theta_b"][-1]) < 0.01 and abs(ours[-1]) < 0.01, "both balance"


@pytest.mark.slow
def test_fmpy_simulate_ssp_runs_default_like_the_master(fmu_dir, tmp_path):
    """`default` (three FMUs, 0.1 ms) through simulate_ssp at 0.1 ms: it balances through the push
    as the master does, within 0.05° of θb and 0.5° of θp throughout."""
    scenario, _, fmpy_rows, rows = _fmpy_run("default", fmu_dir, tmp_path, 1e-4)
    fmpy_deg = _fmpy_on_output_grid(fmpy_rows, 1e-4, scenario.rates.output)
    n = len(fmpy_deg["theta_b"])
    assert np.abs(fmpy_deg["theta_b"] - rows["theta_b_deg"][1:n + 1]).max() < 0.05
    assert np.abs(fmpy_deg["theta_p"] - rows["theta_p_deg"][1:n + 1]).max() < 0.5
    assert abs(fmpy_deg["theta_b"][-1]) < 0.01
