"""DCMotorDrive.fmu: motor.DCMotorDrive behind the slave interface."""

from __future__ import annotations

import math

from .motor import DCMotorDrive
from .motor.fmu_values import from_fmu_values
from .plant.tolerances import RATIO_TOL, TIME_TOL

#: The FMU's calculated parameters: MotorParams properties.
CALCULATED = ("reflected_inertia", "R_a", "phi_m", "k", "K_p", "T_i")


class Model:
    """Drive reset at the omega_p input's value; the outputs are read from the drive after a step."""

    def __init__(self, v):
        self.drive = DCMotorDrive(from_fmu_values(v))
        self.drive.reset(v["omega_p"])

    def step(self, t, h, v):
        """Advance by h: in the drive's own pieces (pieces), or not at all when h is a rounding residue."""
        for piece in self.pieces(h):
            self.drive.step(piece, v["tau_ref"], v["omega_p"])

    def pieces(self, h):
        """The steps the drive takes for a communication step h: h itself when it is m*T_s or T_s/m
        (within the relative RATIO_TOL); m*T_s and T_s/k when h is their sum (1.5e-4 s = T_s + T_s/2);
        none when h is shorter than TIME_TOL (a host's rounding residue such as 6.45e-13 s: the drive
        holds, its state and outputs do not change); ValueError naming h for any other step."""
        if h < TIME_TOL:
            return ()
        T_s = self.drive.params.T_s
        r = h / T_s
        m = math.floor(r)
        if r > 1.0 and r - m > RATIO_TOL * r:
            k = round(1.0 / (r - m))
            if k >= 2 and abs(m + 1.0 / k - r) <= RATIO_TOL * r:
                return m * T_s, T_s / k
        try:
            self.drive.step_ratio(h)
        except ValueError as exc:
            raise ValueError(f"{exc}, nor a sum m*T_s + T_s/k") from None
        return (h,)

    @property
    def source(self):
        """The DCMotorDrive the outputs are read from (their ``read`` in fmus/variables.py)."""
        return self.drive

    def output(self, name):
        """A calculated parameter (CALCULATED)."""
        return getattr(self.drive.params, name)

    def get_state(self):
        return self.drive.get_state()

    def set_state(self, state):
        self.drive.set_state(state)
