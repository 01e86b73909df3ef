"""The reference of a scenario's sections and keys in docs/scenarios.md, generated from the declarations.

Each block's parameters come from the FMUs' declarations (``orchestrator.config.parameters``: unit, bounds,
start value, description), beside the value of ``default``, the root scenario. `make references`
rewrites the part of docs/scenarios.md between the two markers; a test checks that it is current.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from ..paths import PROJECT_ROOT
from .parameters import DISTURBANCE_NAMES, OPTIONS, parameters
from .scenario import ROOT, SYSTEMS, load_scenario

DOC_PATH = PROJECT_ROOT / "docs" / "scenarios.md"
BEGIN = "<!-- begin generated: make references (orchestrator/config/scenario_reference.py) -->"
END = "<!-- end generated -->"
BLOCK_TITLES = {"plant": "[plant]: the bicycle Acrobot (BicycleAcrobot FMU)",
                "motor": "[motor]: the DC motor drive (DCMotorDrive FMU; systems motor, motor_sensors)",
                "controller": "[controller]: the supervisor and its laws (Supervisor FMU)",
                "sensors": "[sensors]: potentiometer, IMU and rate estimator (Sensors FMU; *_sensors systems)",
                "actuator": "[actuator]: torque response and noise without a drive (TorqueActuator FMU; system "
                            "ideal_actuator, at rates.motor)"}


def shown(value: Any, unit: str | None) -> str:
    """A value as the reference shows it: ``repr``-exact, with degrees beside an angle in rad.

    Parameters
    ----------
    value : Any
        A bound, start or default value.
    unit : str or None
        Its unit.

    Returns
    -------
    str
    """
    if isinstance(value, bool):
        return str(value).lower()
    if value is None:
        return ""
    text = repr(value)
    if unit == "rad" and isinstance(value, float) and math.isfinite(value):
        text += f" ({math.degrees(value):.6g}°)"
    return text


def block_rows(instance: str, default: dict[str, Any]) -> list[str]:
    """The Markdown table rows of one block's parameters.

    Parameters
    ----------
    instance : str
        plant, motor, controller or sensors.
    default : dict
        ``default``'s values of the block (SI); empty for a block it lacks.

    Returns
    -------
    list of str
    """
    rows = ["| key | unit | bounds | start | default | description |", "|---|---|---|---|---|---|"]
    for name, v in parameters(instance).items():
        if instance == "plant" and name in DISTURBANCE_NAMES:
            continue
        key = f"`{name}`" + (f", `{name}_deg`" if v["unit"] == "rad" else "")
        bounds = "true, false" if v["type"] == "Boolean" else f"[{shown(v['min'], None)}, {shown(v['max'], None)}]"
        description = v["description"].replace("|", "\\|")
        if (instance, name) in OPTIONS:
            names = ", ".join(f'`"{k}"` {c}' for k, c in OPTIONS[(instance, name)].items())
            description += f"; by name: {names}"
        theirs = shown(default[name], v["unit"]) if name in default else "—"
        rows.append(f"| {key} | {v['unit'] or ''} | {bounds} | {shown(v['start'], v['unit'])} | {theirs} | "
                    f"{description} |")
    return rows


def generated() -> str:
    """The generated part of docs/scenarios.md, markers included."""
    default = load_scenario(ROOT)
    lines = [BEGIN, ""]
    for instance in ("plant", "motor", "controller", "sensors", "actuator"):
        systems = ", ".join(s for s, blocks in SYSTEMS.items() if instance in blocks)
        lines += [f"### {BLOCK_TITLES[instance]}", "", f"In the systems {systems}.", "",
                  *block_rows(instance, default.fmu_parameters(instance) if instance in default.params else {}),
                  ""]
    lines.append(END)
    return "\n".join(lines)


def updated(text: str) -> str:
    """``text`` (docs/scenarios.md) with its generated part replaced by ``generated()``."""
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return head + generated() + tail


def write_doc(path: Path = DOC_PATH) -> Path:
    """Rewrite the generated part of docs/scenarios.md and return its path."""
    path = Path(path)
    path.write_text(updated(path.read_text(encoding="utf-8")), encoding="utf-8")
    return path
