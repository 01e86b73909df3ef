"""`make bench-sweep`: trajectories per second of the sweep paths, measured in one run.

The LQR region-of-attraction map of ``fig4_04_1khz`` (4 s, plant 0.1 ms, controller 1 kHz),
started from points of a 100 × 100 grid over ±1.5° × ±3°: a sample of it through the scalar
direct path in this process, through the same path on the local Dask cluster (a process per
core), and through the FMUs and the master; the time the whole 10,000-start map would take on
each, against the target of 60 s.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from . import sweeps
from .run import DEFAULT_FMU_DIR, simulate
from .scenario import load_scenario

GRID = 100
TARGET_S = 60.0


def _starts(n: int) -> list[tuple[float, float]]:
    """n starts spread over the 100 × 100 grid (every k-th point of it)."""
    grid = [(b, p) for b in np.linspace(-1.5, 1.5, GRID) for p in np.linspace(-3.0, 3.0, GRID)]
    return grid[:: max(1, len(grid) // n)][:n]


def _assign(start):
    return [f"plant.theta_b0_deg={float(start[0])!r}", f"plant.theta_p0_deg={float(start[1])!r}"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--direct", type=int, default=20, help="starts through the scalar path in-process")
    parser.add_argument("--dask", type=int, default=100, help="starts through the local Dask cluster")
    parser.add_argument("--fmu", type=int, default=4, help="starts through the FMUs")
    args = parser.parse_args(argv)
    scenario = load_scenario("fig4_04_1khz")
    scenario.stop_time = 4.0
    rates = {}

    t0 = time.perf_counter()
    for start in _starts(args.direct):
        sweeps.run_point(scenario, _assign(start))
    rates["direct"] = args.direct / (time.perf_counter() - t0)

    t0 = time.perf_counter()
    b, p = zip(*_starts(args.dask), strict=True)
    points = [tuple(_assign(s)) for s in zip(b, p, strict=True)]
    sweeps.run_points(scenario, points, progress=False)
    rates["dask"] = args.dask / (time.perf_counter() - t0)

    t0 = time.perf_counter()
    for start in _starts(args.fmu):
        simulate(scenario.with_set(_assign(start)), fmu_dir=DEFAULT_FMU_DIR)
    rates["fmu"] = args.fmu / (time.perf_counter() - t0)

    labels = {"direct": "scalar direct path, one process", "dask": "direct path on the local Dask cluster, with its "
              "start-up", "fmu": "FMUs and the master, one process"}
    print(f"{'path':62s} {'runs/s':>7s} {'10,000 starts':>14s}  target {TARGET_S:.0f} s")
    for key, rate in rates.items():
        whole = GRID * GRID / rate
        print(f"{labels[key]:62s} {rate:7.2f} {whole:12.0f} s  {'met' if whole <= TARGET_S else 'missed'}")
    print(f"ratios: dask/direct {rates['dask'] / rates['direct']:.2f}, fmu/direct {rates['fmu'] / rates['direct']:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
