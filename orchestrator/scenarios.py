"""Named runs of the direct simulation."""

from __future__ import annotations

import math

from controller import ControllerParams
from motor import MotorParams

from .direct import Setup
from .disturbance import Pulse


def default() -> Setup:
    """LQR balance (Eq. 4.37) with the DC motor drive in the loop, from (0.5°, 1.0°) at rest,
    pushed at t = 3 s by τd = 5.1 Nm for 100 ms (the push that Fig. 4.30's excursions imply)."""
    return Setup(
        controller=ControllerParams(),
        motor=MotorParams(),
        x0=(math.radians(0.5), math.radians(1.0), 0.0, 0.0),
        disturbance=Pulse(5.1, 3.0, 0.1),
        stop_time=6.0,
    )


SCENARIOS = {"default": default}
