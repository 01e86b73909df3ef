"""A controller from outside the project in place of the Supervisor: an FMI 2.0 co-simulation FMU, or a Python
class.

The loop's controller interface (the Supervisor's, docs/fmus.md):

- inputs ``theta_b``, ``theta_p`` [rad], ``omega_b``, ``omega_p`` [rad/s], required: what the plant (or the
  sensors) measure; ``i_a`` [A] (the drive's armature current) and ``tau`` [N m] (the torque the drive
  applies), optional, in a system with the drive;
- output ``tau_ref`` [N m], required: the torque asked of the drive (the plant's torque with an ideal
  actuator); ``mode`` (Integer), optional, recorded as the run's mode;
- parameters: any of ``CONTROLLER_PARAMETERS`` the FMU declares is set from the scenario (the controller's
  model of the plant and its sample period); the others keep their start values;
- its communication step: ``--set rates.controller=…`` when given, else the FMU's DefaultExperiment
  stepSize, else the scenario's.

A Python controller is a class with ``reset(params)`` (``params``: ``controller_parameters``, a dict of
floats) and ``step(t, measurements) -> tau_ref`` (``measurements``: a dict with the four angles and rates
and, with the drive, ``i_a`` and ``tau``), called once per sample period; an attribute ``mode`` (int), if it
has one, is recorded. ``load_python_controller("file.py:Class")`` or ``("package.module:Class")`` loads one.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import math
import sys
from dataclasses import dataclass
from pathlib import Path

from controller.sampling import sample_range

from .paths import TEMPLATE_DIR

#: The controller's inputs the loop provides: name -> unit, in the order the FMU is connected.
STATE_INPUTS = {"theta_b": "rad", "theta_p": "rad", "omega_b": "rad/s", "omega_p": "rad/s"}
#: Inputs the loop provides when the system has the drive: name -> (unit, the drive's output).
DRIVE_INPUTS = {"i_a": ("A", "i_a"), "tau": ("N.m", "tau")}
#: The output the loop needs, and the one it records when the FMU has it.
TORQUE_OUTPUT, MODE_OUTPUT = "tau_ref", "mode"
#: Spellings of the same unit (the FMI unit names are free text).
UNIT_SPELLINGS = {"N.m": {"N.m", "N*m", "Nm", "N m", "N·m", "m.N"}, "rad/s": {"rad/s", "rad.s-1", "1/s"},
                  "rad": {"rad"}, "A": {"A"}}


def is_fmu(controller) -> bool:
    """Whether a user's controller is an FMU (a path ending in .fmu) rather than a Python controller."""
    return isinstance(controller, (str, Path)) and str(controller).endswith(".fmu")


class ControllerInterfaceError(ValueError):
    """The controller does not fit the loop: one line per mismatch."""


@dataclass(frozen=True)
class ControllerFmu:
    """A user's controller FMU that fits the loop.

    Attributes
    ----------
    path : Path
        The .fmu file.
    model_name : str
        Its modelName.
    inputs : tuple of str
        The inputs the loop connects (the state's four, then those of ``DRIVE_INPUTS`` it has).
    has_mode : bool
        It has the Integer output ``mode``.
    parameters : tuple of str
        The ``CONTROLLER_PARAMETERS`` names it declares as Real parameters.
    step : float or None
        Its DefaultExperiment stepSize [s], if it gives one.
    """

    path: Path
    model_name: str
    inputs: tuple[str, ...]
    has_mode: bool
    parameters: tuple[str, ...]
    step: float | None


def controller_parameter_names() -> tuple[str, ...]:
    """The names ``controller_parameters`` gives: the plant model's fields (SI) and ``sample_period`` [s]."""
    from plant.params import PlantParams

    return (*(f.name for f in dataclasses.fields(PlantParams)), "sample_period")


def controller_parameters(setup) -> dict[str, float]:
    """What a user's controller is told of the run: the controller's model of the plant (``Setup.controller_model``,
    or the plant), every field in SI units, and the controller's sample period [s].

    Parameters
    ----------
    setup : orchestrator.runtypes.Setup

    Returns
    -------
    dict of str to float
    """
    model = setup.controller_model or setup.plant
    values = {f.name: float(getattr(model, f.name)) for f in dataclasses.fields(model)}
    values["sample_period"] = float(setup.rates.controller)
    return values


def _unit(variable) -> str | None:
    if variable.unit:
        return variable.unit
    declared = variable.declaredType
    return declared.unit if declared is not None and declared.unit else None


def _same_unit(declared: str | None, expected: str) -> bool:
    return declared is None or declared in UNIT_SPELLINGS.get(expected, {expected})


def check_controller_fmu(path, with_drive: bool) -> ControllerFmu:
    """Read a controller FMU's model description and check that it fits the loop, before anything runs.

    Parameters
    ----------
    path : str or Path
        The .fmu file.
    with_drive : bool
        The system has the drive, so that the inputs ``i_a`` and ``tau`` can be connected.

    Returns
    -------
    ControllerFmu

    Raises
    ------
    ControllerInterfaceError
        Every mismatch, one line each: a missing file or model description, not FMI 2.0 co-simulation, a
        missing input or output, the wrong causality, type or unit, an input the loop cannot connect; when the
        interface fits, each problem fmpy's validation finds in the model description.
    """
    path = Path(path)
    md = _model_description(path)
    problems, inputs = _interface_problems(md, with_drive)
    mode = next((v for v in md.modelVariables if v.name == MODE_OUTPUT), None)
    has_mode = mode is not None and mode.causality == "output" and mode.type == "Integer"
    known = set(controller_parameter_names())
    parameters = tuple(v.name for v in md.modelVariables
                       if v.causality == "parameter" and v.name in known and v.type == "Real")
    if not problems:
        problems = _validation_problems(path)
    if problems:
        raise ControllerInterfaceError("\n".join(f"controller FMU {path.name}: {p}" for p in problems))
    step = md.defaultExperiment.stepSize if md.defaultExperiment is not None else None
    step = float(step) if step not in (None, "") else None
    if step is not None and not (math.isfinite(step) and step > 0.0):
        raise ControllerInterfaceError(f"controller FMU {path.name}: DefaultExperiment stepSize {step!r} is not a "
                                       "positive number")
    return ControllerFmu(path, md.modelName, tuple(inputs), has_mode, parameters, step)


def _model_description(path: Path):
    """fmpy's reading of the FMU's modelDescription.xml; ControllerInterfaceError without the file or one."""
    import fmpy

    if not path.is_file():
        raise ControllerInterfaceError(f"controller FMU {path}: no such file")
    try:
        return fmpy.read_model_description(str(path), validate=False)
    except Exception as exc:  # noqa: BLE001 - fmpy raises anything from zip, XML and schema errors
        raise ControllerInterfaceError(f"controller FMU {path}: cannot read its modelDescription.xml: {exc}") from None


def _validation_problems(path: Path) -> list[str]:
    """Where fmpy's validation of the model description fails, one line each: the run reads the FMU with it
    (``fmus.host.Fmu``), so such an FMU would fail only once its run had started."""
    import fmpy
    from fmpy.model_description import ValidationError

    try:
        fmpy.read_model_description(str(path))
    except ValidationError as exc:
        return [f"its modelDescription.xml does not validate: {' '.join(str(p).split()).lstrip('- ')}"
                for p in exc.problems]
    return []


def _interface_problems(md, with_drive: bool) -> tuple[list[str], list[str]]:
    """Where the model description does not fit the loop, one line each, and the inputs the loop connects."""
    problems = []
    if md.fmiVersion != "2.0":
        problems.append(f"FMI version {md.fmiVersion}, the loop takes FMI 2.0")
    if md.coSimulation is None:
        problems.append("no co-simulation interface (the loop takes FMI 2.0 co-simulation FMUs)")
    variables = {v.name: v for v in md.modelVariables}

    def check(name, causality, kind, unit):
        v = variables.get(name)
        if v is None:
            problems.append(f"no {causality} {name!r} ({kind}" + (f", {unit})" if unit else ")"))
            return
        if v.causality != causality:
            problems.append(f"{name!r} is a variable of causality {v.causality!r}, the loop needs an {causality}")
        if v.type != kind:
            problems.append(f"{name!r} is {v.type}, the loop needs {kind}")
        if unit and not _same_unit(_unit(v), unit):
            problems.append(f"{name!r} is in {_unit(v)!r}, the loop gives and takes {unit!r}")

    for name, unit in STATE_INPUTS.items():
        check(name, "input", "Real", unit)
    check(TORQUE_OUTPUT, "output", "Real", "N.m")
    inputs = list(STATE_INPUTS)
    for v in md.modelVariables:
        if v.causality != "input" or v.name in STATE_INPUTS:
            continue
        if v.name in DRIVE_INPUTS and with_drive:
            check(v.name, "input", "Real", DRIVE_INPUTS[v.name][0])
            inputs.append(v.name)
        elif v.name in DRIVE_INPUTS:
            problems.append(f"input {v.name!r} needs the drive, which this scenario's system does not have")
        else:
            provided = ", ".join([*STATE_INPUTS, *DRIVE_INPUTS])
            problems.append(f"input {v.name!r} is not one the loop provides ({provided})")
    return problems, inputs


def describe_controller(controller) -> dict:
    """What a run's ``.json`` records of a user's controller: its kind, path and content hash (sha256; of the
    file for an FMU or a ``FILE.py:Class``), or the module and class."""
    import hashlib

    if isinstance(controller, (str, Path)):
        text = str(controller)
    else:
        cls = controller if isinstance(controller, type) else type(controller)
        text = f"{cls.__module__}:{cls.__qualname__}"
    where = text if is_fmu(text) else text.rpartition(":")[0]
    described = {"kind": "fmu" if is_fmu(text) else "python", "controller": text}
    if where.endswith((".fmu", ".py")) and Path(where).is_file():
        described["path"] = str(Path(where).resolve())
        described["sha256"] = hashlib.sha256(Path(where).read_bytes()).hexdigest()
    return described


# ----- a Python controller --------------------------------------------------------------------------------------
def load_python_controller(spec: str):
    """The class a ``FILE.py:Class`` or ``package.module:Class`` text names.

    Raises
    ------
    ControllerInterfaceError
        The file or module, or the class in it, is missing, or the class lacks ``reset`` or ``step``.
    """
    where, sep, name = spec.rpartition(":")
    if not sep or not where or not name:
        raise ControllerInterfaceError(f"--controller {spec!r}: expected FILE.fmu, FILE.py:Class or module:Class")
    if where.endswith(".py"):
        file = Path(where)
        if not file.is_file():
            raise ControllerInterfaceError(f"--controller {spec!r}: no such file {file}")
        module_name = f"acrobike_user_controller_{abs(hash(str(file.resolve())))}"
        module_spec = importlib.util.spec_from_file_location(module_name, file)
        module = importlib.util.module_from_spec(module_spec)
        sys.modules[module_name] = module
        try:
            module_spec.loader.exec_module(module)
        except Exception as exc:  # noqa: BLE001 - the user's code may raise anything
            sys.modules.pop(module_name, None)
            raise ControllerInterfaceError(f"--controller {spec!r}: {file} raised {type(exc).__name__}: {exc}") \
                from None
    else:
        try:
            module = importlib.import_module(where)
        except ImportError as exc:
            raise ControllerInterfaceError(f"--controller {spec!r}: cannot import {where}: {exc}") from None
    cls = getattr(module, name, None)
    if cls is None:
        raise ControllerInterfaceError(f"--controller {spec!r}: {where} has no {name!r}")
    check_python_controller(cls, spec)
    return cls


def check_python_controller(cls, what: str = "controller") -> None:
    """ControllerInterfaceError unless ``cls`` has callable ``reset`` and ``step``."""
    missing = [m for m in ("reset", "step") if not callable(getattr(cls, m, None))]
    if missing:
        raise ControllerInterfaceError(f"{what}: the class has no {' and no '.join(missing)} method "
                                       "(a Python controller has reset(params) and step(t, measurements) -> tau_ref)")


def python_controller(controller):
    """An instance of a Python controller given as ``"FILE.py:Class"``, a class, or an instance."""
    if isinstance(controller, str):
        controller = load_python_controller(controller)
    if isinstance(controller, type):
        check_python_controller(controller, controller.__name__)
        return controller()
    check_python_controller(type(controller), type(controller).__name__)
    return controller


class PythonControllerBlock:
    """A Python controller as the direct loop steps a controller block (``do_step(t, h, seen)`` and ``mode``):
    it calls ``step`` at every sample instant n·sample_period in [t, t + h) and holds its torque.

    Parameters
    ----------
    controller : object
        An instance of a class with ``reset`` and ``step``.
    params : dict
        ``controller_parameters`` of the run, given to ``reset``.
    with_drive : bool
        Measurements include ``i_a`` and ``tau`` (set by the loop through ``drive_values``).
    """

    def __init__(self, controller, params: dict, with_drive: bool):
        self.controller = controller
        self.sample_period = params["sample_period"]
        self.with_drive = with_drive
        self.drive_values = {"i_a": 0.0, "tau": 0.0}
        self.tau_ref = 0.0
        self.mode = 0
        self._n_next = 0
        controller.reset(dict(params))

    def do_step(self, t: float, h: float, seen) -> float:
        """The torque over [t, t + h) [N m]; ValueError for a step that returns no finite number."""
        n_first, n_end = sample_range(self.sample_period, t, h, self._n_next)
        for n in range(n_first, n_end):
            measurements = dict(zip(STATE_INPUTS, (float(v) for v in seen), strict=True))
            if self.with_drive:
                measurements.update(self.drive_values)
            value = self.controller.step(n * self.sample_period, measurements)
            try:
                tau_ref = float(value)
            except (TypeError, ValueError):
                raise ValueError(f"the controller's step returned {value!r} at t = {n * self.sample_period:g} s, "
                                 "not a number") from None
            if not math.isfinite(tau_ref):
                raise ValueError(f"the controller's step returned {tau_ref} at t = {n * self.sample_period:g} s")
            self.tau_ref = tau_ref
            self.mode = int(getattr(self.controller, "mode", 0) or 0)
        self._n_next = max(self._n_next, n_end)
        return self.tau_ref


# ----- a Python controller as an FMU ----------------------------------------------------------------------------
TEMPLATE = TEMPLATE_DIR / "controller_slave.py.txt"


def export_controller(spec: str, out_dir, step: float, params: dict[str, float]) -> Path:
    """Wrap a Python controller (``FILE.py:Class``) into an FMI 2.0 co-simulation FMU with pythonfmu's builder.

    The FMU (``Class.fmu`` in ``out_dir``) carries the file; it has the loop's inputs and outputs, its
    DefaultExperiment stepSize is ``step``, and ``params`` are its parameters with their start values, which
    ``reset`` is given when initialisation ends; it calls ``step`` once per communication step.

    Parameters
    ----------
    spec : str
        ``FILE.py:Class``.
    out_dir : str or Path
    step : float
        The communication step [s].
    params : dict
        ``controller_parameters`` of a scenario (their start values).

    Returns
    -------
    Path
        The .fmu.
    """
    import shutil
    import string
    import tempfile

    from pythonfmu.builder import FmuBuilder

    where, _, class_name = spec.rpartition(":")
    if not where.endswith(".py"):
        raise ControllerInterfaceError(f"export-controller {spec!r}: expected FILE.py:Class")
    load_python_controller(spec)   # refuses a missing file, class or method in one line
    if not (math.isfinite(step) and step > 0.0):
        raise ControllerInterfaceError(f"--step {step!r}: a positive number of seconds")
    file = Path(where)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="acrobike-export-") as tmp:
        script = Path(tmp) / f"{class_name.lower()}_fmu.py"
        script.write_text(string.Template(TEMPLATE.read_text(encoding="utf-8")).substitute(
            model_name=class_name, spec=spec, module_file=file.name, module_stem=file.stem, class_name=class_name,
            step=repr(float(step)), parameters=repr({**params, "sample_period": float(step)})), encoding="utf-8")
        beside = Path(tmp) / file.name   # the builder imports the script where it stands
        shutil.copy(file, beside)
        built = Path(FmuBuilder.build_FMU(script, dest=Path(tmp) / "out", project_files=[beside]))
        target = out_dir / f"{class_name}.fmu"
        shutil.move(built, target)
    return target
