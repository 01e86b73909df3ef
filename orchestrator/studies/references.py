"""Reference traces: each scenario by the direct simulation with a 4× finer internal step.

The communication steps (the sampled controller, the drive's sample period, the coupling)
are part of the model and stay as the scenario gives them; only the plant's RK4 sub-step
is cut from 0.1 ms to 25 µs (a plant stepped at 25 µs or less is unchanged), so a
reference differs from a co-simulation by integration error and coupling, not by a
different experiment. A reference holds what the comparison reads: the time grid and the
two angles (float32), compressed (``.npz``), under 2 MB for all scenarios. `make references`
rewrites them, the scenarios' resolved parameters (orchestrator/scenarios/resolved.json) and the
reference of their keys in docs/scenarios.md.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from plant.tolerances import TIME_TOL

from ..config.scenario import load_scenario, scenario_names, write_lock
from ..config.scenario_reference import write_doc
from ..engines.direct import simulate_direct
from ..paths import PROJECT_ROOT

REFERENCE_DIR = PROJECT_ROOT / "tests" / "reference"
REFERENCE_SUBSTEP = 2.5e-5
COLUMNS = ("time", "theta_b_deg", "theta_p_deg")
#: the angles are kept as float32: 1e-5° near 180°, far inside the 0.05° bands they are compared in
ANGLES = ("theta_b_deg", "theta_p_deg")


def reference_rows(name: str):
    """(scenario, rows) of the direct simulation that makes the reference of scenario ``name``."""
    scenario = load_scenario(name)
    setup = scenario.to_setup()
    setup.max_substep = min(setup.max_substep, REFERENCE_SUBSTEP)
    return scenario, simulate_direct(setup)


def reference_path(name: str, folder: Path = REFERENCE_DIR) -> Path:
    """Where the reference of scenario ``name`` is kept.

    Parameters
    ----------
    name : str
        A scenario's name.
    folder : Path
        The references' folder.

    Returns
    -------
    Path
    """
    return Path(folder) / f"{name}.npz"


def write_reference(path: Path, rows: np.ndarray, output_interval: float) -> Path:
    """Keep the angles of ``rows`` (float32) and the output interval of their time grid 0, Δ, 2Δ, … [s].

    Parameters
    ----------
    path : Path
        The .npz to write.
    rows : ndarray
        RECORD_DTYPE rows on the grid of ``output_interval`` (ValueError otherwise).
    output_interval : float
        The time between rows [s].

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    if not np.allclose(rows["time"], np.arange(len(rows)) * output_interval, rtol=0, atol=TIME_TOL):
        raise ValueError(f"{path.name}: the rows are not on the grid of the output interval {output_interval!r} s")
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, output_interval=np.float64(output_interval),
                        **{c: rows[c].astype(np.float32) for c in ANGLES})
    return path


def read_reference(name: str, folder: Path = REFERENCE_DIR) -> np.ndarray:
    """The reference of a scenario as a structured array with COLUMNS; ValueError if there is none.

    Parameters
    ----------
    name : str
        A scenario's name.
    folder : Path
        Where the references are (default tests/reference).

    Returns
    -------
    ndarray
        Columns time [s], theta_b_deg and theta_p_deg [deg].
    """
    path = reference_path(name, folder)
    if not path.is_file():
        raise ValueError(f"no reference trace for {name!r} ({path}); `make references` writes it")
    with np.load(path) as data:
        n = len(data[ANGLES[0]])
        out = np.zeros(n, dtype=[(c, "f8") for c in COLUMNS])
        out["time"] = np.arange(n) * float(data["output_interval"])
        for c in ANGLES:
            out[c] = data[c]
    return out


def main(argv: list[str] | None = None) -> int:
    """``make references``: rewrite the scenarios' resolved parameters and the reference traces (all scenarios
    or the named ones); exit code 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(REFERENCE_DIR))
    parser.add_argument("names", nargs="*", help="scenarios (default: all)")
    parser.add_argument("--no-traces", action="store_true",
                        help="only the resolved parameters and docs/scenarios.md's reference, no traces")
    args = parser.parse_args(argv)
    print(write_lock())
    print(write_doc())
    if args.no_traces:
        return 0
    for name in args.names or scenario_names():
        scenario, rows = reference_rows(name)
        print(write_reference(reference_path(name, Path(args.out)), rows, scenario.rates.output))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
