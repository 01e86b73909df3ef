"""Session fixtures for the FMU tests: the three FMUs, built once, and a clean exit."""

from __future__ import annotations

import gc
import os
import sys
from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    """A folder with up-to-date FMUs: $ACROBIKE_FMU_DIR, else build/fmus if current, else a fresh build."""
    import pythonfmu  # noqa: F401 - the installed copy, before any FMU puts its own on sys.path

    from fmus import DEFAULT_OUT, build_all, is_stale

    env = os.environ.get("ACROBIKE_FMU_DIR")
    if env:
        if is_stale(Path(env)):
            pytest.fail(f"ACROBIKE_FMU_DIR={env} holds missing or stale FMUs")
        return Path(env)
    if not is_stale(DEFAULT_OUT):
        return DEFAULT_OUT
    out = tmp_path_factory.mktemp("fmus")
    build_all(out)
    return out


@pytest.fixture(scope="session")
def fmu_paths(fmu_dir) -> dict[str, Path]:
    from fmus import FMU_NAMES

    return {name: fmu_dir / f"{name}.fmu" for name in FMU_NAMES}


@pytest.fixture
def load(fmu_paths):
    """load("BicycleAcrobot", name=..., logging_on=...) -> fmus.Fmu, freed after the test."""
    from fmus import Fmu

    opened = []

    def _load(model: str, name: str | None = None, logging_on: bool = True):
        f = Fmu(fmu_paths[model], name or f"{model}_{len(opened)}", logging_on=logging_on)
        opened.append(f)
        return f

    yield _load
    for f in reversed(opened):
        f.close()


def pytest_sessionfinish(session, exitstatus):
    """After all instances are freed, shut the pythonfmu binaries down (pythonfmu issue #229)."""
    if "fmus.host" in sys.modules:
        gc.collect()
        sys.modules["fmus.host"].finalize_pythonfmu_libraries()
