"""Generate docs/fmus.md from docs/fmus.in.md and the FMUs' variable tables (``python -m fmus.docs``).

The prose is kept in the template; its markers are replaced by what the FMU specs
(fmus/variables.py) say:

- ``{{ table: fmus }}``: the FMUs, what each wraps and its default step;
- ``{{ table: variables NAME }}``: every variable of FMU NAME with its bounds;
- ``{{ table: alone NAME }}``: FMU NAME run alone from its start values (STANDALONE);
- ``{{ description: NAME }}``, ``{{ experiment: NAME.KEY }}``: the FMU's description, a value of its
  DefaultExperiment;
- ``{{ vr: NAME.VARIABLE }}``, ``{{ last_vr: NAME }}``: a variable's value reference, the FMU's highest;
- ``{{ value: KEY }}``: a limit the model code defines (``_values``).
"""

from __future__ import annotations

import math
import re
import sys

from ._runtime.outputs import reader
from .build import ROOT

DOC = ROOT / "docs" / "fmus.md"
TEMPLATE = ROOT / "docs" / "fmus.in.md"
_MARKER = re.compile(r"\{\{ (\w+): ([^{}]+?) \}\}")


def _values() -> dict:
    """The limits of the model code that the prose quotes, by marker key."""
    from controller.sampling import MAX_SAMPLES_PER_STEP as SAMPLED_MAX_SAMPLES
    from motor.drive import MAX_SAMPLES_PER_STEP as DRIVE_MAX_SAMPLES
    from plant.simulator import MAX_SUBSTEPS_PER_STEP

    return {"plant_max_substeps": MAX_SUBSTEPS_PER_STEP, "drive_max_samples": DRIVE_MAX_SAMPLES,
            "sampled_max_samples": SAMPLED_MAX_SAMPLES}


#: What each FMU shows when a host runs it alone from its start values under its DefaultExperiment
#: (``fmpy.simulate_fmu(path)``): the outputs and times tabulated (the template says what they show).
STANDALONE = {
    "BicycleAcrobot": (("theta_b", "theta_p", "omega_b", "at_limit_b", "at_limit_p"),
                       (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 1.0)),
    "DCMotorDrive": (("tau", "i_a", "v_a"), (0.0, 5e-4, 1e-3, 1.5e-3, 2e-3, 3e-3, 5e-3, 1e-2)),
    "Sensors": (("theta_b_m", "theta_p_m", "omega_b_m", "omega_p_m"), (0.0, 1e-3, 2e-3, 5e-3, 0.01, 0.05, 0.1)),
    "Supervisor": (("tau_ref", "mode"), (0.0, 1e-3, 0.1)),
    "TorqueActuator": (("tau", "tau_lag"), (0.0, 1e-4, 1e-3, 2e-3, 5e-3, 1e-2)),
}


def _plant_alone(start, h, n):
    from plant import BicyclePlant
    from plant.fmu_values import from_fmu_values

    values = from_fmu_values(start)
    plant = BicyclePlant(values.params, values.limit_model, values.max_substep)
    plant.reset(*values.x0)
    for k in range(n + 1):
        yield plant
        if k < n:
            plant.step(h, start["tau"], start["tau_d"])


def _drive_alone(start, h, n):
    from motor import DCMotorDrive
    from motor.fmu_values import from_fmu_values

    drive = DCMotorDrive(from_fmu_values(start))
    for k in range(n + 1):
        yield drive
        if k < n:
            drive.step(h, start["tau_ref"], start["omega_p"])


def _supervisor_alone(start, h, n):
    from controller import Supervisor
    from controller.fmu_values import from_fmu_values
    from controller.sampling import STATE_NAMES

    sup = Supervisor(*from_fmu_values(start))
    x = tuple(start[name] for name in STATE_NAMES)
    for k in range(n + 1):
        yield sup
        if k < n:
            sup.do_step(k * h, h, x)


def _sensors_alone(start, h, n):
    from controller import Sensors
    from controller.fmu_values import sensor_params_from_fmu_values
    from controller.sampling import STATE_NAMES

    sensors = Sensors(sensor_params_from_fmu_values(start))
    x = tuple(start[name] for name in STATE_NAMES)
    for k in range(n + 1):
        yield sensors
        if k < n:
            sensors.do_step(k * h, h, x)


def _actuator_alone(start, h, n):
    from motor.actuator import TorqueActuator
    from motor.actuator import from_fmu_values as actuator_from_fmu_values

    actuator = TorqueActuator(actuator_from_fmu_values(start))
    for k in range(n + 1):
        yield actuator
        if k < n:
            actuator.step(k * h, h, start["tau_ref"])


#: FMU name -> generator of the object the FMU wraps, after each of n steps of h from the start values
#: (the object its outputs are read from, by their ``read``).
_ALONE = {"BicycleAcrobot": _plant_alone, "DCMotorDrive": _drive_alone, "Supervisor": _supervisor_alone,
          "Sensors": _sensors_alone, "TorqueActuator": _actuator_alone}


def standalone_objects(spec):
    """The object FMU ``spec`` wraps, built from its start values by the FMU's own mapping
    (``*.fmu_values``), at the start and after each step of its DefaultExperiment: (t, object)."""
    start = {v["name"]: v["start"] for v in spec.variables}
    h, stop = spec.default_experiment["stepSize"], spec.default_experiment["stopTime"]
    for k, source in enumerate(_ALONE[spec.name](start, h, round(stop / h))):
        yield k * h, source


def standalone_run(name: str) -> list[tuple[float, dict]]:
    """(t, outputs) at the times of STANDALONE for FMU ``name`` run alone from its start values over
    its DefaultExperiment, computed with the Python models the FMU wraps (``standalone_objects``) and
    read as the FMU reads its outputs (the tests check that the FMUs give the same numbers under
    fmpy.simulate_fmu)."""
    from .variables import all_specs

    spec = all_specs()[name]
    h = spec.default_experiment["stepSize"]
    names, times = STANDALONE[name]
    read = {v["name"]: reader(v["read"]) for v in spec.variables if v["name"] in names}
    wanted = {round(t / h): t for t in times}
    return [(wanted[k], {n: read[n](source) for n in names})
            for k, (_, source) in enumerate(standalone_objects(spec)) if k in wanted]


def _standalone_table(spec) -> list[str]:
    """The 'Run alone' table: the outputs of STANDALONE at its times, angles in degrees."""
    names, _ = STANDALONE[spec.name]
    units = {v["name"]: v["unit"] for v in spec.variables}
    header = ["t [s]"]
    for n in names:
        header.append(f"{n} [deg]" if units[n] == "rad" else (f"{n} [{units[n]}]" if units[n] else n))
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for t, values in standalone_run(spec.name):
        cells = [f"{t:g}"]
        for n in names:
            v = values[n]
            cells.append(f"{math.degrees(v):.2f}" if units[n] == "rad" else (f"{v:.4g}" if units[n] else str(v)))
        out.append("| " + " | ".join(cells) + " |")
    return out


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _number(x) -> str:
    return f"{x:.6g}" if isinstance(x, float) else str(x)


def _start(v) -> str:
    s = v["start"]
    if s is None:
        return "calculated" if v["causality"] in ("output", "calculatedParameter") else ""
    if isinstance(s, bool):
        return "true" if s else "false"
    if isinstance(s, float):
        return f"{s:.6g}"
    return str(s)


def _variables_table(spec) -> list[str]:
    """Every variable of one FMU in valueReference order: causality, type, unit, start, bounds, description."""
    out = ["| variable | causality | type | unit | start | min | max | description |",
           "|---|---|---|---|---|---|---|---|"]
    for v in spec.variables:
        unit = v["unit"] or ("-1/0/+1" if v.get("min") == -1 else "")
        lo, hi = (_number(v[k]) if k in v else "" for k in ("min", "max"))
        out.append(f"| `{v['name']}` | {v['causality']} | {v['type']} | {_cell(unit)} | {_start(v)} | {lo} | {hi} "
                   f"| {_cell(v['description'])} |")
    return out


def _fmus_table(specs) -> list[str]:
    """The FMUs, what each wraps and its default communication step."""
    out = ["| FMU | wraps | default step |", "|---|---|---|"]
    for s in specs.values():
        out.append(f"| `{s.name}.fmu` | {_cell(s.description)} | {s.default_experiment['stepSize']:g} s |")
    return out


def value_reference(spec, name: str) -> int:
    """The value reference of variable ``name`` of an FMU: its index in the spec, the order in which the
    slave registers its variables and pythonfmu numbers them (the build checks the order)."""
    for vr, v in enumerate(spec.variables):
        if v["name"] == name:
            return vr
    raise ValueError(f"{spec.name} has no variable {name!r}")


def _table(arg: str, specs) -> str:
    kind, _, name = arg.partition(" ")
    if kind == "fmus" and not name:
        return "\n".join(_fmus_table(specs))
    if kind == "variables" and name in specs:
        return "\n".join(_variables_table(specs[name]))
    if kind == "alone" and name in specs:
        return "\n".join(_standalone_table(specs[name]))
    raise ValueError(f"unknown table {arg!r}")


def _marker(kind: str, arg: str, specs) -> str:
    """The text of the marker ``{{ kind: arg }}``; ValueError for one the generator does not know."""
    fmu, _, rest = arg.partition(".")
    if kind == "table":
        return _table(arg, specs)
    if kind == "value" and arg in _values():
        return str(_values()[arg])
    if fmu not in specs:
        raise ValueError(f"{{{{ {kind}: {arg} }}}}: no FMU {fmu!r}")
    spec = specs[fmu]
    if kind == "description" and not rest:
        return _cell(spec.description)
    if kind == "experiment" and rest in spec.default_experiment:
        return f"{spec.default_experiment[rest]:g}"
    if kind == "vr" and rest:
        return str(value_reference(spec, rest))
    if kind == "last_vr" and not rest:
        return str(len(spec.variables) - 1)
    raise ValueError(f"unknown marker {{{{ {kind}: {arg} }}}}")


def fill(template: str) -> str:
    """The template with every marker replaced (see the module docstring)."""
    from .variables import all_specs

    specs = all_specs()
    return _MARKER.sub(lambda m: _marker(m.group(1), m.group(2), specs), template)


def render() -> str:
    """The text of docs/fmus.md: docs/fmus.in.md filled."""
    return fill(TEMPLATE.read_text(encoding="utf-8"))


def main() -> int:
    """Write docs/fmus.md; exit code 0."""
    DOC.write_text(render(), encoding="utf-8")
    print(DOC)
    return 0


if __name__ == "__main__":
    sys.exit(main())
