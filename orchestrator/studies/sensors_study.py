"""What sensor errors the balance and the swing-up tolerate (``python -m orchestrator.studies.sensors_study``).

One error at a time, the others ideal, the sensors sampling at the controller's 1 kHz between plant
and Supervisor, the ideal actuator:

* ``lqr``: the LQR of Eq. 4.16 (``fig4_04_1khz``) from the default start (0.5°, 1°), 5 s, without
  and with the default scenario's push (5.1 N m for 100 ms, here at 2 s);
* ``pfl_lqr``: the PFL-LQR of Eq. 4.40 the same way;
* ``swing_up``: the learned throw from the limits (``swingup``, 30°, 110°), 10 s.

A run *stays up* when it is near upright, off the stops, over its last 0.5 s: |θb| < 5°, |θp| < 45°
(a constant IMU bias b leaves the LQR loop at rest leaning, at θb = 6.2·b, θp = −106·b, which stays
up). Each noise level runs over ``SEEDS`` seeds; the deterministic errors (bias, quantisation, delay)
once. The filter's T_f is studied with the rates by difference of angles with 0.02° of noise each.

The parts (``--part``): ``success`` writes ``sensors_success.csv``; ``realistic`` runs ``default_sensors``'
sensors on each controller and on ``default`` over 32 seeds (``sensors_realistic.csv``); ``swing_up``
runs the throw from docs/swingup.md's 46 starts at the stops with a few sensor cases
(``sensors_swing_up.csv``); ``roa`` maps, for the two balance controllers, which starts at rest stay up
(``roa_starts``) against each error (``sensors_roa.csv``), and the maps with ideal and with
``default_sensors``' sensors (``sensors_roa_map.csv``). ``--plot`` draws the figures of docs/sensors.md
from the tables. The sweeps run on the batch engine, the swing-up on the scalar one.
"""

from __future__ import annotations

import argparse
import math
import tomllib
from pathlib import Path

import numpy as np

from ..config.scenario import SCENARIO_DIR, Scenario, from_dict, load_scenario, scenario_data
from .sweeps import Cluster, run_points, sweep

#: Seeds per noise level.
SEEDS = 8
IDEAL = {"pot_resolution": 0.0, "pot_noise": 0.0, "imu_noise": 0.0, "imu_bias": 0.0, "imu_drift": 0.0,
         "gyro_noise": 0.0, "rate_estimator": 0, "filter_time": 0.0, "delay": 0, "seed": 0}
#: The rates by difference (Eq. 3.36) of angles with 0.02° of noise each, for the filter's T_f (Eq. 3.37).
DIFFERENCE = ("sensors.rate_estimator=1", "sensors.imu_noise_deg=0.02", "sensors.pot_noise_deg=0.02")
#: (the --set name, its values, whether it is random, the other settings) for each error studied.
ERRORS = (
    ("sensors.imu_noise_deg", (0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0), True, ()),
    ("sensors.pot_noise_deg", (0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0), True, ()),
    ("sensors.imu_drift_deg", (0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1), True, ()),
    ("sensors.imu_bias_deg", (-1.0, -0.5, -0.2, -0.1, -0.05, -0.02, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0), False, ()),
    ("sensors.pot_resolution_deg", (0.01, 0.02, 0.05, 0.083, 0.1, 0.2, 0.5, 1.0), False, ()),
    ("sensors.delay", (1, 2, 3, 5, 10, 20, 50), False, ()),
    ("sensors.filter_time", (0.0, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2), True, DIFFERENCE),
)
#: The controllers studied and whether the push is studied for them.
CONTROLLERS = {"lqr": True, "pfl_lqr": True, "swing_up": False}
#: The throw's runs [s]: docs/swingup.md's target is a balance within 10 s.
SWING_UP_STOP = 10.0
#: The errors and levels of the ROA part (one seed per level: the map averages over its starts).
ROA_ERRORS = (
    ("sensors.imu_noise_deg", (0.05, 0.2, 0.5, 1.0), ()),
    ("sensors.imu_drift_deg", (0.01, 0.05, 0.1, 0.2), ()),
    ("sensors.pot_resolution_deg", (0.083, 0.5, 1.0, 2.0), ()),
    ("sensors.delay", (5, 20, 30, 50), ()),
    ("sensors.filter_time", (0.0, 0.02, 0.05, 0.1, 0.2), DIFFERENCE),
)
#: The starts at rest of the ROA maps: the region is a band along θp ≈ −12·θb, so the grid is θb0
#: [deg] by the offset θp0 + 12·θb0 [deg] (an area-preserving shear), within the pendulum's limits.
ROA_THETA_B = np.arange(-8.0, 8.01, 0.5)
ROA_OFFSET = np.arange(-25.0, 25.01, 1.0)
ROA_SLOPE = -12.0
ROA_STOP = 3.0
#: The scenario whose [sensors] section (values and reasons) is the realistic set of the study.
SCENARIO_SENSORS = "default_sensors"


def with_sensors(name: str, sensors: dict, stop_time: float | None = None) -> Scenario:
    """Scenario ``name`` on its system with the sensors between plant and controller.

    Parameters
    ----------
    name : str
        A shipped scenario.
    sensors : dict
        The Sensors FMU's parameters (``IDEAL``, changed); they sample at the controller's rate.
    stop_time : float, optional
        Its stop time [s]; the scenario's by default.

    Returns
    -------
    Scenario
    """
    data = scenario_data(name)
    data["system"] = data.get("system", "ideal") + "_sensors"
    data["rates"]["sensors"] = data["rates"]["controller"]
    data["sensors"] = dict(sensors, sample_period=data["rates"]["controller"])
    if stop_time is not None:
        data["stop_time"] = stop_time
    return from_dict(name, data)


def study_scenario(stop_time: float = 5.0, push: bool = False) -> Scenario:
    """`fig4_04_1khz`'s LQR at 1 kHz from the default start, on the ideal-actuator system with ideal
    sensors; with ``push``, 5.1 N m for 100 ms at 2 s."""
    push_settings = ["disturbance.magnitude=5.1", "disturbance.start=2.0", "disturbance.duration=0.1"]
    return with_sensors("fig4_04_1khz", IDEAL, stop_time).with_set(
        ["plant.theta_b0_deg=0.5", "plant.theta_p0_deg=1.0", *(push_settings if push else [])])


def controller_scenario(controller: str, push: bool = False, stop_time: float | None = None) -> Scenario:
    """The study's scenario of ``controller`` (``CONTROLLERS``) with ideal sensors.

    Parameters
    ----------
    controller : str
        ``lqr``, ``pfl_lqr`` or ``swing_up``.
    push : bool
        With the push at 2 s (the balance controllers only).
    stop_time : float, optional
        [s]; by default 5 s for the balance, ``SWING_UP_STOP`` for the throw (docs/swingup.md's target:
        balanced within 10 s).

    Returns
    -------
    Scenario
    """
    if controller == "swing_up":
        if push:
            raise ValueError("the swing-up is studied without the push")
        return with_sensors("swingup", IDEAL, stop_time or SWING_UP_STOP)
    strategy = {"lqr": 1, "pfl_lqr": 5}[controller]
    return study_scenario(stop_time or 5.0, push).with_set([f"controller.strategy={strategy}"])


def stays_up(table: np.ndarray) -> np.ndarray:
    """Per run: near upright, off the stops, over the last 0.5 s (|θb| < 5°, |θp| < 45°; the sweeps'
    ``late_*`` fields)."""
    return (table["late_theta_b_deg"] < 5.0) & (table["late_theta_p_deg"] < 45.0)


def _vary(name: str, values, random: bool, seeds: int) -> dict:
    vary = {name: np.array(values, dtype=float)}
    if random:
        vary["sensors.seed"] = np.arange(1, seeds + 1, dtype=float)
    return vary


def success_rows(controller: str, push: bool, client) -> list[str]:
    """The success part for one controller: a CSV line per error level (``ERRORS``, ``SEEDS``)."""
    scenario = controller_scenario(controller, push)
    lines = []
    for name, values, random, others in ERRORS:
        base = scenario.with_set(list(others)) if others else scenario
        table = sweep(base, vary=_vary(name, values, random, SEEDS), client=client, progress=False)
        column, up = name.replace(".", "_"), stays_up(table)
        for value in values:
            rows = np.isclose(table[column], value)
            lines.append(f"{controller},{int(push)},{name},{value},{int(rows.sum())},{up[rows].mean():.3f},"
                         f"{np.max(table['peak_tau'][rows]):.2f},{np.max(table['late_theta_b_deg'][rows]):.3f},"
                         f"{np.max(table['late_theta_p_deg'][rows]):.2f}")
            print(lines[-1], flush=True)
    return lines


def roa_starts() -> list[tuple[float, float]]:
    """The (θb0, θp0) [deg] of the ROA maps: ``ROA_THETA_B`` by ``ROA_OFFSET`` along ``ROA_SLOPE``, |θp0| ≤ 108°."""
    starts = [(float(b), float(ROA_SLOPE * b + d)) for b in ROA_THETA_B for d in ROA_OFFSET]
    return [(b, p) for b, p in starts if abs(p) <= 108.0]


def roa_cell_deg2() -> float:
    """The area of one start of the ROA maps [deg²] (the shear keeps areas)."""
    return float((ROA_THETA_B[1] - ROA_THETA_B[0]) * (ROA_OFFSET[1] - ROA_OFFSET[0]))


def _starts_up(scenario: Scenario, settings: list[str], starts, client) -> tuple[np.ndarray, np.ndarray]:
    """Which of ``starts`` ((θb0, θp0) [deg], at rest) stay up with ``settings`` applied, and their peak
    torques [N m]."""
    points = [(*settings, f"plant.theta_b0_deg={b!r}", f"plant.theta_p0_deg={p!r}") for b, p in starts]
    results = run_points(scenario, points, client=client, progress=False)
    table = {name: np.array([r[name] for r in results]) for name in ("late_theta_b_deg", "late_theta_p_deg",
                                                                      "peak_tau")}
    return stays_up(table), table["peak_tau"]


def roa_rows(controller: str, client) -> list[str]:
    """The ROA part for one balance controller: the area of starts at rest that stay up, ideal and per
    error level (``ROA_ERRORS``), a CSV line each."""
    scenario = controller_scenario(controller, stop_time=ROA_STOP)
    cases = [("ideal", 0, [])] + [(name, value, [*others, f"{name}={value!r}", "sensors.seed=1"])
                                  for name, values, others in ROA_ERRORS for value in values]
    lines = []
    for name, value, settings in cases:
        up, _ = _starts_up(scenario, settings, roa_starts(), client)
        lines.append(f"{controller},{name},{value},{up.sum() * roa_cell_deg2():.1f},{up.mean():.4f}")
        print(lines[-1], flush=True)
    return lines


def scenario_sensor_settings() -> list[str]:
    """``default_sensors``' [sensors] section as --set assignments (its seed included)."""
    data = tomllib.loads((SCENARIO_DIR / f"{SCENARIO_SENSORS}.toml").read_text())
    return [f"sensors.{k}={v!r}" for k, v in data["sensors"].items() if k != "sample_period"]


def roa_map_rows(client) -> list[str]:
    """The LQR's and PFL-LQR's ROA maps with ideal sensors and with ``default_sensors``' sensors."""
    lines = []
    for controller in ("lqr", "pfl_lqr"):
        scenario = controller_scenario(controller, stop_time=ROA_STOP)
        for sensors, settings in (("ideal", []), (SCENARIO_SENSORS, scenario_sensor_settings())):
            up, _ = _starts_up(scenario, settings, roa_starts(), client)
            lines += [f"{controller},{sensors},{b},{p},{int(u)}" for (b, p), u in zip(roa_starts(), up, strict=True)]
            print(f"{controller},{sensors}: {up.sum() * roa_cell_deg2():.1f} deg2", flush=True)
    return lines


#: Seeds of the realistic part, the T_f it tries [s], and its rate estimators: ``default_sensors``'
#: difference of angles (Eq. 3.36-3.37); θ̇b from a MEMS rate gyro (0.003 rad/s of white noise at
#: 1 kHz, about 0.008 °/s/√Hz) with θ̇p still by difference; the same gyro through the low-pass too.
REALISTIC_SEEDS = 32
REALISTIC_FILTER_TIMES = (0.002, 0.005, 0.01, 0.02, 0.05)
REALISTIC_RATES = {"difference": (), "gyro": ("sensors.rate_estimator=2", "sensors.gyro_noise=0.003"),
                   "gyro_filtered": ("sensors.rate_estimator=3", "sensors.gyro_noise=0.003")}
#: The IMU biases [deg] tried on ``default`` with ``default_sensors``' sensors as they are.
REALISTIC_BIASES_DEG = (-0.01, -0.005, 0.005, 0.01)


def _seed_lines(case: str, scenario: Scenario, name: str, values, client) -> list[str]:
    """``case`` (its first CSV fields) with ``name`` at each of ``values``, over ``REALISTIC_SEEDS`` seeds:
    a CSV line per value, ending in its fraction that stays up and its peak torques."""
    table = sweep(scenario, vary={name: np.array(values), "sensors.seed": np.arange(1, REALISTIC_SEEDS + 1.0)},
                  client=client, progress=False)
    up, lines = stays_up(table), []
    for value in values:
        rows = np.isclose(table[name.replace(".", "_")], value)
        worst = np.max(table["peak_tau"][rows & up]) if (rows & up).any() else math.nan
        fields = case.format(value=value)
        lines.append(f"{fields},{REALISTIC_SEEDS},{up[rows].mean():.3f},{np.median(table['peak_tau'][rows]):.2f},"
                     f"{worst:.2f}")
        print(lines[-1], flush=True)
    return lines


def realistic_rows(client) -> list[str]:
    """Each controller, and ``default`` itself (the drive, the push at 3 s), with ``default_sensors``'
    sensors, each of ``REALISTIC_RATES`` and ``REALISTIC_FILTER_TIMES``, over ``REALISTIC_SEEDS`` seeds;
    then ``default_sensors`` with each of ``REALISTIC_BIASES_DEG``: a CSV line each."""
    cases = [(c, push, controller_scenario(c, push)) for c, with_push in CONTROLLERS.items()
             for push in ((False, True) if with_push else (False,))]
    cases.append(("default", True, with_sensors("default", IDEAL)))
    settings = [a for a in scenario_sensor_settings() if not a.startswith(("sensors.seed=", "sensors.filter_time="))]
    lines = []
    for controller, push, scenario in cases:
        for rates, changes in REALISTIC_RATES.items():
            lines += _seed_lines(f"{controller},{int(push)},{rates},{{value}},0.0",
                                 scenario.with_set([*settings, *changes]), "sensors.filter_time",
                                 REALISTIC_FILTER_TIMES, client)
    scenario = load_scenario(SCENARIO_SENSORS)
    lines += _seed_lines(f"default,1,difference,{scenario.params['sensors']['filter_time']},{{value}}", scenario,
                         "sensors.imu_bias_deg", REALISTIC_BIASES_DEG, client)
    return lines


#: The swing-up's starts: at rest with the bicycle on either stop and the pendulum at −110°, −100°, …,
#: 110° (docs/swingup.md's 46 starts); and the sensor cases tried on them (one seed each).
SWING_UP_STARTS = [(b, float(p)) for b in (-30.0, 30.0) for p in np.arange(-110.0, 110.01, 10.0)]
#: Each case: (on ``default_sensors``' sensors rather than ideal ones, the changes).
SWING_UP_CASES = {
    "ideal": (False, ()),
    "IMU noise 0.2°": (False, ("sensors.imu_noise_deg=0.2",)),
    "IMU noise 1°": (False, ("sensors.imu_noise_deg=1.0",)),
    "IMU drift 0.05 °/√s": (False, ("sensors.imu_drift_deg=0.05",)),
    "potentiometer resolution 1°": (False, ("sensors.pot_resolution_deg=1.0",)),
    "delay 3 ms": (False, ("sensors.delay=3",)),
    "difference of noisy angles, T_f 5 ms": (False, (*DIFFERENCE, "sensors.filter_time=0.005")),
    f"{SCENARIO_SENSORS}' sensors": (True, ()),
    f"{SCENARIO_SENSORS}' sensors, gyro, T_f 5 ms": (True, ("sensors.rate_estimator=2", "sensors.gyro_noise=0.003",
                                                            "sensors.filter_time=0.005")),
    f"{SCENARIO_SENSORS}' sensors, filtered gyro": (True, ("sensors.rate_estimator=3", "sensors.gyro_noise=0.003")),
}


def swing_up_rows(client) -> list[str]:
    """The learned throw from each of ``SWING_UP_STARTS`` with each of ``SWING_UP_CASES`` (seed 1): a CSV
    line per case with how many starts swing up and stay up."""
    scenario = controller_scenario("swing_up")
    lines = []
    for case, (realistic, changes) in SWING_UP_CASES.items():
        settings = [*(scenario_sensor_settings() if realistic else ["sensors.seed=1"]), *changes]
        up, peak = _starts_up(scenario, settings, SWING_UP_STARTS, client)
        lines.append(f"{case},{len(SWING_UP_STARTS)},{int(up.sum())},{np.median(peak):.1f}")
        print(lines[-1], flush=True)
    return lines


def _read(path: Path) -> np.ndarray:
    return np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8")


#: The x axis of each error in the figures.
ERROR_LABELS = {
    "sensors.imu_noise_deg": "IMU noise σ [deg]",
    "sensors.pot_noise_deg": "potentiometer noise σ [deg]",
    "sensors.imu_drift_deg": "IMU drift [deg after 1 s]",
    "sensors.imu_bias_deg": "IMU bias [deg]",
    "sensors.pot_resolution_deg": "potentiometer resolution [deg]",
    "sensors.delay": "delay [samples of 1 ms]",
    "sensors.filter_time": "T_f [s] (difference of angles with 0.02° noise)",
}
#: Line styles of the study's cases: (controller, push) → (label, style, marker size).
CASE_STYLES = {("lqr", 0): ("LQR", "C0s-", 9), ("lqr", 1): ("LQR, push", "C1o-", 7),
               ("pfl_lqr", 0): ("PFL-LQR", "C2s--", 6), ("pfl_lqr", 1): ("PFL-LQR, push", "C3o--", 5),
               ("swing_up", 0): ("swing-up (learned throw)", "C4^:", 4)}


def _save(fig, path: Path, title: str | None = None) -> Path:
    """Title, lay out, write and close a figure; returns ``path``."""
    import matplotlib.pyplot as plt

    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def _error_axes(ax, name: str, values, ylabel: str, top: float) -> None:
    """An axis of one error: its label, log scale (``_x_scale``), the y range from 0 to ``top``, a grid."""
    ax.set_xlabel(ERROR_LABELS[name], fontsize=9)
    _x_scale(ax, values)
    ax.set_ylim(-0.05, top)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)


def _x_scale(ax, values) -> None:
    """Log scale; symmetric log where the values hold 0 or negatives."""
    values = np.asarray(values, dtype=float)
    if np.any(values <= 0.0):
        ax.set_xscale("symlog", linthresh=float(np.min(np.abs(values[values != 0.0]))))
        if np.any(values < 0.0):
            ax.set_xticks([-1.0, -0.1, 0.0, 0.1, 1.0], ["−1", "−0.1", "0", "0.1", "1"])
    else:
        ax.set_xscale("log")


def plot(out_dir: Path) -> list[Path]:
    """Draw the study's figures from its tables in ``out_dir``; returns the files written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    success = _read(out_dir / "sensors_success.csv")
    fig, axes = plt.subplots(2, 4, figsize=(15, 7))
    for ax, (name, values, _, _) in zip(axes.flat, ERRORS, strict=False):
        for (controller, push), (label, style, size) in CASE_STYLES.items():
            rows = success[(success["error"] == name) & (success["controller"] == controller)
                           & (success["push"] == push)]
            ax.plot(rows["value"], rows["stays_up"], style, markersize=size, label=label)
        _error_axes(ax, name, values, "fraction that stays up", 1.05)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    axes.flat[-1].axis("off")
    axes.flat[-1].legend(handles, labels, loc="center")
    written.append(_save(fig, out_dir / "sensors_success.png", "One sensor error at a time, 8 seeds per noise "
                         "level; start (0.5°, 1°), swing-up from the limits"))

    roa = _read(out_dir / "sensors_roa.csv")
    fig, axes = plt.subplots(1, len(ROA_ERRORS), figsize=(17, 3.8))
    for ax, (name, values, _) in zip(axes, ROA_ERRORS, strict=True):
        for controller, style in (("lqr", "C0s-"), ("pfl_lqr", "C2o--")):
            ideal = roa[(roa["controller"] == controller) & (roa["error"] == "ideal")]["area_deg2"][0]
            rows = roa[(roa["controller"] == controller) & (roa["error"] == name)]
            ax.plot(rows["value"], rows["area_deg2"] / ideal, style, label=f"{controller} ({ideal:.0f} deg²)")
        _error_axes(ax, name, values, "ROA area / ideal sensors", 1.3)
    axes[0].legend(fontsize=8)
    written.append(_save(fig, out_dir / "sensors_roa.png", "Region of attraction of starts at rest (3 s runs), "
                         "one error at a time"))

    maps = _read(out_dir / "sensors_roa_map.csv")
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, controller in zip(axes, ("lqr", "pfl_lqr"), strict=True):
        for sensors, marker, colour, size in (("ideal", "s", "0.7", 40), (SCENARIO_SENSORS, "o", "C3", 8)):
            rows = maps[(maps["controller"] == controller) & (maps["sensors"] == sensors) & (maps["stays_up"] == 1)]
            ax.scatter(rows["theta_p0_deg"], rows["theta_b0_deg"], marker=marker, c=colour, s=size,
                       label=f"{sensors} ({len(rows) * roa_cell_deg2():.0f} deg²)")
        ax.set_title(f"{controller}: starts at rest that stay up")
        ax.set_xlabel("θp0 [deg]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("θb0 [deg]")
    written.append(_save(fig, out_dir / "sensors_roa_map.png"))
    return written


def main(argv: list[str] | None = None) -> int:
    """Run the study's parts; exit code 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=Path, default=Path("results"))
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--part", choices=("success", "realistic", "swing_up", "roa", "all"), default="all")
    parser.add_argument("--plot", action="store_true", help="only draw the figures from the tables in --out-dir")
    args = parser.parse_args(argv)
    args.out_dir.mkdir(parents=True, exist_ok=True)
    if not args.plot:
        with Cluster(None, args.workers) as client:
            if args.part in ("success", "all"):
                lines = ["controller,push,error,value,seeds,stays_up,peak_tau,worst_late_theta_b_deg,"
                         "worst_late_theta_p_deg"]
                for controller, with_push in CONTROLLERS.items():
                    for push in (False, True) if with_push else (False,):
                        lines += success_rows(controller, push, client)
                (args.out_dir / "sensors_success.csv").write_text("\n".join(lines) + "\n")
            if args.part in ("realistic", "all"):
                lines = ["controller,push,rates,filter_time,imu_bias_deg,seeds,stays_up,median_peak_tau,"
                         "worst_peak_tau_up", *realistic_rows(client)]
                (args.out_dir / "sensors_realistic.csv").write_text("\n".join(lines) + "\n")
            if args.part in ("swing_up", "all"):
                lines = ["case,starts,stay_up,median_peak_tau", *swing_up_rows(client)]
                (args.out_dir / "sensors_swing_up.csv").write_text("\n".join(lines) + "\n")
            if args.part in ("roa", "all"):
                lines = ["controller,error,value,area_deg2,fraction"]
                for controller in ("lqr", "pfl_lqr"):
                    lines += roa_rows(controller, client)
                (args.out_dir / "sensors_roa.csv").write_text("\n".join(lines) + "\n")
                lines = ["controller,sensors,theta_b0_deg,theta_p0_deg,stays_up", *roa_map_rows(client)]
                (args.out_dir / "sensors_roa_map.csv").write_text("\n".join(lines) + "\n")
    for path in plot(args.out_dir):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
