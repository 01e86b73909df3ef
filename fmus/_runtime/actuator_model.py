"""TorqueActuator.fmu: motor.TorqueActuator behind the slave interface."""

from __future__ import annotations

from .motor.actuator import TorqueActuator
from .motor.actuator import from_fmu_values as actuator_from_fmu_values


class Model:
    """The lag and the noise of tau_ref, one communication step at a time; tau is read after a step."""

    def __init__(self, v):
        self.actuator = TorqueActuator(actuator_from_fmu_values(v))

    def step(self, t, h, v):
        self.actuator.step(t, h, v["tau_ref"])

    @property
    def source(self):
        """The TorqueActuator the outputs are read from (their ``read`` in fmus/variables.py)."""
        return self.actuator

    def get_state(self):
        return self.actuator.get_state()

    def set_state(self, state):
        self.actuator.set_state(state)
