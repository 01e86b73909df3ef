"""One API for both paths: run a scenario directly (no FMI) or as a co-simulation of the FMUs."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from .direct import simulate_direct
from .master import co_simulate
from .scenario import Scenario
from .ssp import make_ssp

PROJECT_ROOT = Path(__file__).resolve().parents[1]
DEFAULT_FMU_DIR = PROJECT_ROOT / "build" / "fmus"


def simulate(scenario: Scenario, direct: bool = False, fmu_dir: Path = DEFAULT_FMU_DIR, progress=None,
             stop=None) -> np.ndarray:
    """Rows of RECORD_DTYPE for the scenario: in-process (direct) or through the FMUs and the master.

    ``stop``: called at each output instant; when it returns true the run ends with
    orchestrator.interrupt.Interrupted (the FMUs freed).
    """
    if direct:
        return simulate_direct(scenario.to_setup(), progress, stop)
    with tempfile.TemporaryDirectory(prefix="acrobike-") as tmp:
        ssp = make_ssp(scenario, fmu_dir, Path(tmp) / f"{scenario.name}.ssp")
        return co_simulate(ssp, scenario.stop_time, scenario.rates.output, scenario.disturbance, progress, stop)
