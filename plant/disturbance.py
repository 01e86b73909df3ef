"""Disturbance torque on the bicycle joint: a rectangular push (thesis Sec. 4.3.2)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .tolerances import TIME_TOL


@dataclass(frozen=True)
class Pulse:
    """τd(t) = magnitude for start ≤ t < start + duration, else 0.

    Parameters
    ----------
    magnitude : float
        Torque on the bicycle's ground joint during the push [N m].
    start : float
        Time the push begins [s], ≥ 0.
    duration : float
        Length of the push [s], ≥ 0; 0 means no push.
    """

    magnitude: float = 0.0
    start: float = 0.0
    duration: float = 0.0

    def __post_init__(self) -> None:
        for name in ("magnitude", "start", "duration"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"disturbance {name} must be finite, got {getattr(self, name)!r}")
        if self.duration < 0.0 or self.start < 0.0:
            raise ValueError(f"disturbance start and duration must be >= 0, got {self.start!r}, {self.duration!r}")

    def __call__(self, t: float) -> float:
        """τd at time t [N m]."""
        if self.duration > 0.0 and self.start - TIME_TOL <= t < self.start + self.duration - TIME_TOL:
            return self.magnitude
        return 0.0

    def pieces(self, t: float, h: float) -> list[tuple[float, float]]:
        """[(length, torque)] covering the step [t, t + h): an edge inside the step splits it, so the
        push acts from its start to its end whatever the step; one piece (h, τd(t)) otherwise.

        Parameters
        ----------
        t : float
            Start of the step [s].
        h : float
            Its length [s].

        Returns
        -------
        list of tuple
            (length [s], τd [N m]) of each piece, in order.
        """
        if self.duration <= 0.0:
            return [(h, 0.0)]
        cuts = [e for e in (self.start, self.start + self.duration) if t + TIME_TOL < e < t + h - TIME_TOL]
        if not cuts:
            return [(h, self(t))]
        bounds = [t, *cuts, t + h]
        return [(b - a, self(a)) for a, b in zip(bounds, bounds[1:], strict=False)]
