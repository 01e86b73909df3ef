"""Balance, swing-up and the supervisor of the bicycle Acrobot (thesis ch. 4), and the sensors and
rate estimator it sees the plant through (Sec. 2.2, 3.9.4)."""

from .laws import sat, wrap_angle
from .lqr import design_lqr, pfl_lqr, upright_lqr
from .params import BOOLEAN_FIELDS, PFL_INERTIAS, PLANT_MODEL_FIELDS, STRATEGIES, U0_MODES, ControllerParams
from .sensors import RATE_ESTIMATORS, SensorParams, Sensors
from .supervisor import MODE_BALANCE, MODE_SWING_UP_1, MODE_SWING_UP_2, Supervisor

__all__ = [
    "BOOLEAN_FIELDS",
    "ControllerParams",
    "MODE_BALANCE",
    "MODE_SWING_UP_1",
    "MODE_SWING_UP_2",
    "PFL_INERTIAS",
    "PLANT_MODEL_FIELDS",
    "RATE_ESTIMATORS",
    "STRATEGIES",
    "SensorParams",
    "Sensors",
    "Supervisor",
    "U0_MODES",
    "design_lqr",
    "pfl_lqr",
    "sat",
    "upright_lqr",
    "wrap_angle",
]
