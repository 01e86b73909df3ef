"""Processes that used the FMUs exit cleanly, every time, calling nothing but standard FMI.

Each child is a plain host (tests/hosts, fmpy only, or fmus/examples/chost.c) run with its
stdout and stderr piped, as a test harness or a tool would run it.
"""

from __future__ import annotations

import sys
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description

from conftest import host_environment, run_children

HOSTS = Path(__file__).parent / "hosts"
#: children per case: one in `make test`, 20 in `make test-slow` (an exit crash that shows once in
#: twenty runs, as pythonfmu's double free did, needs the many; and they all compute the same)
RUNS, RUNS_SLOW = 1, 20


def _all_fmus_exit_cleanly(fmu_dir, mode, runs):
    results = run_children([[sys.executable, str(HOSTS / "all_fmus.py"), str(fmu_dir), mode]] * runs)
    bad = [(r.returncode, r.stderr[-300:]) for r in results if r.returncode != 0 or not r.stdout.startswith("done")]
    assert not bad, f"{len(bad)} of {runs} runs failed: {bad[:3]}"
    assert len({r.stdout for r in results}) == 1  # and they all computed the same thing


@pytest.mark.parametrize("mode", ["free", "keep"])
def test_plain_fmpy_host_with_all_fmus_exits_cleanly(fmu_dir, mode):
    """All four FMUs at once in a closed loop; then terminate and fmi2FreeInstance with the
    library left loaded (free), or exit with the instances alive (keep)."""
    _all_fmus_exit_cleanly(fmu_dir, mode, RUNS)


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["free", "keep"])
def test_plain_fmpy_host_with_all_fmus_exits_cleanly_twenty_times(fmu_dir, mode):
    _all_fmus_exit_cleanly(fmu_dir, mode, RUNS_SLOW)


def test_unloading_the_library_after_free_exits_cleanly(fmu_dir):
    """fmpy's freeInstance also unloads the library (dlclose); the library stays mapped."""
    results = run_children([[sys.executable, str(HOSTS / "all_fmus.py"), str(fmu_dir), "unload"]] * RUNS)
    assert [r.returncode for r in results] == [0] * RUNS, results[0].stderr[-300:]


def test_c_host_exits_cleanly_without_any_non_standard_call(chost, fmu_paths, tmp_path):
    import re

    import fmus

    source = (Path(fmus.__file__).parent / "examples" / "chost.c").read_text()
    looked_up = re.findall(r"LOAD\(\w+TYPE, (\w+)\)|dlsym\(\w+, \"(\w+)\"\)", source)
    assert looked_up and all(name.startswith("fmi2") for pair in looked_up for name in pair if name), looked_up
    unzip = tmp_path / "fmu"
    with zipfile.ZipFile(fmu_paths["BicycleAcrobot"]) as z:
        z.extractall(unzip)
    md = read_model_description(str(fmu_paths["BicycleAcrobot"]))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    env = host_environment()
    args = [str(chost), str(unzip), "BicycleAcrobot", md.guid, "100", "0.001", str(vr["tau"]), str(vr["theta_p"])]
    import subprocess

    results = [subprocess.run(args, env=env, capture_output=True, text=True, timeout=60) for _ in range(RUNS)]
    assert [r.returncode for r in results] == [0] * RUNS, results[0].stderr[-500:]
    assert len({r.stdout for r in results}) == 1
