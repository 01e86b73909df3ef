"""Disturbance torque on the bicycle joint: a rectangular push (thesis Sec. 4.3.2)."""

from __future__ import annotations

import math
from dataclasses import dataclass

_TOL = 1e-9


@dataclass(frozen=True)
class Pulse:
    """τd(t) = magnitude for start ≤ t < start + duration, else 0. [N m], [s], [s]"""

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
        if self.duration > 0.0 and self.start - _TOL <= t < self.start + self.duration - _TOL:
            return self.magnitude
        return 0.0
