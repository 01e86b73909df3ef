"""``acrobike optimize``: a scenario's swing-up solved as an optimal-control problem, checked and written.

Writes ``DIR/optimize.json`` (the solve's numbers, the drive, the momentum bound and the
re-simulations' deviations), ``DIR/trajectory.csv`` (time, theta_b_deg, theta_p_deg, omega_b,
omega_p, tau, i_a, v_a at the plan's nodes) and ``DIR/trajectory.png``.
"""

from __future__ import annotations

import csv
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from controller.optimal import LIMIT_MODELS, momentum_bound, solve

from ..config.scenario import Scenario
from .optimal_check import deviation, problem_for, resimulate
from .sweeps import evaluate

CSV_COLUMNS = ("time", "theta_b_deg", "theta_p_deg", "omega_b", "omega_p", "tau", "i_a", "v_a")


def optimize(scenario: Scenario, guesses: int = 3, check: bool = True, **options) -> tuple[dict, object, dict]:
    """Solve a scenario's swing-up and re-simulate the plan.

    Parameters
    ----------
    scenario : Scenario
    guesses : int
        Initial guesses.
    check : bool
        Re-simulate the plan (open loop; closed loop too for a swing-up to upright) on both limit models.
    **options
        ``optimal_check.problem_for``'s options.

    Returns
    -------
    tuple
        (the optimize.json dict, the SwingupSolution, the re-simulated runs by name).
    """
    problem, checked = problem_for(scenario, **options)
    solution = solve(problem, guesses=guesses)
    out = {"scenario": scenario.name, **solution.summary(), "rotor_in_plant": problem.plant.J_rotor > 0.0}
    if problem.drive is not None:
        bound = momentum_bound(problem.plant, problem.drive)
        out["bound"] = {**bound.__dict__, "possible": bound.possible}
    runs = {}
    if check:
        checks = {}
        for lm in LIMIT_MODELS:
            loops = (False, True) if solution.feasible and problem.goal == "upright" else (False,)
            for closed in loops:
                name = f"{'closed' if closed else 'open'}_loop_{lm}"
                rows = resimulate(checked, solution, lm, closed)
                runs[name] = rows
                result = deviation(rows, solution.trajectory(), problem.plant)
                if closed:
                    ev = evaluate(rows)
                    result.update(balanced=bool(ev["balanced"]), time_to_balance=ev["time_to_balance"],
                                  peak_tau=ev["peak_tau"], peak_i_a=ev.get("peak_i_a", math.nan))
                checks[name] = result
        out["checks"] = checks
    return out, solution, runs


def _atomic(path: Path, write) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".partial")
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def write(out_dir: Path, summary: dict, solution, runs: dict) -> list[Path]:
    """Write optimize.json, trajectory.csv and trajectory.png into ``out_dir``; returns their paths.

    Parameters
    ----------
    out_dir : Path
    summary : dict
        ``optimize``'s dict.
    solution : SwingupSolution
    runs : dict
        ``optimize``'s re-simulated runs, drawn beside the plan.

    Returns
    -------
    list of Path
    """
    paths = [out_dir / "optimize.json", out_dir / "trajectory.csv", out_dir / "trajectory.png"]

    def json_file(tmp: Path) -> None:
        tmp.write_text(json.dumps(summary, indent=1, default=float) + "\n")

    def csv_file(tmp: Path) -> None:
        with tmp.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(CSV_COLUMNS)
            x = solution.x
            for k in range(len(solution.t)):
                w.writerow([f"{solution.t[k]:.9g}", f"{math.degrees(x[k, 0]):.9g}", f"{math.degrees(x[k, 1]):.9g}",
                            f"{x[k, 2]:.9g}", f"{x[k, 3]:.9g}", f"{solution.tau[k]:.9g}", f"{solution.i_a[k]:.9g}",
                            f"{solution.v_a[k]:.9g}"])

    _atomic(paths[0], json_file)
    _atomic(paths[1], csv_file)
    _atomic(paths[2], lambda tmp: plot(solution, runs, tmp, summary))
    return paths


def plot(solution, runs: dict, path: Path, summary: dict) -> None:
    """Angles, rates and the drive's current, voltage and torque of the plan, with the re-simulations."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(7.5, 8.0), sharex=True)
    t = solution.t
    ax = axes[0]
    ax.plot(t, np.degrees(solution.x[:, 0]), "C0-", lw=2, label="θb, plan")
    ax.plot(t, np.degrees(solution.x[:, 1]), "C1-", lw=2, label="θp, plan")
    styles = {"open_loop_contact": ":", "closed_loop_contact": "--", "closed_loop_thesis": "-."}
    for name, style in styles.items():
        if name in runs:
            rows = runs[name]
            ax.plot(rows["time"], rows["theta_b_deg"], "C0" + style, lw=1, label=f"θb, {name.replace('_', ' ')}")
            ax.plot(rows["time"], rows["theta_p_deg"], "C1" + style, lw=1)
    ax.set_ylabel("angle [deg]")
    ax.set_ylim(-115, 115)
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    ax = axes[1]
    ax.plot(t, solution.x[:, 2], "C0-", label="ωb")
    ax.plot(t, solution.x[:, 3], "C1-", label="ωp")
    ax.set_ylabel("rate [rad/s]")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    ax = axes[2]
    ax.step(t, solution.tau, "k-", where="post", label="τ [N m]")
    if np.isfinite(solution.i_a).all():
        ax.step(t, solution.i_a, "C2-", where="post", label="i_a [A]")
        ax.plot(t, solution.v_a, "C3-", label="v_a [V]")
    ax.set_xlabel("time [s]")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    drive = (f"{summary['R']:g}:1, {summary['V_batt']:g} V, {summary['I_max']:g} A" if "R" in summary
             else f"|τ| ≤ {summary['tau_max']:g} N m")
    fig.suptitle(f"{summary['scenario']}: {summary['goal']}, {'+'.join(summary['phases'])}, {drive}; "
                 f"{summary['solver_status']}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100, format="png")
    plt.close(fig)
