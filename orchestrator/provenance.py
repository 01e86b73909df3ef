"""What produced a result: the sidecar NAME.json written beside each trace."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
from datetime import UTC, datetime
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from .parameters import INSTANCE_FMUS
from .scenario import Scenario

PACKAGES = ("acrobike", "numpy", "scipy", "matplotlib", "fmpy", "pythonfmu", "numba", "dask")
ROOT = Path(__file__).resolve().parents[1]


def describe(scenario: Scenario, assignments: list[str], direct: bool, fmu_dir: Path | None) -> dict:
    """The scenario, every --set, stop time, rates and push, the path (direct or FMUs) with the FMUs'
    GUIDs, package versions, the git revision of the sources (None outside a checkout) and the time."""
    fmus = {}
    if not direct and fmu_dir is not None:
        from fmpy import read_model_description

        for instance in scenario.instances:
            name = INSTANCE_FMUS[instance]
            fmus[name] = read_model_description(str(Path(fmu_dir) / f"{name}.fmu")).guid
    return {
        "scenario": scenario.name,
        "title": scenario.title,
        "set": list(assignments),
        "stop_time": scenario.stop_time,
        "rates": dataclasses.asdict(scenario.rates),
        "disturbance": dataclasses.asdict(scenario.disturbance),
        "path": "direct" if direct else "fmus",
        "fmus": fmus,
        "versions": {p: _version(p) for p in PACKAGES},
        "git_revision": _git_revision(),
        "created_utc": datetime.now(UTC).isoformat(timespec="seconds"),
    }


def write_sidecar(path: Path, info: dict) -> Path:
    """The description as JSON, written to a temporary file and renamed (never a partial file)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.partial")
    try:
        tmp.write_text(json.dumps(info, indent=2) + "\n")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def _version(package: str) -> str | None:
    try:
        return version(package)
    except PackageNotFoundError:
        return None


def _git_revision() -> str | None:
    try:
        done = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True, check=False,
                              timeout=5)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return done.stdout.strip() if done.returncode == 0 else None
