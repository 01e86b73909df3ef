"""DC motor, converter and current controller of the pendulum actuator (thesis Sec. 2.4-2.5)."""

from .discretize import converter_armature_transition
from .drive import DCMotorDrive, DriveOutputs
from .params import CONTROL_MODES, MotorParams

__all__ = [
    "CONTROL_MODES",
    "DCMotorDrive",
    "DriveOutputs",
    "MotorParams",
    "converter_armature_transition",
]
