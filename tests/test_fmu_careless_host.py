"""A careless host: wrong references and types, many instances sharing one library, many
instantiate/free cycles. Each runs as a child process (tests/hosts, plain fmpy), since the
failure it guards against is a crash."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from conftest import run_children

HOSTS = Path(__file__).parent / "hosts"
ROOT = Path(__file__).resolve().parents[1]
CYCLES = 100  # pythonfmu 0.7 grew 16-27 kB per cycle: 6.5-11 MB over the four FMUs, beyond RSS_LIMIT_KB
RSS_LIMIT_KB = 5 * 1024


def _run(script, *args):
    (result,) = run_children([[sys.executable, str(HOSTS / script), *map(str, args)]], timeout=300)
    return result


def test_host_mistakes_are_errors_and_the_instance_stays_usable(fmu_dir):
    """getReal/setReal/getInteger with an unknown reference, the wrong type, or setReal on an
    output: fmi2Error with a message naming the reference; then steps, terminate and free work."""
    r = _run("mistakes.py", fmu_dir)
    assert r.returncode == 0 and r.stdout.strip() == "done", (r.returncode, r.stdout[-500:], r.stderr[-500:])


@pytest.mark.parametrize("callbacks", ["plain", "project"])
def test_each_instance_logs_to_its_own_callback(fmu_dir, callbacks):
    """Five instances of the three FMUs, each FMU extracted once; freeing one leaves the rest
    alone. With a ctypes logger per instance, and with fmus.host.make_callbacks."""
    r = _run("logging_routes.py", fmu_dir, callbacks, ROOT)
    assert r.returncode == 0 and r.stdout.strip() == "done", (r.returncode, r.stdout[-500:], r.stderr[-500:])


def test_instantiate_free_cycles_do_not_grow_memory(fmu_dir):
    """CYCLES instantiate/initialise/step/free cycles of each FMU grow RSS by less than 5 MB in all."""
    r = _run("memory.py", fmu_dir, CYCLES)
    assert r.returncode == 0, r.stderr[-500:]
    growth = {line.split()[0]: int(line.split()[1]) for line in r.stdout.splitlines()}
    assert set(growth) == {"BicycleAcrobot", "DCMotorDrive", "Supervisor", "Sensors", "TorqueActuator"}
    assert sum(growth.values()) < RSS_LIMIT_KB, growth
    print(f"RSS growth over {CYCLES} cycles [kB]: {growth}")
