"""Several threads whose first FMI call comes at the same moment, several FMUs in a host without
pythonfmu, and an FMU instantiated again after the copy it was first loaded from is deleted.

Each case is a fresh child process (the first use of the library happens once per process): once in
`make test` (before the fixes every run failed), ten times with more threads in `make test-slow`.
"""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from conftest import compile_c_host, host_environment, run_children

HOSTS = Path(__file__).parent / "hosts"
ALL = "BicycleAcrobot,DCMotorDrive,Supervisor,Sensors"


@pytest.fixture(scope="session")
def threads_host(tmp_path_factory) -> Path:
    """tests/hosts/threads.c, compiled."""
    return compile_c_host(tmp_path_factory, HOSTS / "threads.c", "-lpthread")


def _outputs(results):
    return [(r.returncode, r.stdout.strip().splitlines()[-2:], r.stderr[-600:]) for r in results]


def _c_host_runs(threads_host, fmu_paths, tmp_path, names, threads, runs):
    from fmpy import read_model_description

    args = [str(threads_host), str(threads)]
    for name in names:
        unzip = tmp_path / name
        with zipfile.ZipFile(fmu_paths[name]) as z:
            z.extractall(unzip)
        args += [str(unzip), name, read_model_description(str(fmu_paths[name])).guid]
    results = [subprocess.run(args, env=host_environment(), capture_output=True, text=True, timeout=120)
               for _ in range(runs)]
    assert [(r.returncode, r.stdout) for r in results] == [(0, f"ok {threads}\n")] * runs, _outputs(results)


def test_threads_of_a_c_host_instantiate_at_once_as_the_first_use(threads_host, fmu_paths, tmp_path):
    """Four threads of a C host (no interpreter yet) instantiate at the same moment, two the drive and
    two the Sensors (each FMU with its own copy of the library): the interpreter is started once, each
    slave script executed once, and every thread gets a working instance. Before: every run crashed
    (SIGSEGV, or "Fatal Python error"), 6 of 6 with the drive alone and 5 of 5 with all four FMUs."""
    _c_host_runs(threads_host, fmu_paths, tmp_path, ("DCMotorDrive", "Sensors"), 4, 1)


@pytest.mark.slow
@pytest.mark.parametrize("names", [("DCMotorDrive",), tuple(ALL.split(","))], ids=["one FMU", "four FMUs"])
def test_threads_of_a_c_host_instantiate_at_once_ten_times(threads_host, fmu_paths, tmp_path, names):
    _c_host_runs(threads_host, fmu_paths, tmp_path, names, 8, 10)


def test_threads_of_a_python_host_instantiate_at_once_as_the_first_use(fmu_dir):
    """fmpy's FMU2Slave in four threads at the same moment, in a host where pythonfmu is not installed,
    two threads on the drive and two on the Sensors: each thread gets its instance (the second thread
    of an FMU waits for the slave script the first is executing), each FMU uses its own bundled
    pythonfmu under its private name, and no top-level module pythonfmu appears in the host. Before:
    one instance in four threads, and "cannot import name 'Boolean' from 'pythonfmu'"."""
    _python_host_runs(fmu_dir, "DCMotorDrive,Sensors", 4, "no-pythonfmu", 1)


@pytest.mark.slow
@pytest.mark.parametrize("names, mode", [("DCMotorDrive", "installed"), (ALL, "no-pythonfmu")],
                         ids=["one FMU", "four FMUs without pythonfmu"])
def test_threads_of_a_python_host_instantiate_at_once_ten_times(fmu_dir, names, mode):
    _python_host_runs(fmu_dir, names, 8, mode, 10)


def _python_host_runs(fmu_dir, names, threads, mode, runs):
    results = run_children([[sys.executable, str(HOSTS / "threads.py"), str(fmu_dir), names, str(threads), mode]]
                           * runs, parallel=2)
    assert [(r.returncode, r.stdout.split()) for r in results] == \
        [(0, ["ok", str(threads), "pythonfmu", "0"])] * runs, _outputs(results)


def test_a_lazy_import_works_after_the_first_copy_of_the_fmu_is_deleted(fmu_dir):
    """fmpy's simulate_fmu deletes its unzipped copy afterwards; the next instance comes from a new
    copy. A module of the private package imported only then (plant.fmu_values, which the drive
    does not import) is found in the new copy. Before: ModuleNotFoundError, 5 of 5 runs."""
    results = run_children([[sys.executable, str(HOSTS / "lazy_import.py"), str(fmu_dir), "DCMotorDrive",
                             "plant.fmu_values"]])
    r = results[0]
    assert r.returncode == 0, (r.stdout, r.stderr[-2000:])
    assert r.stdout.startswith("imported _acrobike_DCMotorDrive_") and "/plant/fmu_values.py" in r.stdout
