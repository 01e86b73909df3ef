"""`acrobike show`, the LQR designs in the run's NAME.json, and the controller's model under --set and
--spread: nominal (one controller for every plant) or exact (redesigned for each)."""

import hashlib
import json

import numpy as np
import pytest

from orchestrator.cli import _sweep_scenario, _write_sweep_json, build_parser
from orchestrator.config.design import lqr_designs
from orchestrator.config.scenario import SCENARIO_DIR, load_scenario
from orchestrator.output.provenance import describe

from conftest import cli as acrobike

#: Eq. 4.16: the LQR gain on Table 2.1's plant, Q = 0.1 I, R = 1; its closed-loop poles are Eq. 4.17's
K_EQ_4_16 = [-975.63, -57.24, -227.34, -19.74]


def test_the_designed_lqr_is_eq_4_16_with_stable_poles():
    designs = lqr_designs(load_scenario("fig4_04_1khz"))
    assert designs["lqr"]["designed"] and designs["lqr"]["domain"] == "s"
    assert designs["lqr"]["K"] == pytest.approx(K_EQ_4_16, abs=0.005)
    assert [real for real, _ in designs["lqr"]["poles"]] == pytest.approx([-10.99, -8.09, -4.20, -4.16], abs=0.005)
    assert all(real < 0 for real, _ in designs["lqr"]["poles"] + designs["pfl_lqr"]["poles"])
    sampled = lqr_designs(load_scenario("swingup"))["lqr"]
    assert sampled["domain"] == "z" and all(abs(complex(*p)) < 1.0 for p in sampled["poles"])


def test_show_lists_values_units_bounds_differences_and_the_design(capsys):
    result = acrobike("show", "fig4_04_1khz", "--set", "plant.m_p=5.5")
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert "* m_p = 5.5 kg  (default: 5.0 kg)  [0.001, 1000.0]  pendulum mass (Table 2.1)" in lines
    assert "  kp = 700.0 1/s2  [0.0, 1000000.0]  PD proportional gain ω0² (Eq. 4.45a)" in lines
    assert any(line.startswith("* theta_b0 = -0.010471975511965976 (-0.6°)  (default: 0.008726646259971648 (0.5°))")
               for line in lines)
    assert any(line.startswith("* strategy = 1 (lqr)  (default: 4 (pfl_pd))") for line in lines)
    assert "6 parameter(s) marked * differ from default" in lines
    lqr = next(line for line in lines if line.startswith("lqr: K = "))
    assert lqr.startswith("lqr: K = [-1023.59, -64.3182, -240.707, -22.1344] (designed on the controller's model)")
    assert "[the controller's model: follows plant.m_p]" in result.stdout
    nominal = acrobike("show", "fig4_04_1khz", "--set", "plant.m_p=5.5", "--controller-model", "nominal").stdout
    assert "lqr: K = [-975.628, -57.2364, -227.344, -19.7419]" in nominal
    assert "[the controller's model: pinned]" in nominal


def test_nominal_pins_the_controller_to_the_scenario_plant_and_exact_redesigns():
    scenario = load_scenario("fig4_04_1khz")
    exact = scenario.with_set(["plant.m_p=5.5"])
    nominal = scenario.with_controller_model("nominal").with_set(["plant.m_p=5.5"])
    assert exact.to_setup().controller_model.m_p == 5.5 and exact.controller_model == "exact"
    assert nominal.to_setup().controller_model.m_p == 5.0 and nominal.to_setup().plant.m_p == 5.5
    assert lqr_designs(nominal)["lqr"]["K"] == lqr_designs(scenario)["lqr"]["K"]
    assert lqr_designs(exact)["lqr"]["K"][0] == pytest.approx(-1023.59, abs=0.01)
    with pytest.raises(ValueError, match="did you mean `nominal`"):
        scenario.with_controller_model("nomnal")
    with pytest.raises(ValueError, match="already pinned"):
        nominal.with_controller_model("exact")


def test_swingup_monte_carlo_means_the_same_with_the_nominal_default():
    """docs/swingup.md pins the controller's model to Table 2.1 with --set controller.*; nominal pins the same
    values, so the 500 plants see the same controllers either way."""
    pins = [f"controller.{n}={v}" for n, v in (("m_b", 31.118), ("m_p", 5.0), ("r_b", 0.4), ("r_p", 0.2), ("l", 0.72))]
    drawn = ["plant.m_b=33.0", "plant.m_p=4.6", "plant.r_b=0.42", "plant.r_p=0.19", "plant.l=0.75"]
    scenario = load_scenario("swingup")
    documented = scenario.with_set(pins).with_set(drawn).to_setup()
    nominal = scenario.with_controller_model("nominal").with_set(pins).with_set(drawn).to_setup()
    assert nominal.controller_model == documented.controller_model and nominal.plant == documented.plant


@pytest.mark.parametrize("argv, model", [
    (["sweep", "fig4_04_1khz", "--monte-carlo", "2", "--spread", "plant.m_b=5%"], "nominal"),
    (["sweep", "fig4_04_1khz", "--vary", "plant.m_b=30:32:2"], "exact"),
    (["sweep", "fig4_04_1khz", "--monte-carlo", "2", "--spread", "plant.m_b=5%", "--controller-model", "exact"],
     "exact"),
    (["roa", "fig4_04_1khz", "--theta-b-deg", "0:1:2", "--theta-p-deg", "0", "--controller-model", "nominal"],
     "nominal"),
])
def test_sweeps_say_which_controller_model_they_used(argv, model, tmp_path, capsys):
    args = build_parser().parse_args(argv)
    scenario = _sweep_scenario(args)
    assert scenario.controller_model == model
    info = json.loads(_write_sweep_json(tmp_path / "sweep.json", scenario, args).read_text())
    assert info["controller_model"] == model and info["options"]["scenario"] == "fig4_04_1khz"
    assert f"controller's model: {model}:" in capsys.readouterr().out


def test_the_run_json_records_the_files_their_hashes_and_the_lqr_designs():
    scenario = load_scenario("fig4_24_1khz")
    info = json.loads(json.dumps(describe(scenario, [], True, None)))
    files = [SCENARIO_DIR / f"{n}.toml" for n in ("fig4_24_1khz", "fig4_24", "default")]
    assert [f["path"] for f in info["scenario_files"]] == [str(p.resolve()) for p in files]
    assert info["scenario_files"][0]["sha256"] == hashlib.sha256(files[0].read_bytes()).hexdigest()
    assert info["controller_model"] == "exact"
    assert np.allclose(info["lqr"]["lqr"]["K"], K_EQ_4_16, atol=0.005)


def test_run_with_a_nominal_controller_records_it(tmp_path):
    result = acrobike("run", "fig4_04_1khz", "--direct", "--stop-time", "0.2", "--set", "plant.m_p=5.5",
                      "--controller-model", "nominal", "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    info = json.loads((tmp_path / "fig4_04_1khz.json").read_text())
    assert info["controller_model"] == "nominal" and info["set"] == ["plant.m_p=5.5"]
    assert np.allclose(info["lqr"]["lqr"]["K"], K_EQ_4_16, atol=0.005)
