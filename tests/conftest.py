"""Session fixtures for the FMU tests: the five FMUs, built once."""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def cli(*args, cwd=None) -> subprocess.CompletedProcess:
    """``acrobike ARGS`` in this process through ``orchestrator.cli.main``: its exit code and what it
    wrote to stdout and stderr (neither a terminal), run in ``cwd`` (default: the checkout)."""
    from orchestrator.cli import main

    out, err = io.StringIO(), io.StringIO()
    here = os.getcwd()
    os.chdir(cwd or ROOT)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main([str(a) for a in args])
            except SystemExit as exc:  # argparse: --help, a usage error
                code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    finally:
        os.chdir(here)
    return subprocess.CompletedProcess(list(args), code, out.getvalue(), err.getvalue())


def cli_process(*args, cwd=None) -> subprocess.CompletedProcess:
    """``python -m orchestrator ARGS`` as a child process, for what only a process shows (its entry
    point, its streams)."""
    return subprocess.run([sys.executable, "-m", "orchestrator", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd or ROOT, timeout=300)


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


@pytest.fixture(scope="session")
def dask_client():
    """One local Dask cluster for the session's sweeps that are not about processes: two workers as threads of
    this process (``sweeps.Cluster(processes=False)``), no worker start-up; the process clusters have their own
    tests (tests/test_sweep_commands.py, tests/test_throw.py)."""
    from orchestrator.studies.sweeps import Cluster

    with Cluster(workers=2, processes=False) as client:
        yield client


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


def compile_c_host(tmp_path_factory, source: Path, *libs: str) -> Path:
    """A C host compiled from ``source`` against fmpy's FMI 2.0 headers, into a fresh folder."""
    import shutil

    import fmpy

    cc = shutil.which("cc")
    if cc is None:
        pytest.fail("no C compiler (cc) on this system; the FMUs' export library needs one too")
    exe = tmp_path_factory.mktemp(source.stem) / source.stem
    include = Path(fmpy.__file__).parent / "c-code"
    subprocess.run([cc, "-O2", "-Wall", f"-I{include}", "-o", str(exe), str(source), *libs, "-ldl", "-lm"],
                   check=True)
    return exe


@pytest.fixture(scope="session")
def chost(tmp_path_factory) -> Path:
    """fmus/examples/chost.c, compiled: a C host that calls only standard FMI functions."""
    import fmus

    return compile_c_host(tmp_path_factory, Path(fmus.__file__).parent / "examples" / "chost.c")


@pytest.fixture(scope="session")
def fmusim(tmp_path_factory) -> Path:
    """fmusim, the Reference-FMUs' C host (tests/hosts/fmusim): build/fmusim/fmusim as `make test` builds
    it, else compiled here (it needs the libxml2, minizip and zlib headers: `make fmusim` installs them)."""
    source = ROOT / "tests" / "hosts" / "fmusim"
    built = ROOT / "build" / "fmusim" / "fmusim"
    newest = max(p.stat().st_mtime for p in source.rglob("*") if p.is_file())
    if built.is_file() and built.stat().st_mtime >= newest:
        return built
    out = tmp_path_factory.mktemp("fmusim")
    r = subprocess.run(["sh", str(source / "build.sh"), str(out)], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.fail(f"building fmusim failed (run `make fmusim`, which installs its headers):\n{r.stderr[-3000:]}")
    return out / "fmusim"


def host_environment() -> dict[str, str]:
    """This process's environment with the lines of ``acrobike host-env`` instead of its own
    LD_PRELOAD, PYTHONPATH and PYTHONHOME: what a C host needs to run the FMUs."""
    from fmus import host_env_lines

    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH", "PYTHONHOME")}
    env.update(line.split("=", 1) for line in host_env_lines())
    return env


def run_children(args_list, timeout=120, parallel=4):
    """Run each argument list as a child process with piped stdout/stderr, a few at a time;
    returns the CompletedProcess objects in order."""
    import subprocess
    from concurrent.futures import ThreadPoolExecutor

    def run(args):
        return subprocess.run(args, capture_output=True, text=True, timeout=timeout)

    with ThreadPoolExecutor(parallel) as pool:
        return list(pool.map(run, args_list))


def last_error(f) -> str:
    """The text of the last ERROR or DISCARD message an fmus.Fmu instance logged."""
    errors = [m for m in f.log if m[1] in ("ERROR", "DISCARD")]
    assert errors, f.log
    return errors[-1][3]
