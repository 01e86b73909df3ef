"""What any controller can do with a drive: the swing-up problems of controller.optimal over drives and starts.

``python -m orchestrator.studies.optimal_study`` runs, on the local Dask cluster:

* the reach problem (how close to upright the bicycle gets) from the 46 rest starts of
  docs/swingup.md with 1 to 4 rocking cycles, for the thesis's drive (24 V, 14.7 A, 72:1);
* the frontier: for each gear ratio, the smallest V_batt at which the single-throw swing-up to
  upright exists, at several current limits, and the smallest V_batt·I_max over them;

and writes ``results/optimal_study.json`` and ``docs/figures/optimal_frontier.png``, the
numbers and the figure of docs/optimal_swingup.md.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from controller.optimal import DriveLimits, SwingupProblem, momentum_bound, rocking_phases, solve
from motor.params import MotorParams
from plant.params import PlantParams

from ..paths import PROJECT_ROOT

#: The thesis's drive: Table 2.2's motor at 24 V, I_max = 3·I_an, 72:1 (Sec. 2.4-2.5).
THESIS_DRIVE = {"R": 72.0, "V_batt": 24.0, "I_max": 14.7}
GEAR_RATIOS = (12.0, 18.0, 24.0, 36.0, 48.0, 72.0)
CURRENTS = (16.0, 24.0, 33.0)
#: learned_throw's smallest drives of docs/swingup.md (R: V_batt·I_max at the smallest balancing point). [W]
LEARNED_THROW_POWER = {24.0: 48.0 * 33.0, 30.0: 60.0 * 27.0, 36.0: 72.0 * 23.85, 48.0: 96.0 * 23.85,
                       72.0: 120.0 * 23.85}


def drive_plant(R: float, V_batt: float, I_max: float, current_limit: bool = True,
                plant: PlantParams | None = None) -> tuple[PlantParams, DriveLimits]:
    """The plant with Table 2.2's rotor reflected at gear R, and the drive's limits.

    Parameters
    ----------
    R : float
        Gear ratio [1].
    V_batt, I_max : float
        DC-link voltage [V] and current limit [A].
    current_limit : bool
        False: only the voltage bounds the current (``DriveLimits``).
    plant : PlantParams, optional
        The plant without its rotor (Table 2.1 by default).

    Returns
    -------
    tuple
        (PlantParams, DriveLimits).
    """
    motor = MotorParams(R=R, V_batt=V_batt, I_max=I_max)
    base = plant if plant is not None else PlantParams()
    return base.with_(J_rotor=motor.J_rotor, gear_ratio=R), DriveLimits.from_motor(motor, current_limit)


def reach(theta_b0_deg: float, theta_p0_deg: float, cycles: int, R: float, V_batt: float, I_max: float,
          current_limit: bool = True, limit_model: str = "contact", guesses: int = 3) -> dict:
    """How close to upright a drive brings the bicycle from a rest start, in ``cycles`` rocking cycles.

    Parameters
    ----------
    theta_b0_deg, theta_p0_deg : float
        The start at rest [deg].
    cycles : int
        Rest–flight pairs.
    R, V_batt, I_max : float
        The drive [1, V, A].
    current_limit : bool
        As in ``drive_plant``.
    limit_model : str
        ``contact`` or ``thesis``.
    guesses : int
        Initial guesses.

    Returns
    -------
    dict
        The solution's summary (``SwingupSolution.summary``) with the start and the cycles.
    """
    plant, drive = drive_plant(R, V_batt, I_max, current_limit)
    problem = SwingupProblem(plant, drive, math.radians(theta_b0_deg), math.radians(theta_p0_deg),
                             phases=rocking_phases(cycles), goal="reach", limit_model=limit_model)
    out = solve(problem, guesses=guesses).summary()
    out.update(cycles=cycles)
    return out


def swings_up(R: float, V_batt: float, I_max: float, guesses: int = 3) -> dict:
    """The single-throw swing-up from (30°, 110°) to upright in minimum time, for one drive."""
    plant, drive = drive_plant(R, V_batt, I_max)
    problem = SwingupProblem(plant, drive, plant.theta_b_lim, plant.theta_p_lim)
    return solve(problem, guesses=guesses).summary()


def smallest_voltage(R: float, I_max: float, low: float = 6.0, high: float = 240.0, tol: float = 1.0) -> dict:
    """Bisection on V_batt for the single-throw swing-up at gear R and current limit I_max.

    Parameters
    ----------
    R, I_max : float
        Gear ratio [1] and current limit [A].
    low, high : float
        The bracket [V]; ``high`` must swing up.
    tol : float
        The bracket's final width [V].

    Returns
    -------
    dict
        R, I_max, V_batt (the smallest feasible voltage found, NaN if ``high`` is infeasible),
        V_infeasible (the largest infeasible one), power [W] and the solution at V_batt.
    """
    best = swings_up(R, high, I_max)
    if not best["feasible"]:
        return {"R": R, "I_max": I_max, "V_batt": float("nan"), "V_infeasible": high, "power": float("nan"),
                "solution": best}
    while high - low > tol:
        mid = 0.5 * (low + high)
        out = swings_up(R, mid, I_max)
        if out["feasible"]:
            high, best = mid, out
        else:
            low = mid
    return {"R": R, "I_max": I_max, "V_batt": high, "V_infeasible": low, "power": high * I_max, "solution": best}


def rest_starts() -> list[tuple[float, float]]:
    """The 46 rest starts of docs/swingup.md: the bicycle on either stop, θp = −110°, −100°, …, 110°. [deg]"""
    return [(tb, tp) for tb in (-30.0, 30.0) for tp in np.linspace(-110.0, 110.0, 23)]


def _strip(d: dict) -> dict:
    return {k: v for k, v in d.items() if k != "guesses"}


def run(out: Path, figure: Path, workers: int | None = None, cycles=(1, 2, 3, 4)) -> dict:
    """The study: the thesis drive's reach from the 46 starts, the frontier; written to ``out`` and ``figure``.

    Parameters
    ----------
    out : Path
        The JSON file of the numbers.
    figure : Path
        The frontier plot.
    workers : int, optional
        Dask workers (default: one per core).
    cycles : sequence of int
        The rocking cycles of the reach problems.

    Returns
    -------
    dict
        What is written to ``out``.
    """
    from distributed import as_completed
    from tqdm import tqdm

    from .sweeps import Cluster

    plant, drive = drive_plant(**THESIS_DRIVE)
    bound = momentum_bound(plant, drive)
    with Cluster(workers=workers) as client:
        reach_jobs = [client.submit(reach, tb, tp, c, **THESIS_DRIVE, pure=False)
                      for tb, tp in rest_starts() for c in cycles]
        relaxed_jobs = [client.submit(reach, 30.0, 110.0, c, **THESIS_DRIVE, current_limit=False, limit_model=lm,
                                      pure=False) for c in cycles for lm in ("contact", "thesis")]
        frontier_jobs = [client.submit(smallest_voltage, R, I, pure=False) for R in GEAR_RATIOS for I in CURRENTS]
        jobs = reach_jobs + relaxed_jobs + frontier_jobs
        for _ in tqdm(as_completed(jobs), total=len(jobs), desc="optimal study"):
            pass
        reaches = [_strip(j.result()) for j in reach_jobs]
        relaxed = [_strip(j.result()) for j in relaxed_jobs]
        frontier = [j.result() for j in frontier_jobs]
    for f in frontier:
        f["solution"] = _strip(f["solution"])
    result = {
        "thesis_drive": THESIS_DRIVE,
        "bound": {**bound.__dict__, "possible": bound.possible},
        "reach": reaches,
        "reach_without_current_limit": relaxed,
        "frontier": frontier,
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1, default=float) + "\n")
    plot_frontier(frontier, figure)
    return result


def plot_frontier(frontier: list[dict], path: Path) -> None:
    """The smallest V_batt·I_max per gear ratio, beside learned_throw's (docs/swingup.md)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for I in CURRENTS:
        pts = sorted((f["R"], f["power"]) for f in frontier if f["I_max"] == I and math.isfinite(f["power"]))
        if pts:
            ax.plot(*zip(*pts, strict=True), "o:", label=f"optimal, I_max = {I:g} A", alpha=0.7)
    best = {}
    for f in frontier:
        if math.isfinite(f["power"]):
            best[f["R"]] = min(best.get(f["R"], math.inf), f["power"])
    ax.plot(sorted(best), [best[r] for r in sorted(best)], "k-", lw=2, label="optimal: smallest V·I")
    lt = sorted(LEARNED_THROW_POWER.items())
    ax.plot(*zip(*lt, strict=True), "rs--", label="learned_throw (docs/swingup.md)")
    ax.axhline(24.0 * 14.7, color="g", ls="-.", label="thesis drive, 24 V · 14.7 A")
    ax.set_xlabel("gear ratio R")
    ax.set_ylabel("V_batt · I_max [W]")
    ax.set_title("Smallest drive that swings up from (30°, 110°)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    """``python -m orchestrator.studies.optimal_study``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/optimal_study.json"))
    parser.add_argument("--figure", type=Path, default=Path("docs/figures/optimal_frontier.png"))
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--ship", nargs=4, type=float, metavar=("R", "V_BATT", "I_MAX", "MARGIN"),
                        help="write controller/optimal_trajectory.py for this drive instead of the study")
    parser.add_argument("--exact-replan", type=int, metavar="N",
                        help="plan and track N ±10 %% plants on their own exact models (results/optimal_replan.json)")
    args = parser.parse_args(argv)
    if args.exact_replan:
        runs = exact_replan(args.exact_replan, workers=args.workers)
        path = args.out.with_name("optimal_replan.json")
        path.write_text(json.dumps(runs, indent=1) + "\n")
        print(f"{sum(r['balanced'] for r in runs)} of {len(runs)} balanced, {sum(r['planned'] for r in runs)} planned; "
              f"{path}")
        return 0
    if args.ship:
        summary = ship(*args.ship)
        print({k: v for k, v in summary.items() if k != "guesses"})
        return 0
    run(args.out, args.figure, args.workers)
    return 0



TRAJECTORY_MODULE = PROJECT_ROOT / "controller" / "optimal_trajectory.py"


def _numbers(values, per_line: int = 5, indent: str = "    ") -> str:
    items = [repr(float(v)) if not isinstance(v, bool) else repr(v) for v in values]
    lines = [indent + ", ".join(items[i:i + per_line]) + "," for i in range(0, len(items), per_line)]
    return "\n".join(lines)


def ship(R: float, V_batt: float, I_max: float, margin: float, path: Path = TRAJECTORY_MODULE,
         nodes: int = 60, theta_p_margin_deg: float = 10.0, smoothing: float = 1e-5) -> dict:
    """Solve the single-throw swing-up for a drive planned at ``margin`` of its limits and write the module
    strategy ``optimal_tracking`` flies (controller/optimal_trajectory.py).

    Parameters
    ----------
    R, V_batt, I_max : float
        The drive [1, V, A].
    margin : float
        The plan's share of V_batt and I_max, so that the feedback has the rest [1].
    path : Path
        The module to write.
    nodes : int
        Intervals per phase.
    theta_p_margin_deg : float
        How far the plan keeps the pendulum from its stop after the start [deg].
    smoothing : float
        The weight of Σ(Δi_a)² [1/A²].

    Returns
    -------
    dict
        The plan's summary.
    """
    plant, drive = drive_plant(R, V_batt * margin, I_max * margin)
    problem = SwingupProblem(plant, drive, plant.theta_b_lim, plant.theta_p_lim, nodes=nodes,
                             theta_p_margin=math.radians(theta_p_margin_deg), smoothing=smoothing)
    sol = solve(problem, guesses=6)   # three miss the shipped optimum on some machines (docs/optimal_swingup.md)
    if not sol.feasible:
        raise ValueError(f"no swing-up at {margin:g} of {V_batt:g} V, {I_max:g} A, {R:g}:1: {sol.status}")
    path.write_text(_trajectory_module(sol, R, V_batt, I_max, margin))
    return sol.summary()


def _trajectory_module(sol, R: float, V_batt: float, I_max: float, margin: float) -> str:
    """The text of controller/optimal_trajectory.py for the solved plan ``sol`` of the drive (R, V_batt, I_max)
    planned at ``margin`` of its limits."""
    plan = sol.trajectory()
    return f'''"""The swing-up that strategy optimal_tracking flies (controller.tracking): generated, do not edit.

Written by ``python -m orchestrator.studies.optimal_study --ship {R:g} {V_batt:g} {I_max:g} {margin:g}``: the
minimum-time single throw of controller.optimal from (30°, 110°) at rest to upright at rest for
Table 2.1's plant with Table 2.2's rotor reflected at {R:g}:1, contact limits, planned at {margin:g} of
the drive's V_batt = {V_batt:g} V and I_max = {I_max:g} A. Each row is one interval of the plan:
its start time T [s], start state X (θb, θp, θ̇b, θ̇p) [rad, rad/s], the armature current U held
over it [A] and whether the frame rests on its stop (REST). Duration {sol.duration:.4f} s, peak
current {sol.summary()["peak_i_a"]:.2f} A, peak voltage {sol.summary()["peak_v_a"]:.2f} V.
"""

#: The drive it was planned for: gear ratio [1], V_batt [V], I_max [A], and the share of both planned.
DRIVE = {{"R": {R!r}, "V_batt": {float(V_batt)!r}, "I_max": {float(I_max)!r}, "margin": {float(margin)!r}}}
#: R·φm, the pendulum torque per ampere [N m/A], and k·R², the drive's speed loss at the pendulum [N m s/rad].
TORQUE_CONSTANT = {plan.torque_constant!r}
FRICTION = {plan.friction!r}
#: The end of the plan, upright at rest [s].
T_END = {plan.t_end!r}
T = (
{_numbers(plan.t)}
)
X = (
{chr(10).join("    (" + ", ".join(repr(v) for v in row) + ")," for row in plan.x)}
)
U = (
{_numbers(plan.i_a)}
)
REST = (
{_numbers(plan.rest, per_line=12)}
)
'''



def _replan_on(assignments: tuple[str, ...]) -> dict:
    from ..config.scenario import load_scenario
    from .optimal_check import problem_for, resimulate
    from .sweeps import evaluate

    scenario = load_scenario("swingup_optimal").with_set(list(assignments))
    problem, checked = problem_for(scenario, drive_margin=TRACKED_MARGIN, nodes=60,
                                   theta_p_margin=math.radians(10.0), smoothing=1e-5)
    plan = solve(problem, guesses=3)
    out = {"assignments": list(assignments), "planned": plan.feasible, "balanced": False}
    if plan.feasible:
        rows = resimulate(checked, plan, "contact", closed_loop=True, stop_time=10.0)
        out["balanced"] = bool(evaluate(rows)["balanced"])
    return out


#: The share of the drive's limits the tracked plans use.
TRACKED_MARGIN = 0.9


def exact_replan(draws: int, seed: int = 1, spread: float = 10.0, workers: int | None = None) -> list[dict]:
    """The best a re-plan can do: each ±``spread`` % plant planned and tracked on its own exact model.

    The plants are `acrobike sweep swingup_optimal --monte-carlo N --seed SEED` with m_b, m_p, r_b, r_p
    and l spread (docs/optimal_swingup.md): the same draws, in the same order.

    Parameters
    ----------
    draws : int
        Plants drawn.
    seed : int
        The draws' seed.
    spread : float
        The spread of each of the five parameters [%].
    workers : int, optional
        Dask workers.

    Returns
    -------
    list of dict
        Per plant: its assignments, whether a plan was found, whether the tracked flight balanced.
    """
    from ..config.scenario import load_scenario
    from .sweeps import Cluster, monte_carlo_draws, scenario_value

    scenario = load_scenario("swingup_optimal")
    names = [f"plant.{k}" for k in ("m_b", "m_p", "r_b", "r_p", "l")]
    centres = {n: scenario_value(scenario, n) for n in names}
    values = monte_carlo_draws(centres, dict.fromkeys(names, spread), draws, np.random.default_rng(seed))
    plants = [tuple(f"{n}={float(v)!r}" for n, v in zip(names, row, strict=True)) for row in values]
    with Cluster(workers=workers) as client:
        return client.gather(client.map(_replan_on, plants, pure=False))


def tables(result: dict) -> str:
    """The Markdown tables of docs/optimal_swingup.md from the study's numbers (``run``'s dict)."""
    lines = ["| start (θb, θp) | " + " | ".join(f"{c} cycle{'s' if c > 1 else ''}" for c in (1, 2, 3, 4)) + " |",
             "|---|---|---|---|---|"]
    by_start: dict = {}
    for r in result["reach"]:
        by_start.setdefault((r["theta_b0_deg"], r["theta_p0_deg"]), {})[r["cycles"]] = r
    for (tb, tp), cycles in sorted(by_start.items()):
        cells = []
        for c in (1, 2, 3, 4):
            r = cycles.get(c)
            cells.append("—" if r is None else
                         f"{abs(r['final_theta_b_deg']):.2f}°" + ("" if r["feasible"] else f" ({r['solver_status']})"))
        lines.append(f"| ({tb:+.0f}°, {tp:+.0f}°) | " + " | ".join(cells) + " |")
    lines += ["", "| R | I_max | smallest V_batt | V_batt·I_max | duration | peak ωp |", "|---|---|---|---|---|---|"]
    for f in sorted(result["frontier"], key=lambda f: (f["R"], f["I_max"])):
        s = f["solution"]
        if math.isfinite(f["V_batt"]):
            lines.append(f"| {f['R']:g}:1 | {f['I_max']:g} A | {f['V_infeasible']:.1f}–{f['V_batt']:.1f} V | "
                         f"{f['power']:.0f} W | {s['duration']:.2f} s | {s['peak_omega_p']:.1f} rad/s |")
        else:
            lines.append(f"| {f['R']:g}:1 | {f['I_max']:g} A | none up to {f['V_infeasible']:.0f} V | — | — | — |")
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
