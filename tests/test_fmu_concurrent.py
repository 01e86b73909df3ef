"""Several threads whose first FMI call comes at the same moment, several FMUs in a host without
pythonfmu, and an FMU instantiated again after the copy it was first loaded from is deleted.

Each case is a fresh child process (the first use of the library happens once per process), run a
few times, because a race shows only in some of the runs: before the fixes, the C host crashed in
6 of 6 runs and the Python hosts got one instance in four (docs/fmus.md, "Concurrent first use").
"""

from __future__ import annotations

import sys
import zipfile
from pathlib import Path

import pytest

from conftest import compile_c_host, host_environment, run_children

HOSTS = Path(__file__).parent / "hosts"
ALL = "BicycleAcrobot,DCMotorDrive,Supervisor,Sensors"
RUNS = 3


@pytest.fixture(scope="session")
def threads_host(tmp_path_factory) -> Path:
    """tests/hosts/threads.c, compiled."""
    return compile_c_host(tmp_path_factory, HOSTS / "threads.c", "-lpthread")


def _outputs(results):
    return [(r.returncode, r.stdout.strip().splitlines()[-2:], r.stderr[-600:]) for r in results]


def test_threads_of_a_c_host_instantiate_at_once_as_the_first_use(threads_host, fmu_paths, tmp_path):
    """Four threads of a C host (no interpreter yet) instantiate the drive at the same moment: the
    library starts the interpreter once, and every thread gets a working instance."""
    from fmpy import read_model_description

    unzip = tmp_path / "drive"
    with zipfile.ZipFile(fmu_paths["DCMotorDrive"]) as z:
        z.extractall(unzip)
    guid = read_model_description(str(fmu_paths["DCMotorDrive"])).guid
    args = [str(threads_host), str(unzip), "DCMotorDrive", guid, "4"]
    import subprocess

    results = [subprocess.run(args, env=host_environment(), capture_output=True, text=True, timeout=120)
               for _ in range(RUNS)]
    assert [(r.returncode, r.stdout) for r in results] == [(0, "ok 4\n")] * RUNS, _outputs(results)


PYTHON_CASES = [("DCMotorDrive", 4, "installed", 2), (ALL, 4, "no-pythonfmu", 1)]


@pytest.mark.parametrize("names, threads, mode, runs", PYTHON_CASES, ids=["one FMU", "four FMUs without pythonfmu"])
def test_threads_of_a_python_host_instantiate_at_once_as_the_first_use(fmu_dir, names, threads, mode, runs):
    """fmpy's FMU2Slave in several threads at the same moment: each thread gets its instance (the
    second thread waits for the slave script the first is executing). With four different FMUs in a
    host where pythonfmu is not installed, each FMU uses its own bundled copy under its private name,
    and no top-level module pythonfmu appears in the host."""
    _python_host_runs(fmu_dir, names, threads, mode, runs)


@pytest.mark.slow
@pytest.mark.parametrize("names, threads, mode, runs", [(n, 8, m, 10) for n, _, m, _ in PYTHON_CASES],
                         ids=["one FMU", "four FMUs without pythonfmu"])
def test_threads_of_a_python_host_instantiate_at_once_ten_times(fmu_dir, names, threads, mode, runs):
    _python_host_runs(fmu_dir, names, threads, mode, runs)


def _python_host_runs(fmu_dir, names, threads, mode, runs):
    results = run_children([[sys.executable, str(HOSTS / "threads.py"), str(fmu_dir), names, str(threads), mode]]
                           * runs, parallel=2)
    assert [(r.returncode, r.stdout.split()) for r in results] == \
        [(0, ["ok", str(threads), "pythonfmu", "0"])] * runs, _outputs(results)


def test_a_lazy_import_works_after_the_first_copy_of_the_fmu_is_deleted(fmu_dir):
    """fmpy's simulate_fmu deletes its unzipped copy afterwards; the next instance comes from a new
    copy. A module of the private package imported only then (plant.fmu_values, which the Supervisor
    does not import) is found in the new copy."""
    results = run_children([[sys.executable, str(HOSTS / "lazy_import.py"), str(fmu_dir), "Supervisor",
                             "plant.fmu_values"]])
    r = results[0]
    assert r.returncode == 0, (r.stdout, r.stderr[-2000:])
    assert r.stdout.startswith("imported _acrobike_Supervisor_") and "/plant/fmu_values.py" in r.stdout
