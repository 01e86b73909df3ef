"""Reference traces: each scenario by the direct simulation with a 4× finer internal step.

The communication steps (the sampled controller, the drive's sample period, the coupling)
are part of the model and stay as the scenario gives them; only the plant's RK4 sub-step
is cut from 0.1 ms to 25 µs (a plant stepped at 25 µs or less is unchanged), so a
reference differs from a co-simulation by integration error and coupling, not by a
different experiment. A reference holds what the comparison reads: the time grid and the
two angles, compressed (``.npz``). `make references` rewrites them.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from .direct import simulate_direct
from .scenario import load_scenario, scenario_names

REFERENCE_DIR = Path(__file__).resolve().parents[1] / "tests" / "reference"
REFERENCE_SUBSTEP = 2.5e-5
COLUMNS = ("time", "theta_b_deg", "theta_p_deg")


def reference_rows(name: str):
    scenario = load_scenario(name)
    setup = scenario.to_setup()
    setup.max_substep = min(setup.max_substep, REFERENCE_SUBSTEP)
    return scenario, simulate_direct(setup)


def reference_path(name: str, folder: Path = REFERENCE_DIR) -> Path:
    return Path(folder) / f"{name}.npz"


def write_reference(path: Path, rows: np.ndarray) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **{c: rows[c] for c in COLUMNS})
    return path


def read_reference(name: str, folder: Path = REFERENCE_DIR) -> np.ndarray:
    """The reference of a scenario as a structured array with COLUMNS; ValueError if there is none."""
    path = reference_path(name, folder)
    if not path.is_file():
        raise ValueError(f"no reference trace for {name!r} ({path}); `make references` writes it")
    with np.load(path) as data:
        out = np.zeros(len(data["time"]), dtype=[(c, "f8") for c in COLUMNS])
        for c in COLUMNS:
            out[c] = data[c]
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(REFERENCE_DIR))
    parser.add_argument("names", nargs="*", help="scenarios (default: all)")
    args = parser.parse_args(argv)
    for name in args.names or scenario_names():
        _, rows = reference_rows(name)
        print(write_reference(reference_path(name, Path(args.out)), rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
