"""Completion of pythonfmu's modelDescription.xml and deterministic re-zipping of an FMU."""

from __future__ import annotations

import hashlib
import io
import math
import uuid
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from .variables import FmuSpec

#: unit -> (exponents of kg, m, s, A, K, mol, cd, rad; factor)
_BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
UNITS = {
    "1": ((0, 0, 0, 0, 0, 0, 0, 0), 1.0),
    "rad": ((0, 0, 0, 0, 0, 0, 0, 1), 1.0),
    "rad/s": ((0, 0, -1, 0, 0, 0, 0, 1), 1.0),
    "rad/s2": ((0, 0, -2, 0, 0, 0, 0, 1), 1.0),
    "s": ((0, 0, 1, 0, 0, 0, 0, 0), 1.0),
    "s2": ((0, 0, 2, 0, 0, 0, 0, 0), 1.0),
    "1/s": ((0, 0, -1, 0, 0, 0, 0, 0), 1.0),
    "1/s2": ((0, 0, -2, 0, 0, 0, 0, 0), 1.0),
    "Hz": ((0, 0, -1, 0, 0, 0, 0, 0), 1.0),
    "1/min": ((0, 0, -1, 0, 0, 0, 0, 0), 1.0 / 60.0),
    "m": ((0, 1, 0, 0, 0, 0, 0, 0), 1.0),
    "m/s2": ((0, 1, -2, 0, 0, 0, 0, 0), 1.0),
    "kg": ((1, 0, 0, 0, 0, 0, 0, 0), 1.0),
    "kg.m2": ((1, 2, 0, 0, 0, 0, 0, 0), 1.0),
    "N.m": ((1, 2, -2, 0, 0, 0, 0, 0), 1.0),
    "N.m.s": ((1, 2, -1, 0, 0, 0, 0, 0), 1.0),
    "N.m/rad": ((1, 2, -2, 0, 0, 0, 0, -1), 1.0),
    "N.m.s/rad": ((1, 2, -1, 0, 0, 0, 0, -1), 1.0),
    "J": ((1, 2, -2, 0, 0, 0, 0, 0), 1.0),
    "A": ((0, 0, 0, 1, 0, 0, 0, 0), 1.0),
    "V": ((1, 2, -3, -1, 0, 0, 0, 0), 1.0),
    "V.s": ((1, 2, -2, -1, 0, 0, 0, 0), 1.0),
    "Ohm": ((1, 2, -3, -2, 0, 0, 0, 0), 1.0),
    "V/A": ((1, 2, -3, -2, 0, 0, 0, 0), 1.0),
    "H": ((1, 2, -2, -2, 0, 0, 0, 0), 1.0),
}

#: Real types declared in TypeDefinitions: unit -> (type name, quantity).
#: unit -> (display unit, factor): how tools show the value (FMI 2.0 DisplayUnit, value_display = factor·value)
DISPLAY_UNITS = {"rad": ("deg", 180.0 / math.pi), "rad/s": ("deg/s", 180.0 / math.pi)}
DECLARED_TYPES = {
    "rad": ("Angle", "Angle"),
    "rad/s": ("AngularVelocity", "AngularVelocity"),
    "N.m": ("Torque", "Torque"),
    "J": ("Energy", "Energy"),
    "A": ("Current", "ElectricCurrent"),
    "V": ("Voltage", "ElectricPotential"),
    "s": ("Time", "Time"),
    "kg": ("Mass", "Mass"),
    "m": ("Length", "Length"),
    "kg.m2": ("MomentOfInertia", "MomentOfInertia"),
}

_TOP_ORDER = ["ModelExchange", "CoSimulation", "UnitDefinitions", "TypeDefinitions", "LogCategories",
              "DefaultExperiment", "VendorAnnotations", "ModelVariables", "ModelStructure"]
_PLACEHOLDER_GUID = "{00000000-0000-0000-0000-000000000000}"


def xml_double(x: float) -> str:
    """An xs:double literal: repr, or INF / -INF."""
    x = float(x)
    if x == float("inf"):
        return "INF"
    if x == float("-inf"):
        return "-INF"
    return repr(x)


def _initial_unknown(causality: str, variability: str, initial: str | None) -> bool:
    """Whether FMI 2.0 requires the variable in ModelStructure/InitialUnknowns (CS: no derivatives)."""
    if causality == "calculatedParameter":
        return True
    if causality == "output" and variability != "constant":
        return initial in (None, "approx", "calculated")
    return False


def complete_model_description(md: bytes, spec: FmuSpec, *, version: str,
                               generation_date: str = "2000-01-01T00:00:00Z") -> bytes:
    """pythonfmu's modelDescription.xml with units, types, exact start values, ModelStructure and
    DefaultExperiment added from ``spec``; the guid is a placeholder until ``rezip_fmu``.

    Parameters
    ----------
    md : bytes
        pythonfmu's modelDescription.xml.
    spec : FmuSpec
        The FMU's variables and experiment.
    version : str
        The project's version.
    generation_date : str
        A fixed date, for builds that are the same byte for byte.

    Returns
    -------
    bytes
    """
    root = ET.fromstring(md)
    root.set("generationDateAndTime", generation_date)
    root.set("guid", _PLACEHOLDER_GUID)
    root.set("description", spec.description)
    root.set("author", "acrobike")
    root.set("version", version)
    by_name = {v["name"]: v for v in spec.variables}
    svs = list(root.find("ModelVariables"))
    names = [sv.get("name") for sv in svs]
    if names != [v["name"] for v in spec.variables]:
        raise RuntimeError(f"{spec.name}: modelDescription variables {names} differ from the spec")
    used_units, used_types = set(), {}
    for sv in svs:
        _complete_variable(sv, by_name[sv.get("name")], spec.name, used_units, used_types)
    for tag in ("UnitDefinitions", "TypeDefinitions", "DefaultExperiment", "ModelStructure"):
        for el in root.findall(tag):
            root.remove(el)
    td = _type_definitions(used_types)
    new = {"UnitDefinitions": _unit_definitions(used_units), "TypeDefinitions": td if len(td) else None,
           "DefaultExperiment": ET.Element("DefaultExperiment",
                                           {k: repr(float(v)) for k, v in spec.default_experiment.items()}),
           "ModelStructure": _model_structure(spec, svs)}
    _put_in_order(root, new, spec.name)
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


def _complete_variable(sv, v: dict, fmu: str, used_units: set, used_types: dict) -> None:
    """One ScalarVariable's description, and for a Real its declared type, unit, display unit, bounds and exact
    start (for an Integer its bounds and start), from its spec entry ``v``; the units and types it uses are added
    to ``used_units`` and ``used_types``."""
    sv.set("description", v["description"])
    el = sv[0]
    if v["type"] == "Real":
        unit = v["unit"]
        if unit not in UNITS:
            raise RuntimeError(f"{fmu}.{v['name']}: no UnitDefinition for unit {unit!r}")
        used_units.add(unit)
        if unit in DECLARED_TYPES:
            tname, quantity = DECLARED_TYPES[unit]
            used_types[tname] = (quantity, unit)
            el.set("declaredType", tname)
        el.set("unit", unit)
        if unit in DISPLAY_UNITS:
            el.set("displayUnit", DISPLAY_UNITS[unit][0])
        for key in ("min", "max"):
            if key in v:
                el.set(key, xml_double(v[key]))
        if v["start"] is not None:
            el.set("start", xml_double(v["start"]))
        elif "start" in el.attrib:
            del el.attrib["start"]
    elif v["type"] == "Integer":
        for key in ("min", "max"):
            if key in v:
                el.set(key, str(int(v[key])))
        if v["start"] is not None:
            el.set("start", str(int(v["start"])))


def _unit_definitions(used_units: set):
    """The UnitDefinitions element of the units used: SI base-unit exponents, factor and display unit."""
    ud = ET.Element("UnitDefinitions")
    for u in sorted(used_units):
        exps, factor = UNITS[u]
        ue = ET.SubElement(ud, "Unit", name=u)
        attrs = {b: str(e) for b, e in zip(_BASE, exps, strict=True) if e != 0}
        if factor != 1.0:
            attrs["factor"] = repr(factor)
        ET.SubElement(ue, "BaseUnit", attrs)
        if u in DISPLAY_UNITS:
            name, factor = DISPLAY_UNITS[u]
            ET.SubElement(ue, "DisplayUnit", name=name, factor=repr(factor))
    return ud


def _type_definitions(used_types: dict):
    """The TypeDefinitions element of the declared types used: name -> (quantity, unit)."""
    td = ET.Element("TypeDefinitions")
    for tname in sorted(used_types):
        quantity, unit = used_types[tname]
        st = ET.SubElement(td, "SimpleType", name=tname)
        real = ET.SubElement(st, "Real", quantity=quantity, unit=unit)
        if unit in DISPLAY_UNITS:
            real.set("displayUnit", DISPLAY_UNITS[unit][0])
    return td


def _model_structure(spec: FmuSpec, svs: list):
    """The ModelStructure element: the outputs and the initial unknowns, each with the dependencies the spec
    gives (indices into ModelVariables, 1-based)."""
    names = [sv.get("name") for sv in svs]
    causality = {v["name"]: v["causality"] for v in spec.variables}
    index = {n: i + 1 for i, n in enumerate(names)}
    ms = ET.Element("ModelStructure")

    def unknown(parent, name, deps):
        attrs = {"index": str(index[name])}
        if deps is not None:
            attrs["dependencies"] = " ".join(str(index[d]) for d in sorted(deps, key=index.__getitem__))
            if deps:
                attrs["dependenciesKind"] = " ".join("dependent" for _ in deps)
        ET.SubElement(parent, "Unknown", attrs)

    outputs = [n for n in names if causality[n] == "output"]
    if outputs:
        oe = ET.SubElement(ms, "Outputs")
        for n in outputs:
            unknown(oe, n, spec.output_dependencies.get(n))
    initial = [sv.get("name") for sv in svs
               if _initial_unknown(sv.get("causality", "local"), sv.get("variability", "continuous"),
                                   sv.get("initial"))]
    if initial:
        ie = ET.SubElement(ms, "InitialUnknowns")
        for n in initial:
            unknown(ie, n, spec.initial_dependencies.get(n))
    return ms


def _put_in_order(root, new: dict, fmu: str) -> None:
    """Put root's children in the schema's order (``_TOP_ORDER``), with the ``new`` elements (tag -> element, or
    None to leave it out) in their places; RuntimeError for an element the order does not know."""
    children = list(root)
    for el in children:
        root.remove(el)
    by_tag: dict[str, list] = {}
    for el in children:
        by_tag.setdefault(el.tag, []).append(el)
    for tag in _TOP_ORDER:
        if tag in new:
            if new[tag] is not None:
                root.append(new[tag])
        else:
            root.extend(by_tag.pop(tag, []))
    if by_tag:
        raise RuntimeError(f"{fmu}: unexpected modelDescription elements {sorted(by_tag)}")


_FIXED_DATE = (1980, 1, 1, 0, 0, 0)
#: The FMU's guid again, where the slave finds it to check the host's fmuGUID.
GUID_ENTRY = "resources/guid.txt"


def rezip_fmu(fmu: Path, md_transform, extra: dict[str, bytes] | None = None, keep=lambda name: True) -> str:
    """Rewrite ``fmu`` in place, deterministically: sorted entries, fixed dates and permissions, no
    bytecode; entries for which ``keep(name)`` is false dropped, ``extra`` entries added; guid =
    uuid5 of a hash of all entries, also written to ``GUID_ENTRY`` (hosts such as fmpy's simulate_fmu
    unzip only binaries/ and resources/, so the slave reads the guid it checks from there). Returns the
    guid.

    Parameters
    ----------
    fmu : Path
        The FMU to rewrite.
    md_transform : callable
        bytes → bytes, applied to modelDescription.xml (guid placeholder kept).
    extra : dict, optional
        Entry name → content to add.
    keep : callable
        Entry name → whether to keep it.

    Returns
    -------
    str
        The guid.
    """
    with zipfile.ZipFile(fmu) as z:
        entries = {n: z.read(n) for n in z.namelist()
                   if not n.endswith("/") and "__pycache__" not in n and not n.endswith(".pyc") and keep(n)}
    entries.update(extra or {})
    md = md_transform(entries["modelDescription.xml"])
    h = hashlib.sha256()
    for n in sorted(entries):
        h.update(n.encode())
        h.update(md if n == "modelDescription.xml" else entries[n])
    guid = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "acrobike:" + h.hexdigest())) + "}"
    entries["modelDescription.xml"] = md.replace(f'guid="{_PLACEHOLDER_GUID}"'.encode(), f'guid="{guid}"'.encode(), 1)
    entries[GUID_ENTRY] = guid.encode() + b"\n"  # derived from the hash, so not part of it
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        for n in sorted(entries):
            zi = zipfile.ZipInfo(n, date_time=_FIXED_DATE)
            zi.compress_type = zipfile.ZIP_DEFLATED
            zi.create_system = 3
            zi.external_attr = (0o100755 if n.startswith("binaries/") else 0o100644) << 16
            z.writestr(zi, entries[n], compresslevel=9)
    tmp = fmu.with_suffix(".fmu.tmp")
    tmp.write_bytes(buf.getvalue())
    tmp.replace(fmu)
    return guid
