"""Build BicycleAcrobot.fmu, DCMotorDrive.fmu, Supervisor.fmu, Sensors.fmu and TorqueActuator.fmu
(``python -m fmus.build [--out DIR]``)."""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import pprint
import re
import shutil
import string
import sys
import tempfile
import time
import tomllib
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HERE = Path(__file__).resolve().parent
#: A source checkout (pyproject.toml beside the packages), not an installed wheel.
CHECKOUT = (ROOT / "pyproject.toml").is_file()


def _default_out() -> Path:
    """build/fmus in a checkout; installed, the user's cache ($XDG_CACHE_HOME or ~/.cache)/acrobike/fmus,
    since site-packages is no place to write."""
    if CHECKOUT:
        return ROOT / "build" / "fmus"
    cache = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(cache) / "acrobike" / "fmus"


DEFAULT_OUT = _default_out()
FMU_NAMES = ("BicycleAcrobot", "DCMotorDrive", "Supervisor", "Sensors", "TorqueActuator")
BUILD_INFO = "resources/acrobike_build.json"
_SOURCE_DIRS = ("plant", "motor", "controller", "fmus")
_PROJECT_PACKAGES = ("plant", "motor", "controller")
_FOREIGN = ("control", "matplotlib", "fmpy", "libcosimpy", "orchestrator")


def source_files() -> list[Path]:
    """The files whose content determines the FMUs."""
    files = []
    for d in _SOURCE_DIRS:
        files += [p for p in (ROOT / d).rglob("*") if p.is_file() and p.suffix in (".py", ".txt", ".c")
                  and "__pycache__" not in p.parts]
    return sorted(files)


def _versions() -> str:
    """Versions of what the build's output depends on: the Python and C compiler the export library
    is compiled with, and the packages start values are computed with."""
    from importlib.metadata import PackageNotFoundError, version

    from .library import compiler_version

    out = [f"acrobike {project_version()}", f"python {sys.version_info.major}.{sys.version_info.minor}",
           compiler_version()]
    for dist in ("pythonfmu", "numpy", "scipy"):
        try:
            out.append(f"{dist} {version(dist)}")
        except PackageNotFoundError:
            out.append(f"{dist} -")
    return "; ".join(out)


def source_hash() -> str:
    """sha256 over the FMUs' source files and the versions of the packages the build uses."""
    h = hashlib.sha256()
    for p in source_files():
        h.update(p.relative_to(ROOT).as_posix().encode())
        h.update(b"\0")
        h.update(p.read_bytes())
        h.update(b"\0")
    h.update(_versions().encode())
    return h.hexdigest()


def project_version() -> str:
    """pyproject.toml's version in a checkout, the installed distribution's otherwise."""
    try:
        return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["version"]
    except (OSError, KeyError, tomllib.TOMLDecodeError):
        pass
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("acrobike")
    except PackageNotFoundError:
        return "0"


def read_build_info(fmu: Path) -> dict | None:
    """The build record stored in an FMU, or None if the file is missing or not one of ours."""
    try:
        with zipfile.ZipFile(fmu) as z:
            return json.loads(z.read(BUILD_INFO))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None


def is_stale(out_dir: Path = DEFAULT_OUT) -> bool:
    """True if any of the FMUs in out_dir is missing or was built from other sources."""
    current = source_hash()
    for name in FMU_NAMES:
        info = read_build_info(Path(out_dir) / f"{name}.fmu")
        if info is None or info.get("source_sha256") != current:
            return True
    return False


# ----- staging ---------------------------------------------------------------------------
_ABS_IMPORT = re.compile(r"^(\s*)from (" + "|".join(_PROJECT_PACKAGES) + r")((?:\.\w+)*) import ", re.M)
_BAD_IMPORT = re.compile(r"^\s*(?:import|from)\s+(" + "|".join(_PROJECT_PACKAGES + _FOREIGN) + r")\b", re.M)


def _copy_package(src: Path, dst: Path) -> None:
    """Copy a project package into the private package; its absolute imports of sibling project
    packages become relative ones (``from plant import`` -> ``from ..plant import``)."""
    for f in sorted(src.rglob("*.py")):
        if "__pycache__" in f.parts:
            continue
        rel = f.relative_to(src)
        depth = len(rel.parts)  # 1: directly in the package
        dots = "." * (depth + 1)
        text = _ABS_IMPORT.sub(lambda m, dots=dots: f"{m.group(1)}from {dots}{m.group(2)}{m.group(3)} import ",
                               f.read_text(encoding="utf-8"))
        out = dst / rel
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text, encoding="utf-8")


def _stage(spec, stage: Path, digest: str) -> tuple[Path, Path]:
    """Write the slave script and the private package; return (script, package dir)."""
    pkgdir = stage / f"_acrobike_{spec.name}"
    pkgdir.mkdir(parents=True)
    (pkgdir / "__init__.py").write_text(f'"""Project code bundled in {spec.name}.fmu."""\n', encoding="utf-8")
    for pkg in spec.packages:
        _copy_package(ROOT / pkg, pkgdir / pkg)
    for mod in ("slave.py", "outputs.py", f"{spec.model_module}.py"):
        shutil.copy(HERE / "_runtime" / mod, pkgdir / mod)
    for f in sorted(pkgdir.rglob("*.py")):
        m = _BAD_IMPORT.search(f.read_text(encoding="utf-8"))
        if m:
            raise RuntimeError(f"{spec.name}: bundled {f.relative_to(stage)} still imports {m.group(1)!r}")
    alias = f"_acrobike_{spec.name}_{digest[:12]}"
    module = f"acrobike_{spec.name.lower()}_{digest[:12]}"
    keys = ("name", "type", "causality", "variability", "start", "description", "min", "max", "read")
    variables = [{k: v[k] for k in keys if k in v} for v in spec.variables]
    text = string.Template((HERE / "slave_template.py.txt").read_text(encoding="utf-8")).substitute(
        name=spec.name, description=spec.description, description_repr=repr(spec.description), pkgdir=pkgdir.name,
        alias=alias, model_module=spec.model_module,
        variables=pprint.pformat(tuple(variables), width=110, sort_dicts=False).replace("\n", "\n" + " " * 4))
    script = stage / f"{module}.py"
    script.write_text(text, encoding="utf-8")
    return script, pkgdir


def _build_one(spec, out_dir: Path, work: Path, digest: str, library: bytes) -> Path:
    import pythonfmu
    from pythonfmu.builder import FmuBuilder

    from .modeldescription import complete_model_description, rezip_fmu

    if not FmuBuilder.has_binary():
        raise RuntimeError(f"pythonfmu imported from {pythonfmu.__file__} has no binaries; "
                           "import the installed pythonfmu before loading any FMU")
    stage = work / spec.name
    script, pkgdir = _stage(spec, stage, digest)
    alias = f"_acrobike_{spec.name}_{digest[:12]}"

    def ours(key):
        return key == script.stem or key == alias or key.startswith(alias + ".")

    # an FMU of these sources loaded in this process has the same module names (with its own
    # pythonfmu): set them aside, so that the builder imports the staged script with the installed one
    loaded = {k: sys.modules.pop(k) for k in [k for k in sys.modules if ours(k)]}
    try:
        fmu = Path(FmuBuilder.build_FMU(script, dest=work / "out", project_files=[pkgdir],
                                        canGetAndSetFMUstate=True, canSerializeFMUstate=True))
    finally:  # the builder leaves the staging dir on sys.path and the modules imported
        while str(script.parent) in sys.path:
            sys.path.remove(str(script.parent))
        for key in [k for k in sys.modules if ours(k)]:
            del sys.modules[key]
        sys.modules.update(loaded)
    info = {"fmu": spec.name, "source_sha256": digest, "built_with": _versions(), "private_package": alias,
            "slave_module": script.stem}
    # the project's export library replaces pythonfmu's binaries (docs/fmus.md, "The export library")
    rezip_fmu(fmu, lambda md: complete_model_description(md, spec, version=project_version()),
              extra={BUILD_INFO: (json.dumps(info, indent=1, sort_keys=True) + "\n").encode(),
                     f"binaries/linux64/{spec.name}.so": library},
              keep=lambda name: not name.startswith("binaries/"))
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{spec.name}.fmu"
    shutil.move(str(fmu), target)
    return target


def build_all(out_dir: Path = DEFAULT_OUT) -> dict[str, Path]:
    """Build the five FMUs into out_dir; returns {model name: path}. Byte-identical on rebuild."""
    from .variables import all_specs

    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise ValueError(f"output {out_dir} exists and is not a directory")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RuntimeError(f"cannot create the output directory {out_dir}: {exc.strerror}") from None
    from .library import compile_library

    digest = source_hash()
    result = {}
    with tempfile.TemporaryDirectory(prefix="acrobike_fmus_") as tmp:
        library = compile_library(Path(tmp) / "fmi2_slave.so").read_bytes()
        for name, spec in all_specs().items():
            result[name] = _build_one(spec, out_dir, Path(tmp), digest, library)
    return result


def main(argv: list[str] | None = None) -> int:
    """``python -m fmus.build [--out DIR] [--if-stale]``: build the five FMUs; exit code 0."""
    parser = argparse.ArgumentParser(prog="python -m fmus.build", description=__doc__)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output directory (default {DEFAULT_OUT})")
    parser.add_argument("--if-stale", action="store_true", help="build only if missing or out of date")
    args = parser.parse_args(argv)
    if args.if_stale and not is_stale(args.out):
        print(f"FMUs in {args.out} are up to date")
        return 0
    t0 = time.perf_counter()
    try:
        paths = build_all(args.out)
    except (ValueError, RuntimeError) as exc:
        print(f"fmus.build: error: {exc}", file=sys.stderr)
        return 2
    for path in paths.values():
        print(path)
    print(f"built {len(paths)} FMUs in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
