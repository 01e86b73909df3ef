"""Supervisor.fmu: controller.Supervisor behind the slave interface."""

from __future__ import annotations

from .controller import Supervisor
from .controller.fmu_values import from_fmu_values

_ACTIVE = {f"{prefix}_active_{i}": (prefix, i - 1) for prefix in ("K", "K_pfl") for i in range(1, 5)}


class Model:
    """Samples (theta_b, theta_p, omega_b, omega_p) at n*sample_period and holds tau_ref.

    The LQR gains are designed here, at exitInitializationMode, from the FMU's plant-model
    parameters (scipy's Riccati solver), unless design_K / design_K_pfl are false.
    """

    def __init__(self, v):
        self.sup = Supervisor(*from_fmu_values(v))

    def step(self, t, h, v):
        self.sup.do_step(t, h, (v["theta_b"], v["theta_p"], v["omega_b"], v["omega_p"]))

    @property
    def source(self):
        """The Supervisor the outputs are read from (their ``read`` in fmus/variables.py)."""
        return self.sup

    def output(self, name):
        """A calculated parameter: a gain in use, K_active_i or K_pfl_active_i."""
        prefix, i = _ACTIVE[name]
        return getattr(self.sup, prefix)[i]

    def get_state(self):
        return self.sup.get_state()

    def set_state(self, state):
        self.sup.set_state(state)
