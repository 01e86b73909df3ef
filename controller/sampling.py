"""Sampled blocks (the Supervisor, the sensors): the sample instants a step spans, its inputs checked."""

from __future__ import annotations

import math

from plant.kernel import kernel
from plant.tolerances import RATIO_TOL

#: The plant's state as sampled blocks take it.
STATE_NAMES = ("theta_b", "theta_p", "omega_b", "omega_p")
#: The most sample instants one step may span (a host's mistake should not hang it).
MAX_SAMPLES_PER_STEP = 100_000


def check_samples(h: float, n: int, period: float) -> None:
    """ValueError if a step of h [s] spans more than MAX_SAMPLES_PER_STEP (``n``) samples of ``period`` [s]."""
    if n > MAX_SAMPLES_PER_STEP:
        raise ValueError(f"a step of {h!r} s spans {n} samples of {period!r} s; "
                         f"at most {MAX_SAMPLES_PER_STEP} are allowed per step")


def check_step(h: float, period: float) -> None:
    """ValueError if a first step of h [s], from t = 0, would span more than MAX_SAMPLES_PER_STEP samples
    of ``period`` [s]: what ``sample_instants`` would refuse, checked before a run."""
    check_samples(h, math.ceil(h / period - RATIO_TOL), period)


@kernel
def sample_range(period, t, h, n_next):
    """(the first index n ≥ n_next with n·period ≥ t, the first at or after t + h): the samples of a step."""
    return max(n_next, math.ceil(t / period - RATIO_TOL)), math.ceil((t + h) / period - RATIO_TOL)


def sample_instants(t: float, h: float, period: float, n_next: int, x) -> range:
    """The sample indices n ≥ n_next with n·period in [t, t + h).

    Parameters
    ----------
    t, h : float
        Start and length of the step [s]; ValueError unless h > 0.
    period : float
        The sample period [s].
    n_next : int
        The first index not sampled yet.
    x : sequence of float
        The inputs held over the step (θb, θp, θ̇b, θ̇p); ValueError if one is not finite.

    Returns
    -------
    range
        Its ``stop`` is the first index at or after t + h, the next ``n_next``; ValueError if it holds
        more than MAX_SAMPLES_PER_STEP.
    """
    if not (math.isfinite(h) and h > 0.0):
        raise ValueError(f"step size h must be > 0 s, got {h!r}")
    for name, v in zip(STATE_NAMES, x, strict=True):
        if not math.isfinite(v):
            raise ValueError(f"input {name} must be finite, got {v!r}")
    instants = range(*sample_range(period, t, h, n_next))
    check_samples(h, len(instants), period)
    return instants
