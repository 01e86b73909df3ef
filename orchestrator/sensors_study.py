"""How much sensor error the LQR balance at 1 kHz tolerates (``python -m orchestrator.sensors_study``).

One error at a time, the others ideal: the default scenario's start (0.5°, 1°) with the ideal
actuator, the LQR of Eq. 4.16 sampled at 1 kHz, the sensors between plant and controller, 5 s,
without or with (``--push``) the default scenario's push of 5.1 N m for 100 ms, here at 2 s. A run
*stays up* when it ends off the stops with the pendulum inside the LQR's workspace (|θb| < 29°,
|θp| < 100°); a constant IMU bias b leaves the loop at rest at θb = 6.2·b, θp = −106·b, which
stays up. Each noise level runs over ``SEEDS`` seeds; the deterministic errors (bias,
quantisation, delay) once. The filter's T_f is studied with the rates by difference of angles with
0.02° of noise each. ``--strategy 5`` studies the PFL-LQR instead. Prints one line per level (the
worst final |θb| and |θp| too) and writes the table to ``--out``.
"""

from __future__ import annotations

import argparse
import tomllib
from pathlib import Path

import numpy as np

from .scenario import SCENARIO_DIR, Scenario, from_dict
from .sweeps import sweep

#: Seeds per noise level.
SEEDS = 8
IDEAL = {"pot_resolution": 0.0, "pot_noise": 0.0, "imu_noise": 0.0, "imu_bias": 0.0, "imu_drift": 0.0,
         "gyro_noise": 0.0, "rate_estimator": 0, "filter_time": 0.0, "delay": 0, "seed": 0}
#: The rates by difference (Eq. 3.36) of angles with 0.02° of noise each, for the filter's T_f (Eq. 3.37).
DIFFERENCE = ("sensors.rate_estimator=1", "sensors.imu_noise_deg=0.02", "sensors.pot_noise_deg=0.02")
#: (the --set name, its values, whether it is random, the other settings) for each error studied.
ERRORS = (
    ("sensors.imu_noise_deg", (0.005, 0.01, 0.02, 0.05, 0.1, 0.2), True, ()),
    ("sensors.pot_noise_deg", (0.005, 0.01, 0.02, 0.05, 0.1, 0.2), True, ()),
    ("sensors.imu_drift_deg", (0.001, 0.002, 0.005, 0.01, 0.02, 0.05), True, ()),
    ("sensors.imu_bias_deg", (-0.2, -0.1, -0.05, -0.02, 0.02, 0.05, 0.1, 0.2), False, ()),
    ("sensors.pot_resolution_deg", (0.01, 0.02, 0.05, 0.083, 0.1, 0.2), False, ()),
    ("sensors.delay", (1, 2, 3, 5, 10, 20), False, ()),
    ("sensors.filter_time", (0.0, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05), True, DIFFERENCE),
)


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
    data = tomllib.loads((SCENARIO_DIR / f"{name}.toml").read_text())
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


def stays_up(table: np.ndarray) -> np.ndarray:
    """Per run: ends off the stops, the pendulum inside the LQR workspace (|θb| < 29°, |θp| < 100°)."""
    return (np.abs(table["final_theta_b_deg"]) < 29.0) & (np.abs(table["final_theta_p_deg"]) < 100.0)


def main(argv: list[str] | None = None) -> int:
    """Run the study; exit code 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results") / "sensors_study.csv")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--push", action="store_true", help="with the default scenario's push, at 2 s")
    parser.add_argument("--strategy", type=int, default=1, help="the Supervisor's strategy (1 LQR, 5 PFL-LQR)")
    args = parser.parse_args(argv)
    scenario = study_scenario(push=args.push).with_set([f"controller.strategy={args.strategy}"])
    lines = ["error,value,seeds,stays_up,peak_tau,worst_final_theta_b_deg,worst_final_theta_p_deg"]
    for name, values, random, others in ERRORS:
        base = scenario.with_set(list(others)) if others else scenario
        vary = {name: np.array(values, dtype=float)}
        if random:
            vary["sensors.seed"] = np.arange(1, SEEDS + 1, dtype=float)
        table = sweep(base, vary=vary, workers=args.workers, progress=False)
        column = name.replace(".", "_")
        up = stays_up(table)
        for value in values:
            rows = np.isclose(table[column], value)
            worst_b = np.max(np.abs(table["final_theta_b_deg"][rows]))
            worst_p = np.max(np.abs(table["final_theta_p_deg"][rows]))
            lines.append(f"{name},{value},{int(rows.sum())},{up[rows].mean():.3f},{np.max(table['peak_tau'][rows]):.2f},"
                         f"{worst_b:.3f},{worst_p:.2f}")
            print(lines[-1], flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
