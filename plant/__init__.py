"""The bicycle with its pendulum as an Acrobot with angular limitation (thesis ch. 3)."""

from .disturbance import Pulse
from .dynamics import Acrobot
from .limits import LIMIT_MODELS
from .linearize import linearize_pfl, linearize_upright, numerical_jacobian
from .params import PlantParams
from .simulator import BicyclePlant

__all__ = [
    "Acrobot",
    "BicyclePlant",
    "LIMIT_MODELS",
    "PlantParams",
    "Pulse",
    "linearize_pfl",
    "linearize_upright",
    "numerical_jacobian",
]
