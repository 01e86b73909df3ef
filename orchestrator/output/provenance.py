"""What produced a result: the sidecar NAME.json written beside each trace."""

from __future__ import annotations

import dataclasses
import json
import subprocess
from datetime import UTC, datetime
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from ..config.design import lqr_designs
from ..config.parameters import INSTANCE_FMUS
from ..config.scenario import Scenario, file_hashes
from ..paths import PROJECT_ROOT
from .recording import write_atomically

PACKAGES = ("acrobike", "numpy", "scipy", "matplotlib", "fmpy", "pythonfmu", "numba", "dask")


def describe(scenario: Scenario, assignments: list[str], direct: bool, fmu_dir: Path | None) -> dict:
    """The scenario, every --set, stop time, rates and push, the path (direct or FMUs) with the FMUs'
    GUIDs, package versions, the git revision of the sources (None outside a checkout) and the time.

    Parameters
    ----------
    scenario : Scenario
        The scenario as run (after its ``--set``).
    assignments : list of str
        The ``--set`` assignments.
    direct : bool
        Whether the run was in-process.
    fmu_dir : Path or None
        Where the FMUs came from.

    Returns
    -------
    dict
        What NAME.json holds.
    """
    fmus = {}
    if not direct and fmu_dir is not None:
        from fmpy import read_model_description

        for instance in scenario.instances:
            name = INSTANCE_FMUS[instance]
            fmus[name] = read_model_description(str(Path(fmu_dir) / f"{name}.fmu")).guid
    from .recording import column_units

    return {
        "scenario": scenario.name,
        "title": scenario.title,
        "set": list(assignments),
        "stop_time": scenario.stop_time,
        "rates": dataclasses.asdict(scenario.rates),
        "disturbance": dataclasses.asdict(scenario.disturbance),
        "scenario_files": file_hashes(scenario),
        "controller_model": scenario.controller_model,
        "lqr": lqr_designs(scenario),
        "units": column_units("motor" in scenario.instances, "sensors" in scenario.instances),
        "path": "direct" if direct else "fmus",
        "fmus": fmus,
        "versions": {p: _version(p) for p in PACKAGES},
        "git_revision": _git_revision(),
        "created_utc": datetime.now(UTC).isoformat(timespec="seconds"),
    }


def write_sidecar(path: Path, info: dict) -> Path:
    """The description as JSON, written atomically (recording.write_atomically).

    Parameters
    ----------
    path : Path
        NAME.json.
    info : dict
        What ``describe`` returns.

    Returns
    -------
    Path
    """
    text = json.dumps(info, indent=2) + "\n"
    return write_atomically(path, lambda tmp: tmp.write_text(text))


def sidecar_scenario(trace: Path) -> Scenario | None:
    """The scenario, with its --set applied, of the run that wrote ``trace`` (from NAME.json beside it): the
    scenario file the run recorded, where it still exists, else the shipped scenario of the recorded name;
    None when there is no sidecar, or one that no longer makes a scenario."""
    from ..config.scenario import load_scenario

    try:
        info = json.loads(Path(trace).with_suffix(".json").read_text(encoding="utf-8"))
        files = info.get("scenario_files") or []
        recorded = Path(files[0]["path"]) if files else None
        source = str(recorded) if recorded is not None and recorded.is_file() else info["scenario"]
        return load_scenario(source).with_set(list(info.get("set", [])))
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _version(package: str) -> str | None:
    try:
        return version(package)
    except PackageNotFoundError:
        return None


def _git_revision() -> str | None:
    try:
        done = subprocess.run(["git", "-C", str(PROJECT_ROOT), "rev-parse", "HEAD"], capture_output=True, text=True,
                              check=False, timeout=5)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return done.stdout.strip() if done.returncode == 0 else None
