"""Plots that explain themselves: stops, torques, modes and drive panels; titles broken at phrases; runs
overlaid and named; units in NAME.json; the sweep's plot for every kind of sweep."""

import json
import math

import matplotlib
import numpy as np
import pytest

from orchestrator.cli import main
from orchestrator.output.plotting import Trace, draw_runs, panel_kinds, plot_runs, trace_from_csv, wrap_phrases
from orchestrator.output.recording import UNITS, read_result
from orchestrator.runtypes import RECORD_DTYPE
from orchestrator.studies import sweeps
from plant import PlantParams

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def _rows(theta_b_deg=1.0, modes=(1, 3), current=0.0, duration=1.0):
    """1 ms rows: θb and θp constant, the modes in turn (equal shares), τ = 2 N m, τ_ref = 3 N m, i_a and v_a."""
    t = np.arange(0.0, duration + 5e-4, 1e-3)
    rows = np.zeros(len(t), dtype=RECORD_DTYPE)
    rows["time"], rows["theta_b_deg"], rows["theta_p_deg"] = t, theta_b_deg, 2.0
    rows["mode"] = np.array(modes)[np.minimum((t / duration * len(modes)).astype(int), len(modes) - 1)]
    rows["tau"], rows["tau_ref"], rows["i_a"], rows["v_a"] = 2.0, 3.0, current, 2.0 * current
    return rows


def _figure(traces):
    fig = draw_runs(traces)
    axes = fig.get_axes()
    return fig, axes


def _labels(ax):
    return ax.get_legend_handles_labels()[1]


def test_panels_follow_what_the_trace_has():
    ideal = _rows()[["time", "theta_b_deg", "theta_p_deg", "tau", "tau_ref", "tau_d", "mode"]]
    assert panel_kinds([ideal]) == ["angles", "torque", "mode"]
    assert panel_kinds([_rows(current=1.5)]) == ["angles", "torque", "mode", "current", "voltage"]
    assert panel_kinds([_rows(current=0.0)]) == ["angles", "torque", "mode"], "a current that is all 0: no drive"


def test_current_and_voltage_on_their_own_axes_and_tau_ref_with_the_drive():
    fig, axes = _figure([Trace(_rows(current=1.5))])
    assert [ax.get_ylabel() for ax in axes] == ["angle [deg]", "torque [N m]", "mode", "current $i_a$ [A]",
                                                "voltage $v_a$ [V]"]
    assert axes[3].lines[0].get_ydata()[0] == 1.5 and axes[4].lines[0].get_ydata()[0] == 3.0
    assert _labels(axes[1]) == [r"$\tau$", r"$\tau_{ref}$ (to the drive)"]
    plt.close(fig)
    fig, axes = _figure([Trace(_rows(current=0.0))])
    assert _labels(axes[1]) == [r"$\tau$"], "without the drive τ_ref is τ: not drawn"
    plt.close(fig)


def test_the_mode_panel_names_the_modes_the_run_used_only():
    fig, axes = _figure([Trace(_rows(modes=(1, 3)))])
    assert [t.get_text() for t in axes[2].get_yticklabels()] == ["swing-up", "balance (LQR)"]
    plt.close(fig)
    fig, axes = _figure([Trace(_rows(modes=(3,)))])
    assert [t.get_text() for t in axes[2].get_yticklabels()] == ["balance (LQR)"]
    plt.close(fig)


def test_the_stops_are_drawn_when_the_run_comes_near_them_and_named_otherwise():
    fig, axes = _figure([Trace(_rows(theta_b_deg=20.0), params=PlantParams(theta_b_lim=math.radians(25.0)))])
    stops = sorted(line.get_ydata()[0] for line in axes[0].lines if line.get_label() != "_nolegend_"
                   and "stop" in line.get_label())
    assert stops == [25.0], "the bicycle's stop of this plant, not Table 2.1's"
    assert axes[0].get_ylim()[0] <= -25.0 and axes[0].get_ylim()[1] >= 25.0
    assert "bicycle stop ±25°" in _labels(axes[0]) and "pendulum stop ±110°" not in _labels(axes[0])
    assert "pendulum ±110°" in " ".join(t.get_text() for t in axes[0].texts)
    plt.close(fig)
    fig, axes = _figure([Trace(_rows(theta_b_deg=1.0))])
    assert axes[0].get_ylim()[1] < 10.0, "a small run keeps a view that shows it"
    assert "stops beyond the view: bicycle ±30°, pendulum ±110°" in [t.get_text() for t in axes[0].texts]
    plt.close(fig)


def test_an_overlay_names_its_runs_by_line_style(tmp_path):
    traces = [Trace(_rows(), "first"), Trace(_rows(theta_b_deg=3.0), "second")]
    fig, axes = _figure(traces)
    styles = [line.get_linestyle() for line in axes[0].lines[:4]]
    assert styles == ["-", "-", "--", "--"]
    legend = fig.legends[0]
    assert [t.get_text() for t in legend.get_texts()] == ["first", "second"]
    plt.close(fig)
    assert plot_runs(traces, tmp_path / "two.png").stat().st_size > 10000


def test_titles_break_between_phrases():
    title = ("default with measured states: potentiometer, IMU and the rates by Eq. 3.36-3.37 between plant "
             "and controller")
    assert wrap_phrases(title, 60) == ["default with measured states: potentiometer, IMU and the",
                                       "rates by Eq. 3.36-3.37 between plant and controller"]
    assert wrap_phrases("fig4_30: PFL swing-up, then LQR (Eq. 4.40)\n--set plant.m_p=5.5", 40) == [
        "fig4_30: PFL swing-up, then LQR", "(Eq. 4.40)", "--set plant.m_p=5.5"]
    assert all(len(line) <= 30 for line in wrap_phrases(title, 30))


def test_plot_overlays_runs_named_from_their_sidecars(tmp_path, capsys):
    out = tmp_path / "res"
    for extra in ([], ["--set", "plant.theta_b0_deg=0.3", "--tag", "low"]):
        args = ["run", "fig4_04_1khz", "--direct", "--quiet", "--stop-time", "0.2", "--out", str(out), *extra]
        assert main(args) == 0
    trace, title = trace_from_csv(out / "fig4_04_1khz-low.csv")
    assert trace.label == "fig4_04_1khz --tag low --set plant.theta_b0_deg=0.3"
    assert title.endswith("\n--set plant.theta_b0_deg=0.3; --tag low") and title.startswith("fig4_04_1khz: ")
    other = tmp_path / "other.csv"
    other.write_text("time,theta_b,theta_p\n0,0.1,0.2\n0.1,0.1,0.3\n")
    assert trace_from_csv(other)[0].label == "other.csv"
    capsys.readouterr()
    assert main(["plot", str(out / "fig4_04_1khz.csv"), str(out / "fig4_04_1khz-low.csv"), str(other)]) == 0
    png = out / "fig4_04_1khz_vs_fig4_04_1khz-low_vs_other.png"
    assert f"plot: {png}" in capsys.readouterr().out and png.stat().st_size > 10000
    assert main(["plot", str(out / "fig4_04_1khz.csv"), str(tmp_path / "missing.csv")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no such file" in err[0]


def test_the_sidecar_gives_the_units_and_the_csv_stays_readable(tmp_path):
    assert main(["run", "default", "--direct", "--quiet", "--stop-time", "0.01", "--out", str(tmp_path)]) == 0
    units = json.loads((tmp_path / "default.json").read_text())["units"]
    header = (tmp_path / "default.csv").read_text().splitlines()[0].split(",")
    assert list(units) == header, "one unit per column, in order"
    assert units["theta_b_deg"] == "deg" and units["omega_b"] == "rad/s" and units["i_a"] == "A"
    assert read_result(tmp_path / "default.csv").dtype.names == tuple(header)
    assert main(["run", "fig4_04", "--direct", "--quiet", "--stop-time", "0.01", "--out", str(tmp_path)]) == 0
    assert "i_a" not in json.loads((tmp_path / "fig4_04.json").read_text())["units"]
    assert set(UNITS) == set(RECORD_DTYPE.names)


def _sweep_table(varied, spread, n=40):
    rng = np.random.default_rng(3)
    names = list(varied) + list(spread)
    inputs = [tuple(rng.uniform(4.5, 5.5) for _ in names) for _ in range(n)]
    results = [{"balanced": int(v[-1] < 5.0), "time_to_balance": 1.0, "peak_tau": 1.0, "peak_i_a": math.nan,
                "error": 0} for v in inputs]
    return sweeps._table(names, inputs, results)


@pytest.mark.parametrize("varied, spread, panels", [([], ["plant.m_p", "plant.m_b"], 2),
                                                     (["plant.m_b"], ["plant.m_p"], 2),
                                                     (["plant.m_b", "plant.r_b", "plant.l"], [], 3)])
def test_a_sweep_always_writes_its_plot(tmp_path, varied, spread, panels, monkeypatch):
    table = _sweep_table(varied, spread)
    counted = []
    monkeypatch.setattr(plt.Figure, "savefig", lambda fig, *a, **k: counted.append(len(fig.get_axes())))
    assert sweeps.plot_sweep(table, varied, tmp_path / "s.png", "fig4_04", {n: 10.0 for n in spread}) is not None
    assert counted == [panels]


def test_the_sweep_plot_names_n_the_spreads_and_the_units(tmp_path):
    table = _sweep_table([], ["plant.m_p"])
    title = sweeps.sweep_title(table, "default", {"plant.m_p": 10.0})
    balanced = int(table["balanced"].sum())
    assert title == (f"default: N = 40 runs, {balanced} balanced ({100 * balanced / 40:.0f} %)\n"
                     "uniform spread: plant.m_p ±10 %")
    assert sweeps.axis_label("plant.m_p") == "plant.m_p [kg]"
    assert sweeps.axis_label("plant.theta_b0_deg") == "plant.theta_b0_deg [deg]"
    assert sweeps.axis_label("disturbance.magnitude") == "disturbance.magnitude [N m]"
    assert sweeps.plot_sweep(table, [], tmp_path / "mc.png", "default").stat().st_size > 10000


def test_no_drive_current_without_a_drive():
    rows = _rows(theta_b_deg=0.0, modes=(3,))
    rows["theta_p_deg"] = 0.0
    assert math.isnan(sweeps.evaluate(rows)["peak_i_a"]), "an ideal actuator's trace: current all zero"
    assert math.isnan(sweeps.evaluate(rows[["time", "theta_b_deg", "theta_p_deg", "omega_b", "omega_p",
                                            "tau"]])["peak_i_a"])
    rows["i_a"][10] = -4.0
    assert sweeps.evaluate(rows)["peak_i_a"] == 4.0
    assert sweeps.evaluate(rows)["time_to_balance"] == 0.0
    assert sweeps.evaluate(rows, with_motor=False)["peak_i_a"] != sweeps.evaluate(rows)["peak_i_a"]


def test_the_batch_engine_has_no_drive_current_without_a_drive_and_no_time_to_balance_unbalanced():
    """The kernels as Python (the build's arithmetic): the ideal actuator's peak_i_a is NaN, the drive's not;
    a run that ends off upright has no time to balance."""
    from orchestrator.config.scenario import load_scenario
    from orchestrator.engines.batch import simulate_batch

    setups = []
    for name in ("fig4_04_1khz", "default"):
        scenario = load_scenario(name).with_set(["disturbance.magnitude=0"])
        scenario.stop_time = 0.05
        setups.append(scenario.to_setup())
    table, _ = simulate_batch(setups, compiled=False)
    assert math.isnan(table["peak_i_a"][0]) and table["peak_i_a"][1] > 0.1
    assert np.all(table["balanced"] == 0) and np.all(np.isnan(table["time_to_balance"]))

