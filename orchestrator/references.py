"""Reference traces: each scenario by the direct simulation with a 4× finer internal step.

The communication steps (the sampled controller, the drive's sample period, the coupling)
are part of the model and stay as the scenario gives them; only the plant's RK4 sub-step
is cut from 0.1 ms to 25 µs, so a reference differs from a co-simulation by integration
error and coupling, not by a different experiment. `make references` rewrites them.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from .direct import simulate_direct
from .recording import write_csv
from .scenario import load_scenario, scenario_names

REFERENCE_DIR = Path(__file__).resolve().parents[1] / "tests" / "reference"
REFERENCE_SUBSTEP = 2.5e-5


def reference_rows(name: str):
    scenario = load_scenario(name)
    setup = scenario.to_setup()
    setup.max_substep = REFERENCE_SUBSTEP
    return scenario, simulate_direct(setup)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(REFERENCE_DIR))
    parser.add_argument("names", nargs="*", help="scenarios (default: all)")
    args = parser.parse_args(argv)
    for name in args.names or scenario_names():
        scenario, rows = reference_rows(name)
        path = write_csv(Path(args.out) / f"{name}.csv", rows, with_motor="motor" in scenario.instances)
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
