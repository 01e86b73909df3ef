"""SSP system files: the shipped .ssd templates, a scenario's .ssp, and reading one back.

An .ssp is a zip with SystemStructure.ssd and the FMUs under resources/. A scenario's .ssp
carries its parameters as ParameterBindings and its communication steps as
osp:StepSizeHint annotations, so libcosim runs the same system from the same file. Beside it
make_ssp writes a Python script that builds and runs the same system in OMSimulator.
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass
from pathlib import Path

from fmpy.ssp.ssd import read_ssd
from lxml import etree

from fmus.modeldescription import xml_double

from ..paths import SYSTEM_DIR
from .parameters import parameters

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
    "acrobike": "https://github.com/acrobike/record",
}


@dataclass
class Component:
    """One element of a system file: instance name, FMU path, communication step [s], parameter bindings."""

    name: str
    source: str
    step: float
    parameters: dict[str, tuple[str, str]]  # name -> (type, value text)


@dataclass
class SystemFile:
    """What the master needs from an .ssp: components in stepping order and connections."""

    path: Path
    components: list[Component]
    connections: list[tuple[str, str, str, str]]  # (from element, output, to element, input)
    record: dict[str, str]  # value of runtypes.record -> "instance.variable" or "push"


def _ssv(tag: str) -> str:
    return f"{{{NS['ssv']}}}{tag}"


def _value(kind: str, value) -> str:
    """The SSV text of a value of the FMU's declared type."""
    if kind == "Boolean":
        return "true" if value else "false"
    if kind == "Integer":
        return str(int(value))
    return xml_double(value)


#: The rate of a component that has no rate of its own: the torque actuator steps at the drive's step.
RATE_OF = {"actuator": "motor"}


def make_ssp(scenario, fmu_dir: Path, out: Path, controller=None) -> Path:
    """Write the .ssp of a scenario: its system's template, parameters, steps and FMUs.

    Parameters
    ----------
    scenario : Scenario
        Its system names the template (``systems/NAME.ssd``); its parameters become each component's
        ParameterBindings (the push the plant's disturbance_*), its rates osp:StepSizeHint.
    fmu_dir : Path
        The folder with the three built FMUs (ValueError if one is missing).
    out : Path
        The file to write; beside it, ``omsimulator_script_path(out)``, the script that runs the same
        system in OMSimulator (whose SSP import does not take this file).
    controller : orchestrator.external.ControllerFmu, optional
        A user's controller FMU in place of the Supervisor (``use_controller_fmu``): the file carries it.

    Returns
    -------
    Path
        ``out``.
    """
    tree = etree.parse(str(SYSTEM_DIR / f"{scenario.system}.ssd"))
    root = tree.getroot()
    rates = scenario.rates
    sources = {}
    if controller is not None:
        from ..external import controller_parameters

        use_controller_fmu(root, controller)
        sources[_component(root, "controller").get("source")] = Path(controller.path)
        user_values = controller_parameters(scenario.to_setup())
    for comp in root.iterfind(".//ssd:Component", NS):
        name = comp.get("name")
        comp.find(".//osp:StepSizeHint", NS).set("value", repr(getattr(rates, RATE_OF.get(name, name))))
        if controller is not None and name == "controller":
            values = {p: ("Real", user_values[p]) for p in controller.parameters}
        else:
            declared = parameters(name)
            values = {p: (declared[p]["type"], v) for p, v in scenario.fmu_parameters(name).items()}
        _bind(comp, f"{scenario.name}.{name}", values)
    experiment = root.find("ssd:DefaultExperiment", NS)
    experiment.set("stopTime", repr(scenario.stop_time))
    experiment.find(".//osp:FixedStepAlgorithm", NS).set("baseStepSize", repr(rates.base))
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("SystemStructure.ssd", etree.tostring(root, xml_declaration=True, encoding="UTF-8"))
        for comp in root.iterfind(".//ssd:Component", NS):
            fmu = sources.get(comp.get("source"), Path(fmu_dir) / Path(comp.get("source")).name)
            if not fmu.is_file():
                raise ValueError(f"missing FMU {fmu}; run `acrobike build-fmus`")
            zf.write(fmu, comp.get("source"))
    write_omsimulator_script(out)
    return out


def _component(root, name: str):
    return root.find(f".//ssd:Component[@name='{name}']", NS)


def _bind(comp, set_name: str, values: dict) -> None:
    """Give the component a ParameterBindings element of ``values`` (name -> (FMI type, value))."""
    bindings = etree.Element(f"{{{NS['ssd']}}}ParameterBindings")
    binding = etree.SubElement(bindings, f"{{{NS['ssd']}}}ParameterBinding")
    parameter_values = etree.SubElement(binding, f"{{{NS['ssd']}}}ParameterValues")
    pset = etree.SubElement(parameter_values, _ssv("ParameterSet"), version="1.0", name=set_name)
    params = etree.SubElement(pset, _ssv("Parameters"))
    for name, (kind, value) in values.items():
        p = etree.SubElement(params, _ssv("Parameter"), name=name)
        etree.SubElement(p, _ssv(kind), value=_value(kind, value))
    comp.insert(list(comp).index(comp.find("ssd:Annotations", NS)), bindings)


def use_controller_fmu(root, controller) -> None:
    """Put a user's controller FMU in place of the template's Supervisor: the component's source and connectors
    become the FMU's, the drive's outputs feed the inputs ``i_a`` and ``tau`` it has, and the record's mode
    comes from its ``mode`` output or is left out (recorded as 0).

    Parameters
    ----------
    root : lxml element
        The template's SystemStructureDescription, changed in place.
    controller : orchestrator.external.ControllerFmu
    """
    from ..external import DRIVE_INPUTS, MODE_OUTPUT, TORQUE_OUTPUT

    comp = _component(root, "controller")
    stem = Path(controller.path).stem
    ours = {Path(c.get("source")).stem for c in root.iterfind(".//ssd:Component", NS)}
    comp.set("source", f"resources/{'user_' + stem if stem in ours else stem}.fmu")
    connectors = comp.find("ssd:Connectors", NS)
    for c in list(connectors):
        connectors.remove(c)
    for name, kind, kind_tag in ([(n, "input", "Real") for n in controller.inputs] + [(TORQUE_OUTPUT, "output", "Real")]
                                 + ([(MODE_OUTPUT, "output", "Integer")] if controller.has_mode else [])):
        c = etree.SubElement(connectors, f"{{{NS['ssd']}}}Connector", name=name, kind=kind)
        etree.SubElement(c, f"{{{NS['ssc']}}}{kind_tag}")
    connections = root.find(".//ssd:Connections", NS)
    for name in controller.inputs:
        if name in DRIVE_INPUTS:
            etree.SubElement(connections, f"{{{NS['ssd']}}}Connection", startElement="motor",
                             startConnector=DRIVE_INPUTS[name][1], endElement="controller", endConnector=name)
    if not controller.has_mode:
        for value in root.iterfind(".//acrobike:Value[@source='controller.mode']", NS):
            value.getparent().remove(value)


def read_system(path: Path) -> SystemFile:
    """Components (stepping order = document order), their steps and parameters, and connections."""
    ssd = read_ssd(str(path))  # validates against the SSP schema
    with zipfile.ZipFile(path) as zf:
        root = etree.fromstring(zf.read("SystemStructure.ssd"))
    hints = {c.get("name"): float(c.find(".//osp:StepSizeHint", NS).get("value"))
             for c in root.iterfind(".//ssd:Component", NS)}
    components = []
    for element in ssd.system.elements:
        params = {}
        for binding in element.parameterBindings:
            for pset in binding.parameterValues:
                for p in pset.parameters:
                    params[p.name] = (p.type, p.value)
        components.append(Component(element.name, element.source, hints[element.name], params))
    connections = [(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections]
    return SystemFile(Path(path), components, connections, _record(root, path))


def _record(root, path) -> dict[str, str]:
    """The system's org.acrobike.record annotation: what a run records, from where; ValueError if it is
    missing or names a value ``runtypes.record`` does not have."""
    from ..runtypes import RECORD_VALUES

    values = root.findall("ssd:System/ssd:Annotations/ssc:Annotation[@type='org.acrobike.record']"
                          "/acrobike:Record/acrobike:Value", NS)
    if not values:
        raise ValueError(f"{path}: the system has no org.acrobike.record annotation saying what a run records")
    record = {v.get("name"): v.get("source") for v in values}
    unknown = sorted(set(record) - set(RECORD_VALUES))
    if unknown:
        raise ValueError(f"{path}: org.acrobike.record names {', '.join(unknown)}; a run records "
                         f"{', '.join(RECORD_VALUES)}")
    return record


def fmpy_parameter_set(path: Path):
    """The .ssp's ParameterBindings as the ``parameter_set`` that ``fmpy.ssp.simulation.simulate_ssp`` applies.

    simulate_ssp (fmpy 0.3.x) reads the bindings but never sets them; it sets only a ``parameter_set``
    argument with names ``component.variable``. It sets a Boolean to ``value != 0.0``, so the SSV
    literal "false" would become true; the values here are Python bools, which it converts right.

    Parameters
    ----------
    path : Path
        An .ssp written by ``make_ssp`` (``acrobike run`` leaves one beside its trace).

    Returns
    -------
    fmpy.ssp.ssd.ParameterSet
    """
    from fmpy.ssp.ssd import Parameter, ParameterSet

    out = []
    for component in read_ssd(str(path)).system.elements:
        for binding in component.parameterBindings:
            for pset in binding.parameterValues:
                for p in pset.parameters:
                    value = p.value
                    if p.type == "Boolean" and isinstance(value, str):
                        value = value.strip().lower() in ("true", "1")
                    out.append(Parameter(name=f"{component.name}.{p.name}", type=p.type, value=value))
    return ParameterSet(name=Path(path).stem, parameters=out)


# ----- OMSimulator ---------------------------------------------------------------------------------
#: The script make_ssp writes beside an .ssp for OMSimulator, whose SSP import does not take ours (it
#: rejects ssd:Annotations inside a component and wants its own system-type annotation). Written
#: against OMSimulator's documented Python API (`from OMSimulator import OMSimulator`, the oms_* calls
#: of its Lua and scripting examples); $-fields are filled by omsimulator_script.
OMS_TEMPLATE = '''\
#!/usr/bin/env python3
"""Run $ssp_name in OMSimulator: the same FMUs, parameters, connections and stop time, built through
OMSimulator's Python API, since its SSP import does not take the .ssp (written by acrobike).

    python3 $script_name [result file]   (default: $result beside this script)

Needs OMSimulator's Python package (`from OMSimulator import OMSimulator`) and libOMSimulator, and the
environment of `acrobike host-env` for the FMUs. The FMUs are taken from $ssp_name, unpacked beside
it. OMSimulator's weakly coupled system steps every FMU at one step, the .ssp's base step
($base_step s); the .ssp's own steps per component (osp:StepSizeHint) are listed in STEPS.
"""

import sys
import zipfile
from pathlib import Path

from OMSimulator import OMSimulator

HERE = Path(__file__).resolve().parent
SSP = HERE / $ssp_name_repr
MODEL = "acrobike"
SYSTEM = MODEL + ".root"
#: (component, FMU inside the .ssp)
COMPONENTS = $components
#: (component, parameter, FMI type, value): the .ssp's ParameterBindings
PARAMETERS = $parameters
#: (from component, output, to component, input)
CONNECTIONS = $connections
#: the communication step of each component in the .ssp [s]
STEPS = $steps
BASE_STEP = $base_step
STOP_TIME = $stop_time
RESULT = $result_repr


def check(status, call):
    """Stop on a status worse than oms_status_warning."""
    if status not in (0, 1):
        sys.exit(f"OMSimulator: {call} returned status {status}")


def main(result=HERE / RESULT):
    unpacked = HERE / (SSP.stem + "_omsimulator")
    with zipfile.ZipFile(SSP) as ssp:
        for _, source in COMPONENTS:
            ssp.extract(source, unpacked)
    oms = OMSimulator()
    check(oms.setTempDirectory(str(unpacked / "temp")), "setTempDirectory")
    check(oms.newModel(MODEL), "newModel")
    check(oms.addSystem(SYSTEM, oms.system_wc), "addSystem")
    for name, source in COMPONENTS:
        check(oms.addSubModel(f"{SYSTEM}.{name}", str(unpacked / source)), f"addSubModel {name}")
    for a, output, b, input_ in CONNECTIONS:
        check(oms.addConnection(f"{SYSTEM}.{a}.{output}", f"{SYSTEM}.{b}.{input_}"),
              f"addConnection {a}.{output} -> {b}.{input_}")
    check(oms.setResultFile(MODEL, str(result), 100), "setResultFile")
    check(oms.setStartTime(MODEL, 0.0), "setStartTime")
    check(oms.setStopTime(MODEL, STOP_TIME), "setStopTime")
    check(oms.setFixedStepSize(SYSTEM, BASE_STEP), "setFixedStepSize")
    check(oms.instantiate(MODEL), "instantiate")
    setters = {"Real": oms.setReal, "Integer": oms.setInteger, "Boolean": oms.setBoolean}
    for name, parameter, kind, value in PARAMETERS:
        check(setters[kind](f"{SYSTEM}.{name}.{parameter}", value), f"set{kind} {name}.{parameter}")
    check(oms.initialize(MODEL), "initialize")
    check(oms.simulate(MODEL), "simulate")
    check(oms.terminate(MODEL), "terminate")
    check(oms.delete(MODEL), "delete")


if __name__ == "__main__":
    main(*sys.argv[1:2])
'''


def omsimulator_script_path(ssp: Path) -> Path:
    """Where make_ssp writes the OMSimulator script of an .ssp: NAME_omsimulator.py beside NAME.ssp."""
    ssp = Path(ssp)
    return ssp.with_name(f"{ssp.stem}_omsimulator.py")


def _python_value(kind: str, value):
    """A ParameterBinding's value (fmpy gives text or numbers) as the Python value of its FMI type."""
    if kind == "Boolean":
        return value if isinstance(value, bool) else str(value).strip().lower() in ("true", "1")
    return int(value) if kind == "Integer" else float(value)


def _lines(items) -> str:
    return "[\n" + "".join(f"    {item!r},\n" for item in items) + "]"


def omsimulator_script(ssp: Path) -> str:
    """The text of the OMSimulator Python script that runs the system of ``ssp`` (see OMS_TEMPLATE)."""
    from string import Template

    ssp = Path(ssp)
    system = read_system(ssp)
    with zipfile.ZipFile(ssp) as zf:
        root = etree.fromstring(zf.read("SystemStructure.ssd"))
    experiment = root.find("ssd:DefaultExperiment", NS)
    base_step = float(experiment.find(".//osp:FixedStepAlgorithm", NS).get("baseStepSize"))
    result = f"{ssp.stem}_omsimulator.csv"
    return Template(OMS_TEMPLATE).substitute(
        ssp_name=ssp.name, ssp_name_repr=repr(ssp.name), script_name=omsimulator_script_path(ssp).name,
        result=result, result_repr=repr(result), base_step=repr(base_step),
        stop_time=repr(float(experiment.get("stopTime"))),
        components=_lines((c.name, c.source) for c in system.components),
        parameters=_lines((c.name, p, kind, _python_value(kind, value))
                          for c in system.components for p, (kind, value) in c.parameters.items()),
        connections=_lines(system.connections),
        steps="{" + ", ".join(f"{c.name!r}: {c.step!r}" for c in system.components) + "}")


def write_omsimulator_script(ssp: Path) -> Path:
    """Write the OMSimulator script of ``ssp`` beside it (``omsimulator_script_path``); returns its path.
    make_ssp does; so does ``acrobike run`` for the .ssp it keeps, once it is in its place."""
    path = omsimulator_script_path(ssp)
    path.write_text(omsimulator_script(ssp), encoding="utf-8")
    return path
