"""The compiled engine: numba's build of the kernels (plant.kernel), made once and cached by their code.

Every kernel is a plain Python function; ``compiled(function)`` registers all of them with numba
(``register_jitable``: the same function objects, callable from compiled code) and returns the
compiled ``function``. Two kernels have a compiled form of their own, because Python's arithmetic
and numba's differ where they live: the sensors' noise draw (Python's unbounded integers against
numba's unsigned 64-bit ones; the same numbers) and the learned throw's identification after a flight
(numpy's least squares and scipy's Riccati solver, called from compiled code through ``numba.objmode``).

Numba's cache holds the build next to this file. It is keyed by the kernels' code, not by the
files' dates: the abstract syntax trees of the modules that define kernels, without docstrings, so
that a docstring or comment edit keeps the cache and a code edit anywhere in them drops it.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import importlib.util
import inspect
from pathlib import Path

from plant.kernel import KERNELS

from ..paths import PROJECT_ROOT

JIT_OPTIONS = {"cache": True, "error_model": "numpy", "nogil": True}


def available() -> bool:
    """Whether numba is installed (else the kernels run as Python, to the same bits)."""
    return importlib.util.find_spec("numba") is not None


def code_digest(sources) -> str:
    """SHA-256 of the sources' syntax trees without docstrings: equal for sources that differ only in
    comments, docstrings or layout."""
    digest = hashlib.sha256()
    for source in sources:
        tree = ast.parse(source)
        for node in ast.walk(tree):
            body = getattr(node, "body", None)
            if isinstance(body, list) and body and isinstance(body[0], ast.Expr) \
                    and isinstance(body[0].value, ast.Constant) and isinstance(body[0].value.value, str):
                node.body = body[1:] or [ast.Pass()]
        digest.update(ast.dump(tree, include_attributes=False).encode())
    return digest.hexdigest()


def build_sources() -> list[Path]:
    """The files a build depends on: every module of the model packages (their kernels and the constants
    the kernels read), every other module that defines kernels (the batch engine's loop, the balance
    criterion) and this file."""
    files = [f for package in ("plant", "motor", "controller") for f in sorted((PROJECT_ROOT / package).glob("*.py"))]
    others = sorted({Path(inspect.getfile(f)).resolve() for f in KERNELS} - set(files))
    return [*files, *others, Path(__file__).resolve()]


@functools.lru_cache(maxsize=1)
def build_digest() -> str:
    """``code_digest`` of ``build_sources``: the key of the cached build."""
    return code_digest(f.read_text(encoding="utf-8") for f in build_sources())


@functools.lru_cache(maxsize=1)
def _numba():
    """numba, with every kernel registered, the two compiled forms and the cache locator installed."""
    import numba
    from numba.core import caching
    from numba.extending import overload, register_jitable

    from controller import sensors, throw

    special = {sensors.gaussian, throw.identify}
    for function in KERNELS:
        if function not in special:
            register_jitable(function)
    _overload_gaussian(numba, overload, sensors)
    _overload_identify(numba, overload, throw)
    _install_locator(caching)
    return numba


def _overload_gaussian(numba, overload, sensors) -> None:
    import numpy as np

    golden, mix1, mix2 = np.uint64(0x9E3779B97F4A7C15), np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB)
    u2, u11, u27, u30, u31, one = (np.uint64(k) for k in (2, 11, 27, 30, 31, 1))

    @numba.njit(inline="always")
    def mix(z):
        z = z + golden
        z = (z ^ (z >> u30)) * mix1
        z = (z ^ (z >> u27)) * mix2
        return z ^ (z >> u31)

    @overload(sensors.gaussian, jit_options={"error_model": "numpy"})
    def gaussian(seed, n, channel):
        def impl(seed, n, channel):
            key = mix(mix(np.uint64(seed)) ^ ((np.uint64(n) << u2) | np.uint64(channel)))
            v1 = float((key >> u11) + one) / 2.0**53
            v2 = float(mix(key) >> u11) / 2.0**53
            return np.sqrt(-2.0 * np.log(v1)) * np.cos(2.0 * np.pi * v2)
        return impl


def _overload_identify(numba, overload, throw) -> None:
    @overload(throw.identify)
    def identify(pi0, id_prior, q, r, period, T):
        def impl(pi0, id_prior, q, r, period, T):
            with numba.objmode(out="UniTuple(float64, 11)"):
                out = throw.identify(pi0, id_prior, q, r, period, T)
            return out
        return impl


#: the files of the functions compiled here, whose builds the kernel-code locator keys
_COMPILED_FILES: set[str] = set()


def _install_locator(caching) -> None:
    """Put the kernel-code locator first in numba's list; it answers for the functions ``compiled`` builds."""

    class KernelCodeLocator(caching.InTreeCacheLocator):
        def get_source_stamp(self):
            return build_digest()

        def get_disambiguator(self):
            return "kernels"

        @classmethod
        def from_function(cls, py_func, py_file):
            if str(Path(py_file).resolve()) not in _COMPILED_FILES:
                return None
            return super().from_function(py_func, py_file)

    caching.CacheImpl._locator_classes.insert(0, KernelCodeLocator)


@functools.lru_cache(maxsize=None)
def compiled(function):
    """The compiled form of the kernel ``function`` (numba's build, cached under the kernels' code)."""
    numba = _numba()
    _COMPILED_FILES.add(str(Path(inspect.getfile(function)).resolve()))
    return numba.njit(**JIT_OPTIONS)(function)


def cached(dispatcher) -> bool:
    """Whether numba's cache holds a build of ``dispatcher`` for the kernels' code as they are now."""
    try:
        return bool(dispatcher._cache._cache_file._load_index())
    except (AttributeError, OSError, EOFError):
        return False
