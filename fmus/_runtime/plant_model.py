"""BicycleAcrobot.fmu: plant.BicyclePlant behind the slave interface."""

from __future__ import annotations

from .plant import LIMIT_MODELS, BicyclePlant, PlantParams, Pulse
from .slave import option

_FIELDS = [f[0] for f in PlantParams.field_info()]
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
        limit_model = option(v, "limit_model", LIMIT_MODELS)
        params = PlantParams(**{name: v[name] for name in _FIELDS})
        self.plant = BicyclePlant(params, limit_model, v["max_substep"])
        self.plant.reset(v["theta_b0"], v["theta_p0"], v["omega_b0"], v["omega_p0"])
        self.pulse = Pulse(v["disturbance_magnitude"], v["disturbance_start"], v["disturbance_duration"])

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
