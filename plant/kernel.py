"""The mark of a kernel: a plain Python function that the batch engine also compiles.

A kernel uses only what numba compiles (floats, ints, tuples, named tuples, math, loops) and calls
only kernels. The scalar classes, the FMUs and the uncompiled engine call kernels as Python
functions; ``orchestrator.engines.jit`` registers every one of ``KERNELS`` with numba, so that the
compiled engine runs the same source. Nothing here imports numba.
"""

from __future__ import annotations

#: every kernel, in the order the modules define them
KERNELS: list = []


def kernel(function):
    """Register ``function`` as a kernel and return it unchanged."""
    KERNELS.append(function)
    return function
