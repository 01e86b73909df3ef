"""The compiled engine: numba's build of the batch engine's kernels (plant.kernel, plant.compiler), made once
and cached by their code.

``compiled(function)`` registers every kernel with numba and returns the compiled ``function``. Two kernels
have a compiled form of their own, because Python's arithmetic and numba's differ where they live: the
sensors' noise draw (Python's unbounded integers against numba's unsigned 64-bit ones; the same numbers)
and the learned throw's identification after a flight (numpy's least squares and scipy's Riccati solver,
called from compiled code through ``numba.objmode``).

Numba's cache holds the build next to the compiled function's file. It is keyed by the kernels' code, not
by the files' dates: the abstract syntax trees of the modules that define kernels, without docstrings, so
that a docstring or comment edit keeps the cache and a code edit anywhere in them drops it.
"""

from __future__ import annotations

import functools
import inspect
from pathlib import Path

from plant import compiler
from plant.compiler import available, cached, code_digest  # noqa: F401  (the engine's names for them)
from plant.kernel import KERNELS

from ..paths import PROJECT_ROOT


def build_sources() -> list[Path]:
    """The files a build depends on: every module of the model packages (their kernels and the constants
    the kernels read), every other module that defines kernels (the batch engine's loop, the balance
    criterion), this file and plant/compiler.py."""
    files = [f for package in ("plant", "motor", "controller") for f in sorted((PROJECT_ROOT / package).glob("*.py"))]
    others = sorted({Path(inspect.getfile(f)).resolve() for f in KERNELS} - set(files))
    return [*files, *others, Path(__file__).resolve()]


@functools.lru_cache(maxsize=1)
def build_digest() -> str:
    """``code_digest`` of ``build_sources``: the key of the cached build."""
    return code_digest(f.read_text(encoding="utf-8") for f in build_sources())


def _special():
    """The kernels with a compiled form of their own: (kernel, installer) pairs for plant.compiler."""
    from controller import sensors, throw

    return ((sensors.gaussian, lambda numba: _overload_gaussian(numba, sensors)),
            (throw.identify, lambda numba: _overload_identify(numba, throw)))


def _overload_gaussian(numba, sensors) -> None:
    import numpy as np
    from numba.extending import overload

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


def _overload_identify(numba, throw) -> None:
    from numba.extending import overload

    @overload(throw.identify)
    def identify(pi0, id_prior, q, r, period, T):
        def impl(pi0, id_prior, q, r, period, T):
            with numba.objmode(out="UniTuple(float64, 11)"):
                out = throw.identify(pi0, id_prior, q, r, period, T)
            return out
        return impl


@functools.lru_cache(maxsize=None)
def compiled(function):
    """The compiled form of the kernel ``function`` (numba's build, cached beside its file under the
    kernels' code)."""
    return compiler.compile_kernel(function, build_digest(), special=_special())
