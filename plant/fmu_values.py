"""The plant FMU's parameter values as the Python model takes them.

BicycleAcrobot.fmu (``fmus.variables.plant_spec``) has the PlantParams fields and the limit model, the
RK4 sub-step, whether it steps compiled, the initial state and the push below. ``from_fmu_values`` is the
one mapping from those values to the model, used by the FMU and by the orchestrator's direct simulation
alike.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from .disturbance import Pulse
from .limits import LIMIT_MODELS
from .parameterset import option_name
from .params import PlantParams

#: The initial state (θb, θp, θ̇b, θ̇p) [rad, rad/s].
INITIAL_STATE = ("theta_b0", "theta_p0", "omega_b0", "omega_p0")
#: The push on the bicycle joint: FMU parameter -> Pulse field.
PUSH = {"disturbance_magnitude": "magnitude", "disturbance_start": "start", "disturbance_duration": "duration"}


@dataclass(frozen=True)
class PlantValues:
    """What the plant FMU's parameters set: the physics, the limit model, the initial state, the
    RK4 sub-step, the push and whether the plant steps compiled (plant.compiler)."""

    params: PlantParams
    limit_model: str
    x0: tuple[float, float, float, float]
    max_substep: float
    push: Pulse
    compiled: bool = False


def from_fmu_values(values: Mapping[str, Any]) -> PlantValues:
    """The model of the plant FMU's parameter values.

    Parameters
    ----------
    values : Mapping[str, Any]
        Every parameter of BicycleAcrobot.fmu by name (other names are ignored).

    Returns
    -------
    PlantValues
        ValueError for an unknown limit-model code or a value PlantParams or Pulse refuses.
    """
    physics = PlantParams.from_dict({f[0]: values[f[0]] for f in PlantParams.field_info()})
    return PlantValues(params=physics,
                       limit_model=option_name(LIMIT_MODELS, values["limit_model"], "limit_model"),
                       x0=tuple(float(values[name]) for name in INITIAL_STATE),
                       max_substep=float(values["max_substep"]),
                       push=Pulse(**{field: float(values[name]) for name, field in PUSH.items()}),
                       compiled=bool(values["compiled"]))
