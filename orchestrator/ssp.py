"""SSP system files: the shipped .ssd templates, a scenario's .ssp, and reading one back.

An .ssp is a zip with SystemStructure.ssd and the FMUs under resources/. A scenario's .ssp
carries its parameters as ParameterBindings and its communication steps as
osp:StepSizeHint annotations, so libcosim runs the same system from the same file.
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass
from pathlib import Path

from fmpy.ssp.ssd import read_ssd
from lxml import etree

from fmus.modeldescription import xml_double

from .parameters import parameters

SYSTEM_DIR = Path(__file__).parent / "systems"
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
    record: dict[str, str]  # value of direct.record -> "instance.variable" or "push"


def _ssv(tag: str) -> str:
    return f"{{{NS['ssv']}}}{tag}"


def _value(kind: str, value) -> str:
    """The SSV text of a value of the FMU's declared type."""
    if kind == "Boolean":
        return "true" if value else "false"
    if kind == "Integer":
        return str(int(value))
    return xml_double(value)


def make_ssp(scenario, fmu_dir: Path, out: Path) -> Path:
    """Write the .ssp of a scenario: its system's template, parameters, steps and FMUs.

    Parameters
    ----------
    scenario : Scenario
        Its system names the template (``systems/NAME.ssd``); its parameters become each component's
        ParameterBindings (the push the plant's disturbance_*), its rates osp:StepSizeHint.
    fmu_dir : Path
        The folder with the three built FMUs (ValueError if one is missing).
    out : Path
        The file to write.

    Returns
    -------
    Path
        ``out``.
    """
    tree = etree.parse(str(SYSTEM_DIR / f"{scenario.system}.ssd"))
    root = tree.getroot()
    rates = scenario.rates
    for comp in root.iterfind(".//ssd:Component", NS):
        name = comp.get("name")
        comp.find(".//osp:StepSizeHint", NS).set("value", repr(getattr(rates, name)))
        bindings = etree.Element(f"{{{NS['ssd']}}}ParameterBindings")
        binding = etree.SubElement(bindings, f"{{{NS['ssd']}}}ParameterBinding")
        values = etree.SubElement(binding, f"{{{NS['ssd']}}}ParameterValues")
        pset = etree.SubElement(values, _ssv("ParameterSet"), version="1.0", name=f"{scenario.name}.{name}")
        params = etree.SubElement(pset, _ssv("Parameters"))
        declared = parameters(name)
        for pname, pvalue in scenario.fmu_parameters(name).items():
            kind = declared[pname]["type"]
            p = etree.SubElement(params, _ssv("Parameter"), name=pname)
            etree.SubElement(p, _ssv(kind), value=_value(kind, pvalue))
        comp.insert(list(comp).index(comp.find("ssd:Annotations", NS)), bindings)
    experiment = root.find("ssd:DefaultExperiment", NS)
    experiment.set("stopTime", repr(scenario.stop_time))
    experiment.find(".//osp:FixedStepAlgorithm", NS).set("baseStepSize", repr(rates.base))
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("SystemStructure.ssd", etree.tostring(root, xml_declaration=True, encoding="UTF-8"))
        for comp in root.iterfind(".//ssd:Component", NS):
            fmu = Path(fmu_dir) / Path(comp.get("source")).name
            if not fmu.is_file():
                raise ValueError(f"missing FMU {fmu}; run `acrobike build-fmus`")
            zf.write(fmu, comp.get("source"))
    return out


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
    missing or names a value ``direct.record`` does not have."""
    from .direct import RECORD_VALUES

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
