"""BicycleAcrobot.fmu: plant.BicyclePlant behind the slave interface."""

from __future__ import annotations

from .plant import BicyclePlant
from .plant.fmu_values import from_fmu_values


class Model:
    """Parameters, initial state and push from the FMU's values; the outputs are read from the plant
    after a step.

    The push (disturbance_*) adds to the input tau_d; a step across one of its edges is integrated in
    two pieces, so the push acts over its own interval whatever the host's steps.
    """

    def __init__(self, v):
        values = from_fmu_values(v)
        self.plant = BicyclePlant(values.params, values.limit_model, values.max_substep, values.compiled)
        self.plant.reset(*values.x0)
        self.pulse = values.push
        #: logged when initialisation ends
        self.notices = () if self.plant.compiled == values.compiled else (
            "compiled = true, but numba cannot be imported in this Python: the plant steps as Python (the same "
            "numbers, slower)",)

    def step(self, t, h, v):
        for length, push in self.pulse.pieces(t, h):
            self.plant.step(length, v["tau"], v["tau_d"] + push)

    @property
    def source(self):
        """The BicyclePlant the outputs are read from (their ``read`` in fmus/variables.py)."""
        return self.plant

    def get_state(self):
        return self.plant.get_state()

    def set_state(self, state):
        self.plant.set_state(state)
