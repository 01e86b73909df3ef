"""The master and the CLI through the FMUs: parameters in their declared types, gains that follow
the plant, and the FMU's own reason when it refuses."""

from __future__ import annotations

import numpy as np
import pytest

from orchestrator.config.parameters import parameters
from orchestrator.config.scenario import load_scenario
from orchestrator.run import simulate

from conftest import cli as acrobike

ANGLES = ("theta_b_deg", "theta_p_deg", "omega_b", "omega_p", "tau", "tau_ref")


def _max_difference(a, b):
    return max(float(np.max(np.abs(a[c] - b[c]))) for c in ANGLES)


def test_gains_follow_the_plant_through_the_fmus(fmu_dir):
    """fig4_04 with an 8 kg pendulum: the Supervisor FMU designs its gains for it (Eq. 4.14-4.16)
    at initialisation, so the co-simulation balances as the direct simulation does."""
    scenario = load_scenario("fig4_04_1khz").with_set(["plant.m_p=8"])
    scenario.stop_time = 2.0
    direct = simulate(scenario, direct=True)
    cosim = simulate(scenario, fmu_dir=fmu_dir)
    assert _max_difference(direct, cosim) <= 1e-9
    assert abs(cosim["theta_b_deg"][-1]) < 0.05 and cosim["mode"][-1] == 3  # balanced


def _python_controls_lqr(params) -> dict[str, np.ndarray]:
    """python-control's continuous LQR and PFL-LQR gains for the plant ``params`` with the default weights
    (Eq. 4.14-4.16, Eq. 4.39-4.40)."""
    import control

    from plant import Acrobot, linearize_pfl, linearize_upright

    model = Acrobot(params)
    gains = {}
    for prefix, linearize, q in (("K", linearize_upright, 0.1), ("K_pfl", linearize_pfl, 1000.0)):
        A, B = linearize(model)
        gains[prefix] = control.lqr(A, B, q * np.eye(4), np.eye(1))[0].ravel()
    return gains


def test_the_fmus_gains_are_python_controls_lqr(load):
    from plant import PlantParams

    f = load("Supervisor").init({"m_p": 8.0, "l": 0.8})
    for prefix, K in _python_controls_lqr(PlantParams(m_p=8.0, l=0.8)).items():
        got = np.array(f.get(*(f"{prefix}_active_{i}" for i in range(1, 5))))
        assert np.allclose(got, K, rtol=1e-9, atol=0.0), (prefix, got, K)


def test_the_declared_start_gains_are_python_controls_lqr_for_the_default_plant(load):
    """K_i and K_pfl_i start at the default plant's continuous designs, written as numbers (their last digits
    would follow the machine's LAPACK): to 1e-9 of python-control's; the FMU declares exactly these."""
    from controller.fmu_values import START_GAINS, gain_names
    from plant import PlantParams

    declared = parameters("controller")
    for prefix, K in _python_controls_lqr(PlantParams()).items():
        assert np.allclose(START_GAINS[prefix], K, rtol=1e-9, atol=0.0), (prefix, K)
        assert [declared[n]["start"] for n in gain_names(prefix)] == list(START_GAINS[prefix])
    f = load("Supervisor").init({})
    assert np.allclose(f.get(*(f"K_active_{i}" for i in range(1, 5))), START_GAINS["K"], rtol=1e-9, atol=0.0)


def test_the_fmus_sampled_loop_gains_are_python_controls_dlqr(load):
    """lqr_discrete: the same weights on the zero-order-hold model at sample_period (c2d, dlqr)."""
    import control

    from plant import Acrobot, PlantParams, linearize_pfl, linearize_upright

    f = load("Supervisor").init({"m_p": 8.0, "lqr_discrete": True, "sample_period": 2e-3})
    model = Acrobot(PlantParams(m_p=8.0))
    for prefix, linearize, q in (("K", linearize_upright, 0.1), ("K_pfl", linearize_pfl, 1000.0)):
        A, B = linearize(model)
        sampled = control.c2d(control.ss(A, B, np.eye(4), np.zeros((4, 1))), 2e-3, method="zoh")
        K, _, poles = control.dlqr(sampled.A, sampled.B, q * np.eye(4), np.eye(1))
        got = np.array(f.get(*(f"{prefix}_active_{i}" for i in range(1, 5))))
        assert np.allclose(got, K.ravel(), rtol=1e-9, atol=0.0), (prefix, got, K)
        assert np.max(np.abs(poles)) < 1.0
        continuous, _, _ = control.lqr(A, B, q * np.eye(4), np.eye(1))
        assert not np.allclose(got, continuous.ravel(), rtol=1e-3), "the sampled design differs"


def test_given_gains_are_used_when_design_is_off(fmu_dir):
    gains = ["controller.design_K=false", "controller.K_1=-1100", "controller.K_2=-60", "controller.K_3=-250",
             "controller.K_4=-20"]
    scenario = load_scenario("fig4_04_1khz").with_set(gains)
    scenario.stop_time = 0.3
    direct, cosim = simulate(scenario, direct=True), simulate(scenario, fmu_dir=fmu_dir)
    assert _max_difference(direct, cosim) <= 1e-9
    assert direct["tau_ref"][0] == pytest.approx(1100 * np.radians(-0.6) + 60 * np.radians(1.2), rel=1e-12)


def _non_default(instance, name):
    v = parameters(instance)[name]
    if v["type"] == "Boolean":
        return "false" if v["start"] else "true"
    return str(v["max"] if v["start"] != v["max"] else v["min"])


INTEGER_AND_BOOLEAN = [(i, n) for i in ("plant", "motor", "controller") for n, v in parameters(i).items()
                       if v["type"] in ("Integer", "Boolean")]


@pytest.mark.parametrize("instance, name", INTEGER_AND_BOOLEAN)
def test_every_integer_and_boolean_parameter_can_be_set_through_the_fmus(fmu_dir, instance, name):
    """The master writes each parameter with the FMU's declared type; the run equals --direct."""
    scenario = load_scenario("default").with_set([f"{instance}.{name}={_non_default(instance, name)}"])
    scenario.stop_time = 0.05
    direct, cosim = simulate(scenario, direct=True), simulate(scenario, fmu_dir=fmu_dir)
    assert _max_difference(direct, cosim) <= 1e-9
    assert np.array_equal(direct["mode"], cosim["mode"])


def test_integer_parameters_from_the_command_line(fmu_dir, tmp_path):
    r = acrobike("--fmu-dir", str(fmu_dir), "run", "fig4_24_1khz", "--set", "controller.strategy=2", "--set",
                 "plant.limit_model=2", "--stop-time", "0.05", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "fig4_24_1khz.csv").is_file()


def test_the_fmus_reason_reaches_the_user(fmu_dir, tmp_path):
    """A current-loop period that does not fit the drive's step (1e-4 s = 2.857 T_s, not m*T_s + T_s/k):
    the drive refuses the first doStep, and the CLI's one line says why, in the FMU's words."""
    r = acrobike("--fmu-dir", str(fmu_dir), "run", "default", "--set", "motor.T_s=3.5e-5", "--stop-time", "0.01",
                 "--out", str(tmp_path))
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 1 and len(lines) == 1, r.stderr
    assert lines[0].startswith("acrobike: the co-simulation stopped: motor: fmi2DoStep(t=0.0, h=0.0001) returned "
                               "DISCARD: ")
    assert "is neither an integer multiple nor an integer fraction of T_s = 3.5e-05 s, nor a sum m*T_s + T_s/k" \
        in lines[0]
    assert not (tmp_path / "default.csv").exists()


def test_the_system_file_says_what_a_run_records(fmu_dir, tmp_path):
    """The master reads each recorded value where the system's org.acrobike.record annotation names it:
    pointing tau_ref at the plant's energy changes that column alone; a file without the annotation or
    naming a variable the system lacks is refused."""
    import zipfile

    from orchestrator.config.ssp import make_ssp
    from orchestrator.engines.master import CoSimulationError, co_simulate

    scenario = load_scenario("fig4_04_1khz")
    scenario.stop_time = 0.05
    ssp = make_ssp(scenario, fmu_dir, tmp_path / "fig4_04_1khz.ssp")
    rows = co_simulate(ssp, 0.05)

    def rewritten(name, old, new):
        out = tmp_path / name
        with zipfile.ZipFile(ssp) as src, zipfile.ZipFile(out, "w") as dst:
            for item in src.infolist():
                data = src.read(item.filename)
                if item.filename == "SystemStructure.ssd":
                    assert old in data
                    data = data.replace(old, new)
                dst.writestr(item, data)
        return out

    energy = co_simulate(rewritten("energy.ssp", b'name="tau_ref" source="controller.tau_ref"',
                                   b'name="tau_ref" source="plant.energy"'), 0.05)
    assert not np.array_equal(energy["tau_ref"], rows["tau_ref"]) and np.all(energy["tau_ref"] > 0.0)
    for column in ("theta_b_deg", "theta_p_deg", "tau", "mode"):
        np.testing.assert_array_equal(energy[column], rows[column])
    with pytest.raises(CoSimulationError, match="comes from plant.nothing"):
        co_simulate(rewritten("bad.ssp", b'name="tau_ref" source="controller.tau_ref"',
                                      b'name="tau_ref" source="plant.nothing"'), 0.05)
    with pytest.raises(ValueError, match="no org.acrobike.record annotation"):
        co_simulate(rewritten("none.ssp", b'type="org.acrobike.record"', b'type="org.example.other"'), 0.05)
