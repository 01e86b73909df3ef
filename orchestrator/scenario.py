"""Scenario files: one thesis experiment each, every parameter explicit (TOML).

A file holds ``title``, ``source`` (thesis section), ``system`` (``ideal``: controller →
plant; ``motor``: controller → motor drive → plant), ``stop_time`` [s], ``[rates]`` (each
block's communication step and the output interval, s), ``[plant]``, ``[motor]``,
``[controller]`` (FMU parameter names, SI, or ``*_deg`` for angles), ``[disturbance]``
(``magnitude`` N m, ``start`` s, ``duration`` s) and ``[regression]``: the band around the
reference trace (``tolerance_deg``), how the run ends (``outcome``, and ``thesis_outcome``
where the thesis's differs) and ``[regression.numbers]``, the figure's numbers
(orchestrator.numbers) with the thesis's value, the value here and a tolerance.
"""

from __future__ import annotations

import copy
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from controller.fmu_values import GAINS, gain_names
from controller.params import PLANT_MODEL_FIELDS
from plant import BicyclePlant, Pulse

from .direct import Rates, Setup, base_steps, check_push
from .numbers import NUMBERS, OUTCOMES, THESIS_OUTCOMES
from .parameters import (
    DISTURBANCE_NAMES,
    controller_from,
    motor_from,
    plant_from,
    resolve_name,
    sensors_from,
)

SCENARIO_DIR = Path(__file__).parent / "scenarios"


def parse_value(raw: str, text: str) -> Any:
    """A ``--set`` value as in a scenario file: a number (``2``, ``0.5``, ``1e-3``, ``inf``) or true/false.

    Parameters
    ----------
    raw : str
        The text after ``=``.
    text : str
        The whole assignment, for the message.

    Returns
    -------
    int, float or bool
    """
    try:
        return tomllib.loads(f"value = {raw.strip()}")["value"]
    except tomllib.TOMLDecodeError:
        raise ValueError(f"--set {text!r}: value {raw!r} is not a number or true/false") from None


SYSTEMS = {"ideal": ("controller", "plant"), "motor": ("controller", "motor", "plant"),
           "ideal_sensors": ("sensors", "controller", "plant"),
           "motor_sensors": ("sensors", "controller", "motor", "plant")}
GAIN_NAMES = {gain: gain_names(gain) for gain in GAINS}


@dataclass
class Scenario:
    """One experiment: system, parameters per instance (SI), rates, stop time, push and regression data."""

    name: str
    title: str
    source: str
    system: str
    stop_time: float
    rates: Rates
    params: dict[str, dict[str, Any]]
    disturbance: Pulse = field(default_factory=Pulse)
    regression: dict[str, Any] = field(default_factory=dict)

    @property
    def instances(self) -> tuple[str, ...]:
        """The instances of the scenario's system (plant, controller, and motor for the motor system)."""
        return SYSTEMS[self.system]

    def with_set(self, assignments: list[str], check: bool = True) -> "Scenario":
        """A copy with parameter assignments applied.

        Parameters
        ----------
        assignments : list of str
            ``instance.name=value`` (``plant.m_p=5.5``, ``controller.alpha_deg=100``): SI units, or
            degrees for ``*_deg`` names; ``disturbance.magnitude``, ``.start`` and ``.duration`` set the
            push (N m, s).
        check : bool
            Check the result at once (as ``check``); without it, ``to_setup`` and ``direct.build``
            still refuse bad values.

        Returns
        -------
        Scenario
            The changed copy; this scenario is left as it is.

        Raises
        ------
        ValueError
            An unknown name, a value of the wrong type or outside its bounds.
        """
        new = copy.deepcopy(self)
        for text in assignments:
            if "=" not in text or "." not in text.split("=", 1)[0]:
                raise ValueError(f"--set expects instance.name=value, got {text!r}")
            key, raw = text.split("=", 1)
            instance, name = key.split(".", 1)
            value = parse_value(raw, text)
            if instance == "disturbance":
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise ValueError(f"--set {text!r}: the disturbance takes a number")
                new.disturbance = replace(new.disturbance, **{disturbance_field(name): float(value)})
                continue
            if instance not in new.instances:
                raise ValueError(f"unknown instance {instance!r} in --set {text!r}; this system has "
                                 f"{', '.join(new.instances)}, and disturbance")
            si_name, si_value = resolve_name(instance, name, value)
            new.params[instance][si_name] = si_value
        if check:
            new.check()
        return new

    def check(self) -> None:
        """Raise ValueError if a parameter is unknown or out of range, a given gain unused, or a rate
        ratio not an integer."""
        controller = self.params["controller"]
        for prefix, names in GAIN_NAMES.items():
            given = [n for n in names if n in controller]
            if given and controller.get(f"design_{prefix}", True):
                raise ValueError(f"controller.{given[0]} is used only with controller.design_{prefix} = false")
        setup = self.to_setup()
        BicyclePlant(setup.plant, setup.limit_model, setup.max_substep).reset(*setup.x0)  # initial state within limits
        for block in ("plant", "motor", "controller", "output", "sensors"):
            self.rates.ratio(block)
        check_push(self.disturbance, self.rates.plant)
        base_steps(self.stop_time, self.rates.base, "stop_time")

    def fmu_parameters(self, instance: str) -> dict[str, Any]:
        """Start values for one FMU instance; the controller also gets the plant's physics, the plant the push."""
        values = dict(self.params[instance])
        if instance == "plant":
            for name, field_name in DISTURBANCE_NAMES.items():
                values[name] = getattr(self.disturbance, field_name)
        if instance == "controller":
            for name in PLANT_MODEL_FIELDS:
                if name in self.params["plant"] and name not in values:
                    values[name] = self.params["plant"][name]
        return values

    def to_setup(self) -> Setup:
        """The direct simulation's Setup for this scenario."""
        plant, limit_model, x0, max_substep = plant_from(self.params["plant"])
        controller, model = controller_from(self.fmu_parameters("controller"))
        motor = motor_from(self.params["motor"]) if "motor" in self.instances else None
        sensors = sensors_from(self.params["sensors"]) if "sensors" in self.instances else None
        return Setup(plant=plant, limit_model=limit_model, controller=controller, controller_model=model,
                     motor=motor, sensors=sensors, x0=x0, disturbance=self.disturbance, rates=self.rates,
                     stop_time=self.stop_time, max_substep=max_substep)


def disturbance_field(name: str) -> str:
    """A field of the push (disturbance.Pulse: magnitude N m, start s, duration s); ValueError otherwise."""
    if name not in ("magnitude", "start", "duration"):
        raise ValueError(f"unknown disturbance parameter {name!r}; known: magnitude (N m), start (s), duration (s)")
    return name


def scenario_names() -> list[str]:
    """The names of the shipped scenarios (``acrobike list``), sorted."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def load_scenario(name_or_path: str) -> Scenario:
    """Read a scenario.

    Parameters
    ----------
    name_or_path : str
        A shipped scenario's name (``"fig4_04_1khz"``, see ``scenario_names``) or a TOML file's path.

    Returns
    -------
    Scenario
        Its parameters per instance (SI), rates, stop time, push and regression data.

    Raises
    ------
    ValueError
        No such scenario, or a file that is not a valid scenario.
    """
    path = Path(name_or_path)
    if not path.suffix:
        path = SCENARIO_DIR / f"{name_or_path}.toml"
    if not path.is_file():
        raise ValueError(f"unknown scenario {name_or_path!r}; `acrobike list` shows them")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: {exc}") from None
    return from_dict(path.stem, data)


def from_dict(name: str, data: dict[str, Any]) -> Scenario:
    """A checked Scenario named ``name`` from a parsed scenario file; ValueError for anything invalid.

    Parameters
    ----------
    name : str
        The scenario's name.
    data : dict
        The parsed TOML.

    Returns
    -------
    Scenario
    """
    known = {"title", "source", "system", "stop_time", "rates", "plant", "motor", "controller", "sensors",
             "disturbance", "regression"}
    for key in data:
        if key not in known:
            raise ValueError(f"scenario {name}: unknown key {key!r}")
    system = data.get("system", "ideal")
    if system not in SYSTEMS:
        raise ValueError(f"scenario {name}: system must be one of {', '.join(SYSTEMS)}, got {system!r}")
    params: dict[str, dict[str, Any]] = {}
    for instance in SYSTEMS[system]:
        params[instance] = {}
        for key, value in data.get(instance, {}).items():
            si_name, si_value = resolve_name(instance, key, value)
            params[instance][si_name] = si_value
    try:
        rates = Rates(**data.get("rates", {}))
        pulse = Pulse(**data.get("disturbance", {}))
    except TypeError as exc:
        raise ValueError(f"scenario {name}: {exc}") from None
    regression = dict(data.get("regression", {}))
    check_regression(name, regression)
    scenario = Scenario(name=name, title=data.get("title", name), source=data.get("source", ""), system=system,
                        stop_time=float(data.get("stop_time", 5.0)), rates=rates, params=params,
                        disturbance=pulse, regression=regression)
    scenario.check()
    return scenario


def check_regression(name: str, regression: dict[str, Any]) -> None:
    """Raise ValueError for an unknown key, outcome or number, or a number without tolerance or value.

    Parameters
    ----------
    name : str
        The scenario's name, for the message.
    regression : dict
        Its ``[regression]`` table.
    """
    for key in regression:
        if key not in ("tolerance_deg", "outcome", "thesis_outcome", "numbers"):
            raise ValueError(f"scenario {name}: unknown regression key {key!r}")
    for key, allowed in (("outcome", OUTCOMES), ("thesis_outcome", THESIS_OUTCOMES)):
        if key in regression and regression[key] not in allowed:
            raise ValueError(f"scenario {name}: regression.{key} must be one of {', '.join(allowed)}, "
                             f"got {regression[key]!r}")
    for number, spec in regression.get("numbers", {}).items():
        if number not in NUMBERS:
            raise ValueError(f"scenario {name}: unknown number {number!r}; known: {', '.join(NUMBERS)}")
        unknown = set(spec) - {"thesis", "here", "tolerance", "after", "before"}
        if unknown or "tolerance" not in spec or not ({"thesis", "here"} & set(spec)):
            raise ValueError(f"scenario {name}: regression.numbers.{number} needs a tolerance and a thesis or "
                             f"here value (and may have after, before), got {spec!r}")


#: The resolved parameters of every shipped scenario (``make references`` rewrites it; a test compares).
LOCK_PATH = SCENARIO_DIR / "resolved.json"


def resolved(scenario: Scenario) -> dict[str, Any]:
    """Everything a run of ``scenario`` reads, every FMU parameter included, as JSON-ready values.

    Parameters
    ----------
    scenario : Scenario
        A loaded scenario.

    Returns
    -------
    dict
        title, source, system, stop_time, rates, disturbance, the FMU start values of each instance
        (the controller's model of the plant included), the controller's model parameters that the
        scenario pins (the others follow the plant) and the regression data.
    """
    from dataclasses import asdict

    from .parameters import complete

    return {"title": scenario.title, "source": scenario.source, "system": scenario.system,
            "stop_time": scenario.stop_time, "rates": asdict(scenario.rates),
            "disturbance": asdict(scenario.disturbance),
            "params": {i: complete(i, scenario.fmu_parameters(i)) for i in scenario.instances},
            "controller_pins": [n for n in PLANT_MODEL_FIELDS if n in scenario.params["controller"]],
            "regression": scenario.regression}


def lock_text() -> str:
    """The text of LOCK_PATH: the resolved parameters of every shipped scenario, by name (JSON)."""
    import json

    table = {name: resolved(load_scenario(name)) for name in scenario_names()}
    return json.dumps(table, indent=1, ensure_ascii=False) + "\n"


def write_lock(path: Path = LOCK_PATH) -> Path:
    """Write ``lock_text()`` to ``path`` and return the path."""
    path = Path(path)
    path.write_text(lock_text(), encoding="utf-8")
    return path
