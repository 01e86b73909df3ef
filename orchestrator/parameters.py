"""The parameters of the three blocks under their FMU variable names, checked and converted.

Each instance of a system (``plant``, ``motor``, ``controller``) has the parameters of its
FMU, declared once in ``fmus.variables`` (type, unit, start, bounds, description, from the
parameter classes' metadata). The same names drive the direct simulation, so a scenario
means the same thing on both paths. Options that the Python classes hold as names are
Integers here, as in the FMUs: ``limit_model`` 0 none, 1 thesis, 2 contact; ``control_mode``
1 current, 2 voltage; ``strategy`` 1 lqr, 2 lai, 3 kobayashi, 4 pfl_pd, 5 pfl_lqr;
``u0_mode`` 0 zero, 1 sat, 2 atan, 3 tanh; ``pfl_inertia`` 1 Eq. 3.19, 2 the listings' J_tot.

The controller carries its own model of the plant (the plant symbols ``m_b`` … ``gear_ratio``).
A scenario sets the plant's physical parameters on both, as the thesis does.
"""

from __future__ import annotations

import math
from functools import cache
from typing import Any

from controller import PLANT_MODEL_FIELDS as MODEL_FIELDS
from controller import PFL_INERTIAS, STRATEGIES, U0_MODES, ControllerParams
from motor import CONTROL_MODES, MotorParams
from plant import LIMIT_MODELS, PlantParams
from plant.parameterset import option_name

INSTANCE_FMUS = {"plant": "BicycleAcrobot", "motor": "DCMotorDrive", "controller": "Supervisor"}
#: the plant FMU's parameters that are not PlantParams fields; the push is the scenario's [disturbance]
DISTURBANCE_NAMES = {f"disturbance_{field}": field for field in ("magnitude", "start", "duration")}
PLANT_EXTRA = ("limit_model", "theta_b0", "theta_p0", "omega_b0", "omega_p0", "max_substep", *DISTURBANCE_NAMES)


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
    """``value`` in the declared type of ``instance.name``, within its bounds; ValueError otherwise."""
    v = parameters(instance)[name]
    what = f"{instance}.{name}"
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
    """(SI parameter name, whether ``name`` is its ``*_deg`` alias); ValueError for an unknown name."""
    table = parameters(instance)
    if name in table:
        return name, False
    base = name[: -len("_deg")]
    if name.endswith("_deg") and base in table and table[base]["unit"] == "rad":
        return base, True
    raise ValueError(f"unknown parameter {instance}.{name}")


def resolve_name(instance: str, name: str, value: Any) -> tuple[str, Any]:
    """Map ``name`` (or its ``*_deg`` alias for an angle) to the SI parameter name and checked value."""
    if instance == "plant" and name in DISTURBANCE_NAMES:
        raise ValueError(f"plant.{name} is the scenario's push: set disturbance.{DISTURBANCE_NAMES[name]}")
    base, in_deg = si_name(instance, name)
    if not in_deg:
        return base, checked_value(instance, base, value)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{instance}.{name} must be a number, got {value!r}")
    return base, checked_value(instance, base, math.radians(value))


def _complete(instance: str, values: dict[str, Any]) -> dict[str, Any]:
    """The start values of the FMU, updated by ``values``."""
    out = {n: v["start"] for n, v in parameters(instance).items()}
    out.update(values)
    return out


def plant_from(values: dict[str, Any]) -> tuple[PlantParams, str, tuple, float]:
    """(PlantParams, limit model name, initial state, max_substep) from plant parameters."""
    v = _complete("plant", values)
    phys = {k: x for k, x in v.items() if k not in PLANT_EXTRA}
    x0 = tuple(float(v[k]) for k in ("theta_b0", "theta_p0", "omega_b0", "omega_p0"))
    limit_model = option_name(LIMIT_MODELS, v["limit_model"], "limit_model")
    return PlantParams.from_dict(phys), limit_model, x0, float(v["max_substep"])


def motor_from(values: dict[str, Any]) -> MotorParams:
    """MotorParams from motor parameters (FMU names and codes)."""
    v = _complete("motor", values)
    v["control_mode"] = option_name(CONTROL_MODES, v["control_mode"], "control_mode")
    return MotorParams.from_dict(v)


def controller_from(values: dict[str, Any]) -> tuple[ControllerParams, PlantParams]:
    """(ControllerParams, the controller's PlantParams model) from controller parameters."""
    v = _complete("controller", values)
    model = PlantParams.from_dict({k: x for k, x in v.items() if k in MODEL_FIELDS})
    args = {k: x for k, x in v.items() if k not in MODEL_FIELDS}
    for prefix in ("K", "K_pfl"):
        gains = tuple(float(args.pop(f"{prefix}_{i}")) for i in range(1, 5))
        args[prefix] = None if args.pop(f"design_{prefix}") else gains
    args["strategy"] = option_name(STRATEGIES, args["strategy"], "strategy")
    args["u0_mode"] = option_name(U0_MODES, args["u0_mode"], "u0_mode")
    args["pfl_inertia"] = option_name(PFL_INERTIAS, args["pfl_inertia"], "pfl_inertia")
    return ControllerParams.from_dict(args), model
