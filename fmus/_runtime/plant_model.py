"""BicycleAcrobot.fmu: plant.BicyclePlant behind the slave interface."""

from __future__ import annotations

from .plant import BicyclePlant
from .plant.fmu_values import from_fmu_values

_OUTPUTS = {
    "theta_b": lambda p: p.x[0],
    "theta_p": lambda p: p.x[1],
    "omega_b": lambda p: p.x[2],
    "omega_p": lambda p: p.x[3],
    "at_limit_b": lambda p: p.at_limit_b,
    "at_limit_p": lambda p: p.at_limit_p,
    "energy": lambda p: p.energy,
}


class Model:
    """Parameters, initial state and push from the FMU's values; outputs are the state after a step.

    The push (disturbance_*) adds to the input tau_d; a step across one of its edges is integrated in
    two pieces, so the push acts over its own interval whatever the host's steps.
    """

    OUTPUTS = ("theta_b", "theta_p", "omega_b", "omega_p", "energy", "at_limit_b", "at_limit_p")

    def __init__(self, v):
        values = from_fmu_values(v)
        self.plant = BicyclePlant(values.params, values.limit_model, values.max_substep)
        self.plant.reset(*values.x0)
        self.pulse = values.push

    def step(self, t, h, v):
        for length, push in self.pulse.pieces(t, h):
            self.plant.step(length, v["tau"], v["tau_d"] + push)

    def output(self, name):
        return _OUTPUTS[name](self.plant)

    def outputs(self):
        """The values of OUTPUTS."""
        p = self.plant
        return (*p.x, p.energy, p.at_limit_b, p.at_limit_p)

    def get_state(self):
        return self.plant.get_state()

    def set_state(self, state):
        self.plant.set_state(state)
