"""`make bench-sweep`: trajectories per second of the sweep paths, measured in one run.

The LQR region-of-attraction map of ``fig4_04_1khz`` (4 s, plant 0.1 ms, controller 1 kHz),
started from points of a 100 × 100 grid over ±1.5° × ±3°: the whole map through ``roa_map`` on
the local Dask cluster (a process per core) with the batch engine, start-up included, against
the target of 60 s; and samples of the same grid through the batch engine in this process, the
scalar direct path in this process and on the local cluster, and the FMUs with the master,
with the time each would take for the whole map.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ..config.scenario import load_scenario
from ..run import DEFAULT_FMU_DIR, simulate
from . import sweeps

GRID = 100
TARGET_S = 60.0


def _starts(n: int) -> list[tuple[float, float]]:
    """n starts spread over the 100 × 100 grid (every k-th point of it)."""
    grid = [(b, p) for b in np.linspace(-1.5, 1.5, GRID) for p in np.linspace(-3.0, 3.0, GRID)]
    return grid[:: max(1, len(grid) // n)][:n]


def _assign(start):
    return [f"plant.theta_b0_deg={float(start[0])!r}", f"plant.theta_p0_deg={float(start[1])!r}"]


def main(argv: list[str] | None = None) -> int:
    """Print the runs per second of the batch engine, the scalar path (in-process and on Dask) and the FMUs on
    one map; exit code 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid", type=int, default=GRID, help="points per axis of the whole map (default 100)")
    parser.add_argument("--batch", type=int, default=500, help="starts through the batch engine in-process")
    parser.add_argument("--direct", type=int, default=20, help="starts through the scalar path in-process")
    parser.add_argument("--dask", type=int, default=100, help="starts through the scalar path on the local cluster")
    parser.add_argument("--fmu", type=int, default=4, help="starts through the FMUs")
    args = parser.parse_args(argv)
    scenario = load_scenario("fig4_04_1khz")
    scenario.stop_time = 4.0
    rates, balanced = {}, {}

    t0 = time.perf_counter()
    table = sweeps.roa_map(scenario, np.linspace(-1.5, 1.5, args.grid), np.linspace(-3.0, 3.0, args.grid),
                           progress=False)
    whole_map = time.perf_counter() - t0
    rates["map"] = len(table) / whole_map
    balanced["map"] = int(table["balanced"].sum())

    from ..engines.batch import simulate_batch

    simulate_batch([scenario.to_setup()])  # load the compiled engine
    t0 = time.perf_counter()
    results, _ = simulate_batch([scenario.with_set(_assign(s)).to_setup() for s in _starts(args.batch)])
    rates["batch"] = args.batch / (time.perf_counter() - t0)
    balanced["batch"] = int(results["balanced"].sum())

    t0 = time.perf_counter()
    balanced["direct"] = sum(sweeps.run_point(scenario, _assign(s))["balanced"] for s in _starts(args.direct))
    rates["direct"] = args.direct / (time.perf_counter() - t0)

    t0 = time.perf_counter()
    points = [tuple(_assign(s)) for s in _starts(args.dask)]
    balanced["dask"] = sum(r["balanced"] for r in sweeps.run_points(scenario, points, progress=False,
                                                                     engine="scalar"))
    rates["dask"] = args.dask / (time.perf_counter() - t0)

    t0 = time.perf_counter()
    for start in _starts(args.fmu):
        simulate(scenario.with_set(_assign(start)), fmu_dir=DEFAULT_FMU_DIR)
    rates["fmu"] = args.fmu / (time.perf_counter() - t0)

    n_map = args.grid * args.grid
    labels = {"map": f"whole {args.grid} x {args.grid} map: batch engine on the local Dask cluster",
              "batch": f"batch engine, one process ({args.batch} starts)",
              "direct": f"scalar direct path, one process ({args.direct} starts)",
              "dask": f"scalar direct path on the local Dask cluster ({args.dask} starts)",
              "fmu": f"FMUs and the master, one process ({args.fmu} starts)"}
    print(f"{'path':68s} {'runs/s':>8s} {'whole map':>10s}  target {TARGET_S:.0f} s")
    for key, rate in rates.items():
        whole = whole_map if key == "map" else n_map / rate
        kind = "measured" if key == "map" else "projected"
        print(f"{labels[key]:68s} {rate:8.1f} {whole:8.0f} s  {'met' if whole <= TARGET_S else 'missed'} ({kind})")
    print(f"balanced: {balanced['map']} of {n_map} starts of the map")
    print("ratios to the scalar direct path: " + ", ".join(
        f"{key} {rates[key] / rates['direct']:.1f}" for key in ("map", "batch", "dask", "fmu")))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
