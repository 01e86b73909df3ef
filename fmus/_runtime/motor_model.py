"""DCMotorDrive.fmu: motor.DCMotorDrive behind the slave interface."""

from __future__ import annotations

from .motor import DCMotorDrive
from .motor.fmu_values import from_fmu_values

#: The FMU's calculated parameters: MotorParams properties.
CALCULATED = ("reflected_inertia", "R_a", "phi_m", "k", "K_p", "T_i")
_OUTPUTS = {
    "tau": lambda d: d.tau,
    "i_a": lambda d: d.i_a,
    "v_a": lambda d: d.v_a,
    "omega_m": lambda d: d.omega_m,
}


class Model:
    """Drive reset at the omega_p input's value; outputs are the drive's state after a step."""

    OUTPUTS = ("tau", "i_a", "v_a", "omega_m")

    def __init__(self, v):
        self.drive = DCMotorDrive(from_fmu_values(v))
        self.drive.reset(v["omega_p"])

    def step(self, t, h, v):
        self.drive.step(h, v["tau_ref"], v["omega_p"])

    def output(self, name):
        if name in CALCULATED:
            return getattr(self.drive.params, name)
        return _OUTPUTS[name](self.drive)

    def outputs(self):
        """The values of OUTPUTS."""
        d = self.drive
        return d.tau, d.i_a, d.v_a, d.omega_m

    def get_state(self):
        return self.drive.get_state()

    def set_state(self, state):
        self.drive.set_state(state)
