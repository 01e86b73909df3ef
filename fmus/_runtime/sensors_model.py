"""Sensors.fmu: controller.Sensors behind the slave interface."""

from __future__ import annotations

from .controller import Sensors
from .controller.fmu_values import sensor_params_from_fmu_values


class Model:
    """Measures (theta_b, theta_p, omega_b, omega_p) at n*sample_period and holds the measurement."""

    def __init__(self, v):
        self.sensors = Sensors(sensor_params_from_fmu_values(v))

    def step(self, t, h, v):
        self.sensors.do_step(t, h, (v["theta_b"], v["theta_p"], v["omega_b"], v["omega_p"]))

    @property
    def source(self):
        """The Sensors the outputs are read from (their ``read`` in fmus/variables.py)."""
        return self.sensors

    def get_state(self):
        return self.sensors.get_state()

    def set_state(self, state):
        self.sensors.set_state(state)
