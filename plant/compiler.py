"""Numba's build of a kernel (plant.kernel), cached on disk under the kernels' code.

Two callers build here: the batch engine (orchestrator.engines.jit) and a plant asked to run compiled
(``BicyclePlant(compiled=True)``, the plant FMU's parameter ``compiled``). Every kernel is registered with
numba (``register_jitable``: the same function objects, callable from compiled code), but those a caller
gives a compiled form of its own. The same source runs compiled and as Python, to the same bits.

A build is cached under a key of the code it depends on (``code_digest``: the modules' syntax trees
without docstrings), not under the files' dates or places: an FMU's copy of the kernels, unpacked anew
by every host, finds the build of the same code in the user's cache (``user_cache_dir``). Nothing imports
numba until a build is asked for.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import inspect
import os
from pathlib import Path

from .kernel import KERNELS

#: numba's options for every build: cached, numpy's error model (division by zero gives inf or nan, as
#: the kernels' Python does not reach), no GIL held
JIT_OPTIONS = {"cache": True, "error_model": "numpy", "nogil": True}


def available() -> bool:
    """Whether numba can be imported (else the kernels run as Python, to the same bits)."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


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


def user_cache_dir() -> Path:
    """Where builds of kernels outside a checkout are cached: $XDG_CACHE_HOME (or ~/.cache)/acrobike/numba."""
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "acrobike" / "numba"


#: plant/kernels.py's source, read on import: an FMU's copy of this package may outlive its unpacked files
_KERNELS_SOURCE = (Path(__file__).parent / "kernels.py").read_text(encoding="utf-8")
#: resolved source file -> (the key of its builds, the folder they are cached in or None beside the file)
_BUILDS: dict[str, tuple[str, Path | None]] = {}
#: the kernels registered with numba, each once: a jitable, or its own compiled form
_REGISTERED: set = set()


def _register(numba, kernels, special) -> None:
    """Give numba each of ``special``'s kernels its compiled form (``installer(numba)``) and register the
    other ``kernels`` as they are, each the first time it is asked for."""
    from numba.extending import register_jitable

    for function, install in special:
        if function not in _REGISTERED:
            install(numba)
            _REGISTERED.add(function)
    for function in kernels:
        if function not in _REGISTERED:
            register_jitable(function)
            _REGISTERED.add(function)


def _install_locator(caching) -> None:
    """Put the kernel-code locator first in numba's list: it answers for the files ``compile_kernel`` builds from."""

    class KernelCodeLocator(caching.InTreeCacheLocator):
        def __init__(self, py_func, py_file):
            super().__init__(py_func, py_file)
            self._key, folder = _BUILDS[str(Path(py_file).resolve())]
            if folder is not None:
                self._cache_path = str(folder)

        def get_source_stamp(self):
            return self._key

        def get_disambiguator(self):
            return "kernels"

        @classmethod
        def from_function(cls, py_func, py_file):
            # no check that py_file exists: an FMU's copy stays imported after its host deleted the unpacked files
            if str(Path(py_file).resolve()) not in _BUILDS:
                return None
            self = cls(py_func, py_file)
            try:
                self.ensure_cache_path()
            except OSError:  # the cache folder cannot be made or written: numba builds in memory
                return None
            return self

    if not any(c.__name__ == "KernelCodeLocator" for c in caching.CacheImpl._locator_classes):
        caching.CacheImpl._locator_classes.insert(0, KernelCodeLocator)


def compile_kernel(function, key: str, folder: Path | None = None, kernels=None, special: tuple = ()):
    """numba's build of ``function`` (a kernel, or a function of kernels), cached under ``key``.

    Parameters
    ----------
    function : callable
        What to build; it calls only kernels.
    key : str
        The digest of the code the build depends on (``code_digest``); a cached build of another key is
        rebuilt.
    folder : Path, optional
        Where to cache the build; None: ``__pycache__`` beside ``function``'s file.
    kernels : iterable, optional
        The kernels ``function`` calls; default: all of ``plant.kernel.KERNELS`` but ``special``'s.
    special : tuple
        (kernel, installer) pairs of kernels with a compiled form of their own (orchestrator.engines.jit).
    """
    import numba
    from numba.core import caching

    own = {f for f, _ in special}
    _register(numba, [f for f in (KERNELS if kernels is None else kernels) if f not in own], special)
    _install_locator(caching)
    _BUILDS[str(Path(inspect.getfile(function)).resolve())] = (key, folder)
    try:
        return numba.njit(**JIT_OPTIONS)(function)
    except RuntimeError:  # no cache can be written ("no locator available"): a build in memory only
        return numba.njit(**{**JIT_OPTIONS, "cache": False})(function)


def cached(dispatcher) -> bool:
    """Whether numba's cache holds a build of ``dispatcher`` for its key."""
    try:
        return bool(dispatcher._cache._cache_file._load_index())
    except (AttributeError, OSError, EOFError):
        return False


@functools.lru_cache(maxsize=1)
def compiled_step():
    """numba's build of ``plant.kernels.step`` (one plant step), cached in ``user_cache_dir`` under the code
    of plant/kernels.py: what a plant asked to run compiled calls. Each copy of the package (the project's,
    an FMU's) caches in a folder of its module's name, since a build refers to its module's types."""
    from . import kernels

    key = code_digest([_KERNELS_SOURCE, repr(sorted(JIT_OPTIONS.items()))])
    own = [f for f in KERNELS if f.__module__ == kernels.__name__]
    return compile_kernel(kernels.step, key, user_cache_dir() / kernels.__name__, kernels=own)
