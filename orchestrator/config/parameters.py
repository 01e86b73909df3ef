"""The parameters of the blocks under their FMU variable names, checked and converted.

Each instance of a system (``plant``, ``motor``, ``controller``, ``sensors``, ``actuator``) has the parameters of its
FMU, declared once in ``fmus.variables`` (type, unit, start, bounds, description, from the
parameter classes' metadata). The same names drive the direct simulation, so a scenario
means the same thing on both paths. Options that the Python classes hold as names are
Integers here, as in the FMUs: ``limit_model`` 0 none, 1 thesis, 2 contact; ``control_mode``
1 current, 2 voltage; ``strategy`` 1 lqr, 2 lai, 3 kobayashi, 4 pfl_pd, 5 pfl_lqr, 6 learned_throw, 7 optimal_tracking
(a scenario and ``--set`` may give them by name);
``u0_mode`` 0 zero, 1 sat, 2 atan, 3 tanh; ``pfl_inertia`` 1 Eq. 3.19, 2 the listings' J_tot.

The controller carries its own model of the plant (the plant symbols ``m_b`` … ``gear_ratio``).
A scenario sets the plant's physical parameters on both, as the thesis does.
"""

from __future__ import annotations

import difflib
import math
from functools import cache
from typing import Any

from controller import ControllerParams, SensorParams
from controller.fmu_values import OPTIONS as CONTROLLER_OPTIONS
from controller.fmu_values import from_fmu_values as controller_values
from controller.fmu_values import sensor_params_from_fmu_values as sensor_values
from controller.sensors import RATE_ESTIMATORS
from motor import MotorParams
from motor.actuator import ActuatorParams
from motor.actuator import from_fmu_values as actuator_values
from motor.fmu_values import from_fmu_values as motor_values
from motor.params import CONTROL_MODES
from plant import LIMIT_MODELS, PlantParams
from plant.fmu_values import PUSH
from plant.fmu_values import from_fmu_values as plant_values

INSTANCE_FMUS = {"plant": "BicycleAcrobot", "motor": "DCMotorDrive", "controller": "Supervisor", "sensors": "Sensors",
                 "actuator": "TorqueActuator"}
#: the plant FMU's push parameters -> Pulse fields; a scenario sets them in its [disturbance]
DISTURBANCE_NAMES = PUSH
#: (instance, name) -> {option name: Integer code} of the parameters that a scenario may give by name
OPTIONS = {("plant", "limit_model"): LIMIT_MODELS, ("motor", "control_mode"): CONTROL_MODES,
           ("sensors", "rate_estimator"): RATE_ESTIMATORS,
           **{("controller", name): table for name, table in CONTROLLER_OPTIONS.items()}}


@cache
def parameters(instance: str) -> dict[str, dict]:
    """name -> FMU variable (type, unit, start, min, max, description) of one instance's parameters."""
    from fmus.variables import all_specs

    if instance not in INSTANCE_FMUS:
        raise ValueError(f"unknown instance {instance!r}; known: {', '.join(INSTANCE_FMUS)}")
    spec = all_specs()[INSTANCE_FMUS[instance]]
    return {v["name"]: v for v in spec.variables if v["causality"] == "parameter"}


def parameter_table(instance: str) -> dict[str, tuple[Any, str, str]]:
    """name -> (default, unit, description) of one instance's parameters."""
    return {n: (v["start"], v["unit"] or "", v["description"]) for n, v in parameters(instance).items()}


def checked_value(instance: str, name: str, value: Any) -> Any:
    """``value`` in the declared type of ``instance.name``, within its bounds; ValueError otherwise.

    Parameters
    ----------
    instance : str
        plant, motor, controller or sensors.
    name : str
        An FMU parameter of that instance.
    value : Any
        A number or a bool.

    Returns
    -------
    Any
        The value as the FMU declares it: bool, int or float.
    """
    v = parameters(instance)[name]
    what = f"{instance}.{name}"
    if isinstance(value, str):
        value = option_code(instance, name, value)
    if v["type"] == "Boolean":
        if isinstance(value, bool):
            return value
        if value in (0, 1):
            return bool(value)
        raise ValueError(f"{what} must be true or false, got {value!r}")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{what} must be a number, got {value!r}")
    lo, hi = v["min"], v["max"]
    if v["type"] == "Integer":
        if not (math.isfinite(value) and value == int(value)):
            raise ValueError(f"{what} must be an integer in [{lo}, {hi}], got {value!r}")
        value = int(value)
    else:
        value = float(value)
    if not lo <= value <= hi:
        unit = f" {v['unit']}" if v["unit"] and v["unit"] != "1" else ""
        raise ValueError(f"{what} = {value!r}{unit} is outside its bounds [{lo!r}, {hi!r}]")
    return value


def si_name(instance: str, name: str) -> tuple[str, bool]:
    """(SI parameter name, whether ``name`` is its ``*_deg`` alias); ValueError for an unknown name.

    Parameters
    ----------
    instance : str
        plant, motor, controller or sensors.
    name : str
        A parameter, or ``*_deg`` for an angle.

    Returns
    -------
    tuple
    """
    table = parameters(instance)
    if name in table:
        return name, False
    base = name[: -len("_deg")]
    if name.endswith("_deg") and base in table and table[base]["unit"] == "rad":
        return base, True
    raise ValueError(f"unknown parameter {instance}.{name}{did_you_mean(name, aliases(instance), instance + '.')}")


def aliases(instance: str) -> list[str]:
    """The names a scenario may give for ``instance``: its parameters and the ``*_deg`` of its angles."""
    table = parameters(instance)
    return [*table, *(f"{n}_deg" for n, v in table.items() if v["unit"] == "rad")]


def did_you_mean(name: str, known, prefix: str = "") -> str:
    """``"; did you mean `PREFIXclosest`?"`` for the known name closest to ``name`` (difflib), or ``""``.

    Parameters
    ----------
    name : str
        The unknown name.
    known : iterable of str
        The names it may have meant.
    prefix : str
        Put before the suggestion (``"plant."``).

    Returns
    -------
    str
    """
    close = difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)
    return f"; did you mean `{prefix}{close[0]}`?" if close else ""


def option_code(instance: str, name: str, label: str) -> int:
    """The Integer code of option ``label`` of ``instance.name`` (``strategy = "lqr"`` -> 1); ValueError otherwise.

    Parameters
    ----------
    instance : str
        plant, motor, controller or sensors.
    name : str
        The Integer parameter.
    label : str
        An option's name.

    Returns
    -------
    int
    """
    table = OPTIONS.get((instance, name))
    if table is None:
        raise ValueError(f"{instance}.{name} must be a number, got {label!r}")
    if label not in table:
        choices = ", ".join(f"{k} ({c})" for k, c in table.items())
        raise ValueError(f"{instance}.{name} = {label!r} is not an option{did_you_mean(label, table)}; "
                         f"options: {choices}")
    return table[label]


def resolve_name(instance: str, name: str, value: Any) -> tuple[str, Any]:
    """Map ``name`` (or its ``*_deg`` alias for an angle) to the SI parameter name and checked value.

    Parameters
    ----------
    instance : str
        plant, motor, controller or sensors.
    name : str
        An FMU parameter, or ``*_deg`` for an angle in degrees.
    value : Any
        Its value (degrees for ``*_deg``).

    Returns
    -------
    tuple
        (the SI name, the checked SI value); ValueError for an unknown name, a wrong type, a value out
        of bounds or the push (which is ``disturbance.*``).
    """
    if instance == "plant" and name in DISTURBANCE_NAMES:
        raise ValueError(f"plant.{name} is the scenario's push: set disturbance.{DISTURBANCE_NAMES[name]}")
    base, in_deg = si_name(instance, name)
    if not in_deg:
        return base, checked_value(instance, base, value)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{instance}.{name} must be a number, got {value!r}")
    return base, checked_value(instance, base, math.radians(value))


def complete(instance: str, values: dict[str, Any]) -> dict[str, Any]:
    """The start values of the FMU, updated by ``values``."""
    out = {n: v["start"] for n, v in parameters(instance).items()}
    out.update(values)
    return out


def plant_from(values: dict[str, Any]) -> tuple[PlantParams, str, tuple, float, bool]:
    """(PlantParams, limit model name, initial state, max_substep, compiled) from plant parameters
    (``plant.fmu_values``, the FMU's own mapping)."""
    plant = plant_values(complete("plant", values))
    return plant.params, plant.limit_model, plant.x0, plant.max_substep, plant.compiled


def motor_from(values: dict[str, Any]) -> MotorParams:
    """MotorParams from motor parameters (``motor.fmu_values``, the FMU's own mapping)."""
    return motor_values(complete("motor", values))


def controller_from(values: dict[str, Any]) -> tuple[ControllerParams, PlantParams]:
    """(ControllerParams, the controller's PlantParams model) from controller parameters
    (``controller.fmu_values``, the FMU's own mapping)."""
    return controller_values(complete("controller", values))


def sensors_from(values: dict[str, Any]) -> SensorParams:
    """SensorParams from sensors parameters (``controller.fmu_values``, the FMU's own mapping)."""
    return sensor_values(complete("sensors", values))


def actuator_from(values: dict[str, Any]) -> ActuatorParams:
    """ActuatorParams from actuator parameters (``motor.fmu_values``, the FMU's own mapping)."""
    return actuator_values(complete("actuator", values))
