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
