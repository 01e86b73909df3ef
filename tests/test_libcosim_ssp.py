"""libcosim runs our own .ssp (parameters as ParameterBindings, steps as osp:StepSizeHint)."""

import math

import pytest
from fmpy import read_model_description

from orchestrator.disturbance import Pulse
from orchestrator.run import simulate
from orchestrator.scenario import load_scenario
from orchestrator.ssp import make_ssp

libcosim = pytest.importorskip("libcosimpy.CosimExecution", reason="libcosimpy is a test dependency")


@pytest.mark.parametrize("name", ["fig4_04_1khz", "default"])
def test_libcosim_runs_our_system_file(name, fmu_dir, tmp_path):
    """libcosim couples Jacobi-style (each FMU sees the others' outputs of the previous point),
    our master Gauss-Seidel: over 3 s the angles agree within 0.3° and end within 0.01°."""
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    scenario = load_scenario(name)
    scenario.stop_time, scenario.disturbance = 3.0, Pulse()
    ssp = make_ssp(scenario, fmu_dir, tmp_path / f"{name}.ssp")
    execution = libcosim.CosimExecution.from_ssp_file(str(ssp))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    plant = {info.name.decode() if isinstance(info.name, bytes) else info.name: info.index
             for info in execution.slave_infos()}["plant"]
    vr = {v.name: v.valueReference for v in read_model_description(str(fmu_dir / "BicycleAcrobot.fmu")).modelVariables}
    rows = simulate(scenario, fmu_dir=fmu_dir)
    worst = 0.0
    for k in range(1, 301):
        execution.simulate_until(target_time=int(round(k * 0.01 * 1e9)))
        theta_b, theta_p = observer.last_real_values(plant, [vr["theta_b"], vr["theta_p"]])
        j = 10 * k
        worst = max(worst, abs(math.degrees(theta_b) - rows["theta_b_deg"][j]),
                    abs(math.degrees(theta_p) - rows["theta_p_deg"][j]))
    assert worst < 0.3
    assert math.degrees(theta_b) == pytest.approx(rows["theta_b_deg"][-1], abs=0.01)


def test_fmpy_simulate_ssp_applies_our_bindings_through_the_helper(fmu_dir, tmp_path):
    """fmpy's simulate_ssp ignores ParameterBindings and reads SSV "false" as true; with
    ``fmpy_parameter_set`` it starts from the scenario's state and follows the master within 0.02° over 10 ms
    (what it does after that is fmpy's, docs/fmus.md)."""
    import numpy as np
    from fmpy.ssp.simulation import simulate_ssp

    from orchestrator.ssp import fmpy_parameter_set

    scenario = load_scenario("fig4_04_1khz")
    scenario.stop_time = 0.02
    ssp = make_ssp(scenario, fmu_dir, tmp_path / "fig4_04_1khz.ssp")
    pset = fmpy_parameter_set(ssp)
    values = {p.name: p.value for p in pset.parameters}
    assert values["controller.limit_torque"] is False and values["controller.balance"] is True
    assert float(values["plant.theta_b0"]) == pytest.approx(math.radians(-0.6))
    without = simulate_ssp(str(ssp), stop_time=0.01, step_size=1e-3)
    assert without["plant.theta_b"][0] == pytest.approx(0.0, abs=1e-9), "fmpy ignores the bindings"
    rows = simulate(scenario, fmu_dir=fmu_dir)
    fmpy_rows = simulate_ssp(str(ssp), stop_time=0.01, step_size=1e-3, parameter_set=pset)
    # fmpy's row k holds the values after the step from t_k, so it compares with the master's row k + 1
    gap = np.abs(np.degrees(fmpy_rows["plant.theta_b"][:10]) - rows["theta_b_deg"][1:11])
    assert gap[0] < 0.001 and gap.max() < 0.02
