"""The package as a user installs it: a built wheel in a fresh venv, run from another directory."""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(bin folder, environment, working folder) of a venv that holds only the wheel; its dependencies
    come from this environment's site-packages through a .pth line (whose own .pth files, such as the
    editable install's, are not read)."""
    tmp = tmp_path_factory.mktemp("install")
    wheels = tmp / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation",
                    "-w", str(wheels), str(ROOT)], check=True, capture_output=True)
    (wheel,) = wheels.glob("acrobike-*.whl")
    env_dir = tmp / "venv"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    site = Path(sysconfig.get_path("purelib", vars={"base": str(env_dir), "platbase": str(env_dir)}))
    (site / "deps.pth").write_text(sysconfig.get_path("purelib") + "\n")
    # this environment's pip installs into the venv (--python), so that the scripts start the venv's python
    subprocess.run([sys.executable, "-m", "pip", "--python", str(env_dir / "bin" / "python"), "install", "--quiet",
                    "--no-deps", "--no-index", str(wheel)], check=True, capture_output=True)
    work = tmp / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "ACROBIKE_FMU_DIR")}
    env["XDG_CACHE_HOME"] = str(tmp / "cache")
    return env_dir / "bin", env, work


def _run(installed, *args, timeout=300):
    bin_dir, env, work = installed
    return subprocess.run([str(bin_dir / "acrobike"), *args], cwd=work, env=env, capture_output=True, check=False,
                          text=True, timeout=timeout)


@pytest.mark.slow
def test_the_wheel_runs_from_any_directory(installed):
    """Listed, run (its FMUs built into the user's cache), built and validated from the installed wheel: `make
    test-slow` (two FMU builds); `make test` installs the wheel and runs its `acrobike` (the refused report)."""
    bin_dir, env, work = installed
    where = subprocess.run([str(bin_dir / "python"), "-c", "import orchestrator, fmus; print(orchestrator.__file__)"],
                           cwd=work, env=env, capture_output=True, text=True, check=True).stdout
    assert str(bin_dir.parent) in where and str(ROOT) not in where, where

    listed = _run(installed, "list")
    assert listed.returncode == 0, listed.stderr
    assert "fig4_04" in listed.stdout and "swingup" in listed.stdout

    # the first run builds the FMUs into the user's cache
    run = _run(installed, "run", "fig4_04_1khz", "--stop-time", "0.05", "--quiet")
    assert run.returncode == 0, run.stderr
    assert "building the FMUs into" in run.stderr and "cache" in run.stderr
    assert (work / "results" / "fig4_04_1khz.csv").is_file()

    built = _run(installed, "build-fmus", "--out", str(work / "fmus"))
    assert built.returncode == 0, built.stderr
    assert sorted(p.name for p in (work / "fmus").glob("*.fmu")) == [
        "BicycleAcrobot.fmu", "DCMotorDrive.fmu", "Sensors.fmu", "Supervisor.fmu", "TorqueActuator.fmu"]

    valid = _run(installed, "validate")
    assert valid.returncode == 0, valid.stdout + valid.stderr
    assert valid.stdout.count(": valid") == 5


def test_the_report_is_refused_before_any_run_without_a_source_checkout(installed):
    """Installed, `acrobike report` has no docs/reproduction.in.md: one line, exit code 2, nothing written into
    site-packages."""
    bin_dir, _, _ = installed
    refused = _run(installed, "report", timeout=120)
    assert refused.returncode == 2, refused.stderr
    assert refused.stderr.count("\n") == 1 and "of a source checkout" in refused.stderr, refused.stderr
    site = Path(sysconfig.get_path("purelib", vars={"base": str(bin_dir.parent), "platbase": str(bin_dir.parent)}))
    assert (site / "orchestrator").is_dir() and not (site / "docs").exists()
