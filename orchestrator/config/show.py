"""``acrobike show``: every resolved value of a scenario, what differs from ``default``, and its LQR designs."""

from __future__ import annotations

import dataclasses
from typing import Any

from controller.params import PLANT_MODEL_FIELDS

from .design import lqr_designs, pole_text
from .parameters import DISTURBANCE_NAMES, OPTIONS, parameters
from .scenario import GAIN_NAMES, ROOT, Scenario, load_scenario
from .scenario_reference import shown

UNITS = {"magnitude": "N.m", "start": "s", "duration": "s"}


def value_text(instance: str, name: str, value: Any) -> str:
    """A parameter's value with its unit, an option with its name (``4 (pfl_pd)``).

    Parameters
    ----------
    instance : str
        plant, motor, controller or sensors.
    name : str
        The parameter.
    value : Any
        Its SI value.

    Returns
    -------
    str
    """
    unit = parameters(instance)[name]["unit"]
    text = shown(value, unit)
    labels = {c: k for k, c in OPTIONS.get((instance, name), {}).items()}
    if value in labels and not isinstance(value, bool):
        text += f" ({labels[value]})"
    return f"{text} {unit}" if unit and unit != "1" and unit != "rad" else text


def parameter_line(scenario: Scenario, default: Scenario, instance: str, name: str) -> str:
    """One parameter's line: value and unit, ``*`` and default's value where they differ, bounds, description."""
    v = parameters(instance)[name]
    value = scenario.fmu_parameters(instance).get(name, v["start"])
    line = f"  {name} = {value_text(instance, name, value)}"
    if instance in default.params:
        theirs = default.fmu_parameters(instance).get(name, v["start"])
        if type(theirs) is not type(value) or theirs != value:
            line = "*" + line[1:] + f"  (default: {value_text(instance, name, theirs)})"
    if instance == "controller" and name in PLANT_MODEL_FIELDS:
        pinned = name in scenario.params["controller"]
        line += "  [the controller's model: " + ("pinned]" if pinned else f"follows plant.{name}]")
    bounds = "" if v["type"] == "Boolean" else f"  [{v['min']!r}, {v['max']!r}]"
    return f"{line}{bounds}  {v['description']}"


def listed(scenario: Scenario, instance: str) -> list[str]:
    """The parameters ``show`` lists for an instance: all but the push and the designed gains."""
    skip = set(DISTURBANCE_NAMES) if instance == "plant" else set()
    if instance == "controller":
        controller = scenario.params["controller"]
        for prefix, names in GAIN_NAMES.items():
            if controller.get(f"design_{prefix}", True):
                skip |= set(names)
    return [n for n in parameters(instance) if n not in skip]


def design_lines(scenario: Scenario) -> list[str]:
    """The LQR and PFL-LQR gains and closed-loop poles."""
    lines = []
    for name, design in lqr_designs(scenario).items():
        how = "designed on the controller's model" if design["designed"] else "given"
        gains = ", ".join(f"{k:.6g}" for k in design["K"])
        poles = ", ".join(pole_text(p) for p in design["poles"])
        lines.append(f"{name}: K = [{gains}] ({how}); closed-loop poles in {design['domain']}: {poles}")
    return lines


def show_lines(scenario: Scenario) -> list[str]:
    """What ``acrobike show`` prints for a scenario (after its ``--set``).

    Parameters
    ----------
    scenario : Scenario
        The scenario to show, its ``--set`` applied.

    Returns
    -------
    list of str
    """
    default = load_scenario(ROOT)
    chain = " -> ".join(str(p) for p in scenario.files)
    lines = [f"{scenario.name}: {scenario.title}", f"source: {scenario.source}", f"files: {chain}",
             f"system: {scenario.system} ({', '.join(scenario.instances)}); stop_time = {scenario.stop_time!r} s; "
             f"controller's model: {scenario.controller_model}",
             "rates [s]: " + ", ".join(f"{k} = {v!r}" for k, v in dataclasses.asdict(scenario.rates).items()),
             "disturbance: " + ", ".join(f"{k} = {v!r} {UNITS[k]}"
                                         for k, v in dataclasses.asdict(scenario.disturbance).items())]
    differ = 0
    for instance in scenario.instances:
        lines.append(f"[{instance}]")
        for name in listed(scenario, instance):
            line = parameter_line(scenario, default, instance, name)
            differ += line.startswith("*")
            lines.append(line)
    lines.append(f"{differ} parameter(s) marked * differ from {ROOT}")
    return lines + design_lines(scenario)
