"""Scenario files: one thesis experiment each, written as what differs from a base (TOML).

A file holds ``title``, ``source`` (thesis section) and ``base``: the scenario it changes, a shipped
name or a ``.toml`` path beside the file; without ``base`` a file is based on ``default``, the root,
which lists every parameter. The other keys update the base's, key by key: ``system`` (``ideal``:
controller → plant; ``motor``: controller → motor drive → plant; ``*_sensors``: the sensors between
plant and controller; ``ideal_actuator``: controller → torque actuator → plant, the actuator at the
drive's step ``rates.motor``), ``stop_time`` [s], ``[rates]`` (each block's communication step and the output
interval, s), ``[plant]``, ``[motor]``, ``[controller]``, ``[sensors]``, ``[actuator]`` (FMU parameter names, SI, or
``*_deg`` for angles; options by name or code) and ``[disturbance]`` (``magnitude`` N m, ``start`` s,
``duration`` s). A file may have only its system's blocks; a base's blocks that the system lacks are
left out. ``title``, ``source`` and ``[regression]`` are the file's own: the band around the reference
trace (``tolerance_deg``), how the run ends (``outcome``, and ``thesis_outcome`` where the thesis's
differs) and ``[regression.numbers]``, the figure's numbers (orchestrator.evaluation.numbers) with the thesis's
value, the value here and a tolerance. docs/scenarios.md describes the format and every key.
"""

from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from controller.fmu_values import GAINS, gain_names
from controller.params import PLANT_MODEL_FIELDS
from plant import BicyclePlant, Pulse

from ..evaluation.numbers import NUMBERS, OUTCOMES, THESIS_OUTCOMES
from ..paths import SCENARIO_DIR
from ..runtypes import Rates, Setup, base_steps, check_push
from .parameters import (
    DISTURBANCE_NAMES,
    actuator_from,
    controller_from,
    did_you_mean,
    motor_from,
    parameters,
    plant_from,
    resolve_name,
    sensors_from,
)


def parse_value(raw: str, text: str) -> Any:
    """A ``--set`` value as in a scenario file: a number (``2``, ``0.5``, ``1e-3``, ``inf``), true/false, or an
    option's name (``lqr``, quoted or not).

    Parameters
    ----------
    raw : str
        The text after ``=``.
    text : str
        The whole assignment, for the message.

    Returns
    -------
    int, float, bool or str
    """
    try:
        return tomllib.loads(f"value = {raw.strip()}")["value"]
    except tomllib.TOMLDecodeError:
        if raw.strip().isidentifier():
            return raw.strip()
        raise ValueError(f"--set {text!r}: value {raw!r} is not a number or true/false") from None


SYSTEMS = {"ideal": ("controller", "plant"), "motor": ("controller", "motor", "plant"),
           "ideal_sensors": ("sensors", "controller", "plant"),
           "motor_sensors": ("sensors", "controller", "motor", "plant"),
           "ideal_actuator": ("controller", "actuator", "plant")}
GAIN_NAMES = {gain: gain_names(gain) for gain in GAINS}
#: How the controller's model of the plant is chosen when the plant changes (``with_controller_model``).
CONTROLLER_MODELS = ("exact", "nominal")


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
    #: The rates that ``with_set`` set (``rates.controller=…``): they stand over a controller FMU's own step.
    rates_set: frozenset = frozenset()
    #: the scenario's file and its bases' files, the file first (empty for a scenario built in memory)
    files: tuple[Path, ...] = ()
    #: exact: the controller's model of the plant follows the plant (but for what the scenario pins);
    #: nominal: it was pinned to the plant as it stood when ``with_controller_model("nominal")`` was applied
    controller_model: str = "exact"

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
            Check the result at once (as ``check``); without it, ``to_setup`` and ``blocks.build``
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
            if instance == "rates":
                new.rates, new.rates_set = _with_rate(new.rates, name, value, text), new.rates_set | {name}
                continue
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

    def with_controller_model(self, model: str) -> "Scenario":
        """A copy whose controller keeps its model of the plant (``nominal``) or follows the plant (``exact``).

        Parameters
        ----------
        model : str
            ``nominal``: the controller's model (``controller.m_b`` … ``gear_ratio``) is pinned to this
            scenario's plant, so that later changes of the plant (``--set plant.m_p``, ``--spread``) leave
            the controller as designed: a fixed controller on a perturbed plant. ``exact``: the scenario as
            it is, its controller's model following the plant but for what the scenario pins (a
            redesign for every changed plant).

        Returns
        -------
        Scenario
            The copy; this scenario is left as it is.

        Raises
        ------
        ValueError
            An unknown model, or ``exact`` on a scenario already made nominal.
        """
        if model not in CONTROLLER_MODELS:
            raise ValueError(f"the controller's model is one of {', '.join(CONTROLLER_MODELS)}, got {model!r}"
                             f"{did_you_mean(str(model), CONTROLLER_MODELS)}")
        if model == "exact" and self.controller_model == "nominal":
            raise ValueError("the controller's model is already pinned to the nominal plant")
        new = copy.deepcopy(self)
        new.controller_model = model
        if model == "nominal":
            for name in PLANT_MODEL_FIELDS:
                new.params["controller"].setdefault(name, self.fmu_parameters("controller").get(
                    name, parameters("plant")[name]["start"]))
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
        plant, limit_model, x0, max_substep, compiled = plant_from(self.params["plant"])
        controller, model = controller_from(self.fmu_parameters("controller"))
        motor = motor_from(self.params["motor"]) if "motor" in self.instances else None
        sensors = sensors_from(self.params["sensors"]) if "sensors" in self.instances else None
        actuator = actuator_from(self.params["actuator"]) if "actuator" in self.instances else None
        return Setup(plant=plant, limit_model=limit_model, controller=controller, controller_model=model,
                     motor=motor, sensors=sensors, actuator=actuator, x0=x0, disturbance=self.disturbance,
                     rates=self.rates, stop_time=self.stop_time, max_substep=max_substep, compiled_plant=compiled)


def _with_rate(rates: Rates, name: str, value, text: str) -> Rates:
    """``rates`` with one communication step (or the output interval) changed [s]; ValueError for an unknown name
    or a value that is not a positive number."""
    known = [f.name for f in fields(Rates)]
    if name not in known:
        raise ValueError(f"--set {text!r}: unknown rate {name!r}; known: {', '.join(known)} (s)")
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 < value < math.inf:
        raise ValueError(f"--set {text!r}: a rate is a positive number of seconds")
    return replace(rates, **{name: float(value)})


def disturbance_field(name: str) -> str:
    """A field of the push (disturbance.Pulse: magnitude N m, start s, duration s); ValueError otherwise."""
    if name not in ("magnitude", "start", "duration"):
        raise ValueError(f"unknown disturbance parameter {name!r}; known: magnitude (N m), start (s), duration (s)")
    return name


def scenario_names() -> list[str]:
    """The names of the shipped scenarios (``acrobike list``), sorted."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def load_scenario(name_or_path: str) -> Scenario:
    """Read a scenario: its file on top of its base's, resolved.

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
        No such scenario, or a file that is not a valid scenario: an unknown key, a block its system
        lacks, a base cycle, a parameter that neither the file nor its bases set.
    """
    path = scenario_path(name_or_path)
    data = scenario_data(path)
    check_complete(path.stem, data)
    scenario = from_dict(path.stem, data)
    scenario.files = base_chain(path)
    return scenario


def file_hashes(scenario: Scenario) -> list[dict[str, str]]:
    """The path and the content's sha256 of the scenario's file and of each of its bases', the file first."""
    import hashlib

    return [{"path": str(path), "sha256": hashlib.sha256(path.read_bytes()).hexdigest()} for path in scenario.files]


def base_chain(path: Path) -> tuple[Path, ...]:
    """A scenario's file and its bases' files, the file first (a valid chain: ``scenario_data`` checked it)."""
    chain = [Path(path).resolve()]
    while True:
        data = tomllib.loads(chain[-1].read_text(encoding="utf-8"))
        base = file_base(chain[-1], data)
        if base is None:
            return tuple(chain)
        chain.append(scenario_path(base, chain[-1].parent).resolve())


#: The scenario every other is based on unless its file names another ``base``; it lists every parameter.
ROOT = "default"
#: A file's own keys, not inherited from its base.
OWN_KEYS = ("title", "source", "regression")
#: The sections that hold parameters of a block; a file may have only its system's.
BLOCKS = ("plant", "motor", "controller", "sensors", "actuator")


def scenario_path(name_or_path: str | Path, folder: Path | None = None) -> Path:
    """The file of a scenario: a shipped name, or a path (relative to ``folder`` when given).

    Parameters
    ----------
    name_or_path : str or Path
        A shipped scenario's name or a ``.toml`` path.
    folder : Path, optional
        The folder a relative path is taken in (the folder of the file that names it as its base).

    Returns
    -------
    Path
        An existing file; ValueError (with the closest shipped name) otherwise.
    """
    path = Path(name_or_path)
    if not path.suffix:
        path = SCENARIO_DIR / f"{name_or_path}.toml"
    elif folder is not None and not path.is_absolute():
        path = folder / path
    if not path.is_file():
        hint = did_you_mean(str(name_or_path), scenario_names()) if not Path(name_or_path).suffix else ""
        raise ValueError(f"unknown scenario {str(name_or_path)!r}{hint}; `acrobike list` shows them")
    return path


def scenario_data(name_or_path: str | Path, seen: tuple[Path, ...] = ()) -> dict[str, Any]:
    """A scenario file's data on top of its base's (parameters under their SI names), without ``base``.

    Parameters
    ----------
    name_or_path : str or Path
        A shipped scenario's name or a ``.toml`` path.
    seen : tuple of Path
        The files that named this one as their base, for a cycle's message.

    Returns
    -------
    dict
        The data as ``from_dict`` takes it: the base's rates, blocks (those of this file's system) and
        push updated key by key with this file's; title, source and regression this file's own.
    """
    path = scenario_path(name_or_path)
    name = path.stem
    if path.resolve() in seen:
        chain = " -> ".join(p.stem for p in (*seen, path.resolve()))
        raise ValueError(f"scenario {seen[0].stem}: its bases form a cycle: {chain}")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: {exc}") from None
    check_keys(name, data)
    base = file_base(path, data)
    parent = scenario_data(scenario_path(base, path.parent), (*seen, path.resolve())) if base else {}
    system = data.get("system", parent.get("system", "ideal"))
    if system not in SYSTEMS:
        raise ValueError(f"scenario {name}: system must be one of {', '.join(SYSTEMS)}, got {system!r}")
    out: dict[str, Any] = {k: copy.deepcopy(v) for k, v in parent.items()
                           if k not in OWN_KEYS and (k not in BLOCKS or k in SYSTEMS[system])}
    for key, value in data.items():
        if key in BLOCKS:
            value = si_block(name, system, key, value)
        if key in BLOCKS or key in ("rates", "disturbance"):
            out[key] = {**out.get(key, {}), **value}
        elif key != "base":
            out[key] = copy.deepcopy(value)
    out["system"] = system
    return out


def file_base(path: Path, data: dict[str, Any]) -> str | None:
    """The base a scenario file names; ``default`` when it names none, None for ``default`` itself.

    Parameters
    ----------
    path : Path
        The file.
    data : dict
        Its parsed TOML.

    Returns
    -------
    str or None
    """
    root = Path(path).resolve() == (SCENARIO_DIR / f"{ROOT}.toml").resolve()
    base = data.get("base", None if root else ROOT)
    if base is not None and not isinstance(base, str):
        raise ValueError(f"scenario {Path(path).stem}: base must be a scenario's name or a .toml path, got {base!r}")
    return base


def check_keys(name: str, data: dict[str, Any]) -> None:
    """Raise ValueError for an unknown top-level key of a scenario file (with the closest known one)."""
    known = ("base", "title", "source", "system", "stop_time", "rates", *BLOCKS, "disturbance", "regression")
    for key in data:
        if key not in known:
            raise ValueError(f"scenario {name}: unknown key {key!r}{did_you_mean(key, known)}")


def si_block(name: str, system: str, block: str, values: Any) -> dict[str, Any]:
    """A file's ``[block]`` section under the SI names, checked; ValueError for a block ``system`` lacks.

    Parameters
    ----------
    name : str
        The scenario, for the messages.
    system : str
        Its system.
    block : str
        plant, motor, controller or sensors.
    values : dict
        The section as written (``*_deg`` names in degrees, options by name or code).

    Returns
    -------
    dict
    """
    if block not in SYSTEMS[system]:
        raise ValueError(f"scenario {name}: a [{block}] section, but system {system!r} has no {block} "
                         f"(its blocks: {', '.join(SYSTEMS[system])})")
    if not isinstance(values, dict):
        raise ValueError(f"scenario {name}: {block} must be a section, got {values!r}")
    out: dict[str, Any] = {}
    for key, value in values.items():
        try:
            si_key, si_value = resolve_name(block, key, value)
        except ValueError as exc:
            raise ValueError(f"scenario {name}: {exc}") from None
        if si_key in out:
            raise ValueError(f"scenario {name}: {block}.{si_key} is given twice (as {si_key} and {si_key}_deg)")
        out[si_key] = si_value
    return out


def required(instance: str) -> list[str]:
    """The parameters of ``instance`` a resolved scenario must set: all but the push (``[disturbance]``),
    the controller's gains (designed unless ``design_*`` is false) and its model of the plant (which
    follows the plant unless pinned)."""
    skip = set(DISTURBANCE_NAMES)
    if instance == "controller":
        skip |= {n for names in GAIN_NAMES.values() for n in names} | set(PLANT_MODEL_FIELDS)
    return [n for n in parameters(instance) if n not in skip]


def check_complete(name: str, data: dict[str, Any]) -> None:
    """Raise ValueError naming the first rate, push field or block parameter that a resolved scenario lacks.

    Parameters
    ----------
    name : str
        The scenario, for the message.
    data : dict
        Its resolved data (``scenario_data``).
    """
    from dataclasses import fields as dataclass_fields

    needed = {"rates": [f.name for f in dataclass_fields(Rates)],
              "disturbance": [f.name for f in dataclass_fields(Pulse)],
              **{block: required(block) for block in SYSTEMS[data["system"]]}}
    if "stop_time" not in data:
        raise ValueError(f"scenario {name}: stop_time is not set by the file or its bases")
    for section, names in needed.items():
        for key in names:
            if key not in data.get(section, {}):
                raise ValueError(f"scenario {name}: {section}.{key} is not set by the file or its bases "
                                 f"(a base that has a [{section}] section lists it)")


def from_dict(name: str, data: dict[str, Any]) -> Scenario:
    """A checked Scenario named ``name`` from a scenario's data without ``base`` (``scenario_data``: a file
    resolved on its bases); ValueError for anything invalid. A parameter it lacks takes the FMU's start value.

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
    check_keys(name, data)
    if "base" in data:
        raise ValueError(f"scenario {name}: from_dict takes resolved data; load_scenario resolves a base")
    system = data.get("system", "ideal")
    if system not in SYSTEMS:
        raise ValueError(f"scenario {name}: system must be one of {', '.join(SYSTEMS)}, got {system!r}")
    params = {instance: si_block(name, system, instance, data.get(instance, {})) for instance in SYSTEMS[system]}
    for block in BLOCKS:
        if block in data and block not in SYSTEMS[system]:
            si_block(name, system, block, data[block])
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
