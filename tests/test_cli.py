"""The acrobike command line: in-process through ``main(argv)``, and as a child process where only
a process shows the behaviour (its entry point, a closed pipe)."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from orchestrator.config.scenario import scenario_names
from orchestrator.output.recording import read_result

from conftest import cli as acrobike
from conftest import cli_process

ROOT = Path(__file__).resolve().parents[1]
FIGURES = ["fig4_04", "fig4_07", "fig4_09", "fig4_11", "fig4_14", "fig4_15", "fig4_18a", "fig4_18b", "fig4_23",
           "fig4_24", "fig4_25", "fig4_26", "fig4_27", "fig4_28", "fig4_29", "fig4_30", "fig4_31", "fig4_32",
           "fig4_33a", "fig4_33b", "fig4_34", "fig4_35", "fig4_36", "fig4_37", "default"]


def test_list_shows_every_thesis_experiment():
    """Through the real entry point, in a child process."""
    result = cli_process("list")
    assert result.returncode == 0, result.stderr
    listed = {line.split()[0] for line in result.stdout.splitlines() if line.startswith("  ")}
    assert set(FIGURES) <= listed
    assert listed == set(scenario_names())


def test_run_direct_writes_trace_plot_and_summary(tmp_path):
    result = acrobike("run", "fig4_24_1khz", "--direct", "--plot", "--out", str(tmp_path), "--stop-time", "1.0",
                      "--set", "controller.kp=700", "--set", "plant.theta_b0_deg=30")
    assert result.returncode == 0, result.stderr
    assert "theta_b" in result.stdout and "peak |tau|" in result.stdout
    assert "i_a" not in result.stdout, "no motor figures for the ideal-actuator system"
    rows = read_result(tmp_path / "fig4_24_1khz.csv")
    assert list(rows.dtype.names) == ["time", "theta_b_deg", "theta_p_deg", "omega_b", "omega_p", "tau", "tau_ref",
                                      "tau_d", "mode", "at_limit_b", "at_limit_p"]
    assert rows["time"][-1] == pytest.approx(1.0) and rows["theta_b_deg"][0] == pytest.approx(30.0)
    assert (tmp_path / "fig4_24_1khz.png").stat().st_size > 10000


def test_set_deg_alias_changes_the_initial_state(tmp_path):
    acrobike("run", "fig4_04", "--direct", "--out", str(tmp_path), "--stop-time", "0.01",
             "--set", "plant.theta_b0_deg=0.3")
    assert read_result(tmp_path / "fig4_04.csv")["theta_b_deg"][0] == pytest.approx(0.3)


def test_plot_command(tmp_path):
    acrobike("run", "fig4_04", "--direct", "--out", str(tmp_path), "--stop-time", "0.2")
    result = acrobike("plot", str(tmp_path / "fig4_04.csv"))
    assert result.returncode == 0 and (tmp_path / "fig4_04.png").is_file()


def test_plot_reads_an_fmpy_result_with_the_fmus_names(fmu_dir, tmp_path):
    """fmpy's simulate_fmu and write_csv on the plant FMU: quoted names, angles in radians."""
    from fmpy import simulate_fmu
    from fmpy.util import write_csv

    result = simulate_fmu(str(fmu_dir / "BicycleAcrobot.fmu"), stop_time=0.3, start_values={"theta_b0": 0.05})
    write_csv(str(tmp_path / "plant.csv"), result)
    rows = read_result(tmp_path / "plant.csv")
    assert rows["theta_b_deg"][0] == pytest.approx(np.degrees(0.05), rel=1e-12)
    assert rows["theta_b_deg"][-1] > rows["theta_b_deg"][0] + 0.5, "the bicycle falls"
    plotted = acrobike("plot", str(tmp_path / "plant.csv"))
    assert plotted.returncode == 0, plotted.stderr
    assert (tmp_path / "plant.png").stat().st_size > 10000
    (tmp_path / "bad.csv").write_text('"time","x"\n0.0,1.0\n')
    refused = acrobike("plot", str(tmp_path / "bad.csv"))
    assert refused.returncode == 2 and "no bicycle and pendulum angles" in refused.stderr
    assert len(refused.stderr.strip().splitlines()) == 1


BAD = [
    (("run", "fig9_99", "--direct"), "unknown scenario 'fig9_99'"),
    (("run", "fig4_24", "--direct", "--set", "controller.kq=3"), "unknown parameter controller.kq"),
    (("run", "fig4_24", "--direct", "--set", "motor.R_a=3"), "unknown instance 'motor'"),
    (("run", "fig4_24", "--direct", "--set", "plant.m_b=-1"),
     "plant.m_b = -1.0 kg is outside its bounds [0.001, 1000.0]"),
    (("run", "fig4_24", "--set", "plant.max_substep=1e-300"), "plant.max_substep = 1e-300 s is outside its bounds"),
    (("run", "default", "--set", "motor.V_an=1e308"), "motor.V_an = 1e+308 V is outside its bounds [1.0, 1000.0]"),
    (("run", "default", "--set", "motor.T_s=1e-12"), "motor.T_s = 1e-12 s is outside its bounds"),
    (("run", "fig4_24", "--set", "controller.strategy=2.5"), "controller.strategy must be an integer in [1, 7]"),
    (("run", "fig4_24", "--set", "controller.balance=3"), "controller.balance must be true or false"),
    (("run", "fig4_24", "--set", "controller.K_1=-900"),
     "controller.K_1 is used only with controller.design_K = false"),
    (("run", "fig4_24", "--direct", "--set", "plant.theta_b0_deg=45"), "beyond its limit"),
    (("run", "fig4_24", "--direct", "--set", "controller.kp"), "instance.name=value"),
    (("run", "fig4_24", "--direct", "--stop-time", "-1"), "stop_time"),
    (("plot", "no_such.csv"), "no such file"),
    (("optimize", "default"), "the start must rest on a stop"),
    (("optimize", "swingup_optimal", "--phases", "rest,hop"), "unknown phase 'hop'"),
    (("optimize", "swingup_optimal", "--cycles", "0"), "--cycles must be at least 1"),
    (("optimize", "swingup_optimal", "--drive-margin", "1.5"), "the drive margin is a share in (0, 1]"),
]


@pytest.mark.parametrize("args, message", BAD)
def test_user_mistakes_give_one_line_and_exit_code_2(args, message, tmp_path):
    result = acrobike(*args, "--out", str(tmp_path)) if args[0] in ("run", "optimize") else acrobike(*args)
    assert result.returncode == 2, (result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in result.stderr


def test_non_integer_rate_ratio_in_a_scenario_file(tmp_path):
    text = (ROOT / "orchestrator" / "scenarios" / "fig4_04_1khz.toml").read_text()
    bad = tmp_path / "bad_rates.toml"
    bad.write_text(text.replace("controller = 0.001", "controller = 0.0015"))
    result = acrobike("run", str(bad), "--direct", "--out", str(tmp_path))
    assert result.returncode == 2 and "not an integer multiple" in result.stderr


def test_missing_fmus_are_reported(tmp_path):
    result = acrobike("--fmu-dir", str(tmp_path / "nothing"), "run", "fig4_04", "--out", str(tmp_path))
    assert result.returncode == 2 and "acrobike build-fmus" in result.stderr


def test_validate_and_host_env(fmu_dir):
    result = acrobike("--fmu-dir", str(fmu_dir), "validate")
    assert result.returncode == 0, result.stderr
    assert result.stdout.count(": valid") == 5
    env = acrobike("host-env")
    lines = env.stdout.splitlines()
    assert env.returncode == 0 and lines[0].startswith("LD_PRELOAD=") and lines[1].startswith("PYTHONPATH=")


@pytest.mark.parametrize("instance, fmu", [("plant", "BicycleAcrobot"), ("motor", "DCMotorDrive"),
                                           ("controller", "Supervisor"), ("sensors", "Sensors"),
                                           ("actuator", "TorqueActuator")])
def test_set_addresses_exactly_the_fmu_parameters(instance, fmu, fmu_dir):
    """--set and scenario files accept the FMU's parameter names, no more, no fewer."""
    from fmpy import read_model_description

    from orchestrator.config.parameters import parameter_table

    md = read_model_description(str(fmu_dir / f"{fmu}.fmu"))
    fmu_names = {v.name for v in md.modelVariables if v.causality == "parameter"}
    assert set(parameter_table(instance)) == fmu_names


def test_a_long_plot_title_fits_the_figure():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from orchestrator.config.scenario import load_scenario
    from orchestrator.output.plotting import fit_title

    scenario = load_scenario("default")
    fig = plt.figure(figsize=(8, 8.8))
    text = fit_title(fig, f"{scenario.name}: {scenario.title}")
    fig.canvas.draw()
    box, page = text.get_window_extent(), fig.bbox
    plt.close(fig)
    assert page.x0 <= box.x0 and box.x1 <= page.x1, (box, page)
    assert "\n" in text.get_text(), "the default scenario's title needs two lines at this width"


def test_each_run_says_what_produced_it_and_tags_keep_runs_apart(tmp_path, fmu_dir):
    import json

    from fmpy import read_model_description

    for tag, tilt in (("a", "0.3"), ("b", "0.5")):
        result = acrobike("run", "fig4_04", "--direct", "--out", str(tmp_path), "--stop-time", "0.02", "--tag", tag,
                          "--set", f"plant.theta_b0_deg={tilt}")
        assert result.returncode == 0, result.stderr
    a, b = (json.loads((tmp_path / f"fig4_04-{t}.json").read_text()) for t in "ab")
    assert a["set"] == ["plant.theta_b0_deg=0.3"] and b["set"] == ["plant.theta_b0_deg=0.5"]
    assert read_result(tmp_path / "fig4_04-b.csv")["theta_b_deg"][0] == pytest.approx(0.5)
    assert a["scenario"] == "fig4_04" and a["path"] == "direct" and a["fmus"] == {}
    assert a["stop_time"] == 0.02 and a["rates"]["controller"] == 1e-4 and a["versions"]["numpy"]
    assert a["git_revision"] is None or len(a["git_revision"]) == 40
    result = acrobike("--fmu-dir", str(fmu_dir), "run", "default", "--out", str(tmp_path), "--stop-time", "0.01")
    assert result.returncode == 0, result.stderr
    fmus = json.loads((tmp_path / "default.json").read_text())["fmus"]
    assert fmus == {name: read_model_description(str(fmu_dir / f"{name}.fmu")).guid
                    for name in ("Supervisor", "DCMotorDrive", "BicycleAcrobot")}
    # the system the run used is kept beside it: the SSD with the scenario's bindings, and the same FMUs
    import zipfile

    with zipfile.ZipFile(tmp_path / "default.ssp") as ssp:
        names = ssp.namelist()
        assert "SystemStructure.ssd" in names and b"ParameterBindings" in ssp.read("SystemStructure.ssd")
        for name in fmus:
            (member,) = [n for n in names if n.endswith(f"{name}.fmu")]
            assert ssp.read(member) == (fmu_dir / f"{name}.fmu").read_bytes()
    assert "system: default.ssp (OMSimulator: default_omsimulator.py)" in result.stdout
    assert "SSP = HERE / 'default.ssp'" in (tmp_path / "default_omsimulator.py").read_text(encoding="utf-8")
    assert not (tmp_path / "fig4_04-a.ssp").exists(), "a direct run has no system"
    refused = acrobike("run", "fig4_04", "--direct", "--tag", "a/b")
    assert refused.returncode == 2 and "--tag takes letters" in refused.stderr


def test_the_progress_bar_is_tqdms_and_only_where_asked_for(tmp_path, monkeypatch):
    # the bar shows from the start instead of after 1 s, so that a short run would show it
    monkeypatch.setattr("orchestrator.cli.PROGRESS_DELAY", 0.0)
    common = ("run", "fig4_24", "--direct", "--out", str(tmp_path), "--stop-time", "0.05")
    piped = acrobike(*common)
    forced = acrobike(*common, "--progress")
    quiet = acrobike(*common, "--progress", "--quiet")
    assert all(r.returncode == 0 for r in (piped, forced, quiet)), forced.stderr
    assert piped.stderr == "" and quiet.stderr == "", "quiet when stderr is not a terminal, and with --quiet"
    assert "100/100 %" in forced.stderr and "<00:00]" in forced.stderr, forced.stderr[-300:]


def test_a_reader_that_goes_away_gives_no_traceback():
    # `acrobike list | head -1`, made certain: the pipe is closed before the command writes to it
    child = subprocess.Popen([sys.executable, "-m", "orchestrator", "list"], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, cwd=ROOT)
    child.stdout.close()
    err = child.stderr.read()
    assert child.wait(timeout=60) == 141
    assert "Traceback" not in err and "BrokenPipe" not in err, err


@pytest.mark.slow
def test_optimize_writes_the_best_throw_of_the_thesis_drive(tmp_path):
    """`acrobike optimize`: the thesis drive's best throw from (30°, 110°), its JSON, CSV and plot (`make test`
    solves the same problem: tests/test_optimal.py::test_the_thesis_drive_gets_the_bicycle_1_degree_off_its_stop)."""
    import json

    result = acrobike("optimize", "default", "--set", "plant.theta_b0_deg=30", "--set", "plant.theta_p0_deg=110",
                      "--goal", "reach", "--guesses", "1", "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr
    assert "momentum bound: 6.27 of 7.31 N m s needed (impossible)" in result.stdout
    summary = json.loads((tmp_path / "optimize.json").read_text())
    assert summary["feasible"] and summary["solver_status"] == "Solve_Succeeded"
    assert summary["final_theta_b_deg"] == pytest.approx(29.02, abs=0.05)
    assert (summary["V_batt"], summary["I_max"], summary["R"]) == (24.0, pytest.approx(14.7), 72.0)
    assert summary["rotor_in_plant"]
    for name in ("open_loop_contact", "open_loop_thesis"):
        assert summary["checks"][name]["max_dtheta_b_deg"] < 0.2, name
        assert summary["checks"][name]["closest_theta_b_deg"] == pytest.approx(29.0, abs=0.2), name
    rows = np.genfromtxt(tmp_path / "trajectory.csv", delimiter=",", names=True)
    assert rows.dtype.names == ("time", "theta_b_deg", "theta_p_deg", "omega_b", "omega_p", "tau", "i_a", "v_a")
    assert rows["theta_b_deg"][0] == pytest.approx(30.0) and np.abs(rows["i_a"]).max() <= 14.7 + 1e-5
    assert (tmp_path / "trajectory.png").stat().st_size > 10_000


def test_a_negative_range_may_follow_its_option_as_a_separate_word():
    from orchestrator.cli import build_parser, joined_ranges

    argv = ["roa", "default", "--theta-b-deg", "-1:1:21", "--theta-p-deg", "-2.5", "--omega-b", "-.5:0.5:3",
            "--set", "disturbance.magnitude=-3"]
    args = build_parser().parse_args(joined_ranges(argv))
    assert (args.theta_b_deg, args.theta_p_deg, args.omega_b) == ("-1:1:21", "-2.5", "-.5:0.5:3")
    assert joined_ranges(["roa", "default", "--theta-b-deg", "--help"])[-1] == "--help", "an option stays an option"
