"""The parameters of the three blocks under their FMU variable names, and their conversion.

Each instance of a system (``plant``, ``motor``, ``controller``) has the parameters of its
FMU. The same names drive the direct simulation, so a scenario means the same thing on
both paths. Options that the Python classes hold as names are Integers here, as in the
FMUs: ``limit_model`` 0 none, 1 thesis, 2 contact; ``control_mode`` 1 current, 2 voltage;
``strategy`` 1 lqr, 2 lai, 3 kobayashi, 4 pfl_pd, 5 pfl_lqr; ``u0_mode`` 0 zero, 1 sat, 2 atan.

The controller carries its own model of the plant (the plant symbols ``m_b`` … ``hyst_off``).
A scenario sets the plant's physical parameters on both, as the thesis does.
"""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Any

from controller import PLANT_MODEL_FIELDS as MODEL_FIELDS
from controller import STRATEGIES, U0_MODES, ControllerParams
from motor import CONTROL_MODES as _MOTOR_MODES
from motor import MotorParams
from plant import LIMIT_MODELS, PlantParams

CONTROL_MODES = {name: i + 1 for i, name in enumerate(_MOTOR_MODES)}  # codes as in DCMotorDrive.fmu

_PLANT_FIELDS = [f for f in fields(PlantParams)]
_MOTOR_FIELDS = [f for f in fields(MotorParams) if f.name not in ("reflect_rotor_inertia",)]
#: the FMU gets the gains as parameters K_1..K_4, K_pfl_1..K_pfl_4 instead of the design weights
_CTRL_FIELDS = [f for f in fields(ControllerParams) if f.name not in ("K", "K_pfl", "lqr_q", "lqr_r", "pfl_lqr_q", "pfl_lqr_r")]

PLANT_EXTRA = {
    "limit_model": (1, "", "angular limit model: 0 none, 1 thesis, 2 contact"),
    "theta_b0": (0.0, "rad", "initial bicycle tilt"),
    "theta_p0": (0.0, "rad", "initial pendulum angle relative to the frame"),
    "omega_b0": (0.0, "rad/s", "initial bicycle rate"),
    "omega_p0": (0.0, "rad/s", "initial pendulum rate"),
    "max_substep": (1e-4, "s", "longest internal RK4 step"),
}


def _unit(f) -> str:
    return f.metadata.get("unit", "")


def parameter_table(instance: str) -> dict[str, tuple[Any, str, str]]:
    """name -> (default, unit, description) of one instance's parameters."""
    if instance == "plant":
        table = {f.name: (f.default, _unit(f), f.metadata["description"]) for f in _PLANT_FIELDS}
        table.update(PLANT_EXTRA)
        return table
    if instance == "motor":
        defaults = MotorParams()
        table = {f.name: (getattr(defaults, f.name), _unit(f), f.metadata["description"]) for f in _MOTOR_FIELDS}
        table["control_mode"] = (1, "", "1 current control, 2 open-loop voltage (Eq. 2.19)")
        table["feed_forward"] = (True, "", "feed-forward of the induced voltage")
        return table
    if instance == "controller":
        table = {f.name: (f.default, _unit(f), f.metadata["description"]) for f in _CTRL_FIELDS}
        table["strategy"] = (STRATEGIES["pfl_pd"], "", "1 lqr, 2 lai, 3 kobayashi, 4 pfl_pd, 5 pfl_lqr")
        table["u0_mode"] = (U0_MODES["zero"], "", "0 zero, 1 sat (Eq. 4.48), 2 atan (Eq. 4.50)")
        for i in range(1, 5):
            table[f"K_{i}"] = (None, "", f"LQR gain on state {i}; None: designed from the model")
            table[f"K_pfl_{i}"] = (None, "", f"PFL-LQR gain on state {i}; None: designed from the model")
        for f in _PLANT_FIELDS:
            if f.name in MODEL_FIELDS:
                table[f.name] = (f.default, _unit(f), "controller's model: " + f.metadata["description"])
        return table
    raise ValueError(f"unknown instance {instance!r}; known: plant, motor, controller")


def resolve_name(instance: str, name: str, value: float) -> tuple[str, Any]:
    """Map ``name`` (or its ``*_deg`` alias for an angle) to the SI parameter name and value."""
    table = parameter_table(instance)
    if name in table:
        return name, value
    if name.endswith("_deg"):
        base = name[: -len("_deg")]
        if base in table and table[base][1] == "rad":
            return base, math.radians(float(value))
    raise ValueError(f"unknown parameter {instance}.{name}")


def _by_code(codes: dict[str, int], value: Any, what: str) -> str:
    for name, code in codes.items():
        if value == code or value == name:
            return name
    raise ValueError(f"{what} must be one of {sorted(codes.values())} ({', '.join(codes)}), got {value!r}")


def plant_from(values: dict[str, Any]) -> tuple[PlantParams, str, tuple, float]:
    """(PlantParams, limit model name, initial state, max_substep) from plant parameters."""
    phys = {k: v for k, v in values.items() if k not in PLANT_EXTRA}
    limit_model = _by_code(LIMIT_MODELS, values.get("limit_model", 1), "plant.limit_model")
    x0 = tuple(float(values.get(k, 0.0)) for k in ("theta_b0", "theta_p0", "omega_b0", "omega_p0"))
    return PlantParams.from_dict(phys), limit_model, x0, float(values.get("max_substep", 1e-4))


def motor_from(values: dict[str, Any]) -> MotorParams:
    v = dict(values)
    if "control_mode" in v:
        v["control_mode"] = _by_code(CONTROL_MODES, v["control_mode"], "motor.control_mode")
    if "feed_forward" in v:
        v["feed_forward"] = bool(v["feed_forward"])
    return MotorParams.from_dict(v)


def controller_from(values: dict[str, Any]) -> tuple[ControllerParams, PlantParams]:
    """(ControllerParams, the controller's PlantParams model) from controller parameters."""
    v = {k: x for k, x in values.items() if k not in MODEL_FIELDS}
    model = PlantParams.from_dict({k: x for k, x in values.items() if k in MODEL_FIELDS})
    for field_name, prefix in (("K", "K_"), ("K_pfl", "K_pfl_")):
        gains = [v.pop(f"{prefix}{i}", None) for i in range(1, 5)]
        if any(g is not None for g in gains):
            if any(g is None for g in gains):
                raise ValueError(f"controller.{prefix}1 … {prefix}4 must be given together")
            v[field_name] = tuple(float(g) for g in gains)
    if "strategy" in v:
        v["strategy"] = _by_code(STRATEGIES, v["strategy"], "controller.strategy")
    if "u0_mode" in v:
        v["u0_mode"] = _by_code(U0_MODES, v["u0_mode"], "controller.u0_mode")
    return ControllerParams.from_dict(v), model
