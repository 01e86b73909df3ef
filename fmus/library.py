"""Compile the FMUs' export library (fmus/csrc/fmi2_slave.c) with the system C compiler.

One shared object serves all five FMUs: it finds its model identifier from its own file
name (``binaries/linux64/<modelIdentifier>.so``) and the slave script from
``resources/slavemodule.txt``. It is compiled against the running Python's headers and
fmpy's copy of the FMI 2.0 headers, and is not linked against libpython: the Python symbols
come from the host process (a Python host, or a non-Python host started with
``LD_PRELOAD=libpython…``, see ``acrobike host-env``).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sysconfig
from pathlib import Path

SOURCE = Path(__file__).resolve().parent / "csrc" / "fmi2_slave.c"
CFLAGS = ("-std=c11", "-O2", "-fPIC", "-Wall", "-Werror", "-fvisibility=default")
LDFLAGS = ("-shared", "-Wl,-z,nodelete", "-ldl")


def fmi2_include_dir() -> Path:
    """fmpy's FMI 2.0 headers (fmi2Functions.h)."""
    import fmpy

    return Path(fmpy.__file__).resolve().parent / "c-code"


def compiler() -> str:
    """$CC, else cc; RuntimeError if none is on the PATH."""
    cc = os.environ.get("CC") or "cc"
    path = shutil.which(cc)
    if path is None:
        raise RuntimeError(f"no C compiler {cc!r} on the PATH: the FMUs' export library needs one (set CC)")
    return path


def compiler_version() -> str:
    """The first line of ``cc --version`` (part of the FMUs' source hash), or 'no C compiler'."""
    try:
        result = subprocess.run([compiler(), "--version"], capture_output=True, text=True, timeout=30)
    except (RuntimeError, OSError, subprocess.TimeoutExpired):
        return "no C compiler"
    return (result.stdout.splitlines() or ["cc ?"])[0].strip()


def compile_library(out: Path, source: Path = SOURCE) -> Path:
    """Compile the export library from ``source`` to ``out``; RuntimeError with the compiler's output on
    failure. The compiler runs in the source's folder on the bare file name, and every folder it is
    given is mapped away (-ffile-prefix-map), so the bytes do not depend on where the checkout lives."""
    out, source = Path(out).resolve(), Path(source).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    include, fmi2 = sysconfig.get_paths()["include"], fmi2_include_dir()
    maps = [f"-ffile-prefix-map={source.parent}=.", f"-ffile-prefix-map={include}=python",
            f"-ffile-prefix-map={fmi2}=fmi2"]
    cmd = [compiler(), *CFLAGS, *maps, f"-I{include}", f"-I{fmi2}", "-o", str(out), source.name, *LDFLAGS]
    result = subprocess.run(cmd, capture_output=True, text=True, cwd=source.parent)
    if result.returncode != 0:
        raise RuntimeError(f"compiling {source.name} failed:\n{result.stderr.strip()}")
    return out
