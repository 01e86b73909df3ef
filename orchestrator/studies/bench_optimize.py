"""Benchmark: single-throw swing-up solves of controller.optimal, timed in one run.

The target is a solve under 60 s on a 2-core machine. Each problem is solved from one initial
guess and from three (what ``acrobike optimize`` does by default); the times and their ratio to
the target are printed.
"""

from __future__ import annotations

import math
import time

from controller.optimal import SwingupProblem, solve

from .optimal_study import drive_plant

TARGET = 60.0  # [s]
PROBLEMS = {
    "thesis drive, reach (72:1, 24 V, 14.7 A)": ((72.0, 24.0, 14.7), {"goal": "reach"}),
    "upright, 24:1, 48 V, 33 A": ((24.0, 48.0, 33.0), {}),
    "upright, 24:1, 30 V, 33 A (infeasible)": ((24.0, 30.0, 33.0), {}),
    "shipped plan (24:1, 36 V, 29.7 A, 60 nodes)": ((24.0, 36.0, 29.7),
                                                    {"nodes": 60, "theta_p_margin": math.radians(10.0),
                                                     "smoothing": 1e-5}),
}


def main() -> int:
    """Print each solve's wall time and its ratio to the 60 s target; exit code 0."""
    print(f"{'problem':48s} {'guesses':>7s} {'status':>28s} {'time [s]':>9s} {'/ target':>9s}")
    for name, (drive, options) in PROBLEMS.items():
        plant, limits = drive_plant(*drive)
        problem = SwingupProblem(plant, limits, plant.theta_b_lim, plant.theta_p_lim, **options)
        for guesses in (1, 3):
            start = time.perf_counter()
            sol = solve(problem, guesses=guesses)
            elapsed = time.perf_counter() - start
            print(f"{name:48s} {guesses:7d} {sol.status:>28s} {elapsed:9.2f} {elapsed / TARGET:9.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
