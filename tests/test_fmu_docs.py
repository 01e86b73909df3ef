"""docs/fmus.md: written from docs/fmus.in.md, its value references those of the FMUs; each output
declared once in fmus/variables.py and read from the object the FMU wraps."""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
import zipfile

import pytest

from fmus.build import FMU_NAMES, ROOT

DOC = ROOT / "docs" / "fmus.md"
TEMPLATE = ROOT / "docs" / "fmus.in.md"


def _value_references(fmu) -> dict[str, int]:
    with zipfile.ZipFile(fmu) as z:
        md = ET.fromstring(z.read("modelDescription.xml"))
    return {sv.get("name"): int(sv.get("valueReference")) for sv in md.iter("ScalarVariable")}


def test_docs_fmus_md_has_every_marker_of_the_template_filled():
    """(tests/test_fmu_build.py checks that docs/fmus.md is what fmus.docs.render writes from the template.)"""
    template, doc = TEMPLATE.read_text(encoding="utf-8"), DOC.read_text(encoding="utf-8")
    assert len(re.findall(r"\{\{ table: ", template)) == 11
    assert "{{" not in doc and "}}" not in doc
    assert doc.count("\n| `") > 150  # the variable tables' rows


def test_every_value_reference_in_docs_fmus_md_is_the_plant_fmus(fmu_paths):
    """The refusal messages quote BicycleAcrobot's value references: each 'value reference N (name)'
    and 'value reference N = ...' is that variable's in the built modelDescription.xml, and 'valid: 0..N'
    its highest."""
    vrs = _value_references(fmu_paths["BicycleAcrobot"])
    text = DOC.read_text(encoding="utf-8")
    named = re.findall(r"value reference (\d+) \((\w+)\)", text)
    assert len(named) == 4
    for vr, name in named:
        assert int(vr) == vrs[name], name
    assert re.findall(r"value reference (\d+) = 2147483648", text) == [str(vrs["limit_model"])]
    assert re.findall(r"does not exist in BicycleAcrobot \(valid: 0\.\.(\d+)\)", text) == [str(max(vrs.values()))]


def test_the_template_types_no_value_reference_of_a_variable():
    """A value reference in docs/fmus.in.md is a marker, or one beyond every FMU's (the example of an
    unknown one)."""
    from fmus.variables import all_specs

    last = max(len(s.variables) - 1 for s in all_specs().values())
    text = TEMPLATE.read_text(encoding="utf-8")
    typed = [int(n) for n in re.findall(r"value reference (\d+)", text)]
    assert typed == [999]
    assert all(n > last for n in typed)
    assert len(re.findall(r"\{\{ vr: ", text)) == 5


def test_fill_replaces_the_markers_from_the_specs():
    from fmus.docs import fill

    text = fill("{{ vr: BicycleAcrobot.theta_b }} {{ vr: DCMotorDrive.tau }} {{ last_vr: Sensors }} "
                "{{ experiment: DCMotorDrive.stepSize }} {{ value: drive_max_samples }}")
    assert text == "2 2 18 0.0001 100000"


@pytest.mark.parametrize("marker", ["{{ vr: BicycleAcrobot.nothing }}", "{{ vr: Plant.theta_b }}",
                                    "{{ table: alone Plant }}", "{{ colour: BicycleAcrobot }}",
                                    "{{ value: nothing }}"])
def test_fill_refuses_a_marker_it_does_not_know(marker):
    from fmus.docs import fill

    with pytest.raises(ValueError, match="no FMU|no variable|unknown"):
        fill(marker)


@pytest.mark.parametrize("name", FMU_NAMES)
def test_every_output_is_read_from_the_wrapped_object(name):
    """Each output's ``read`` finds a number on the object the FMU wraps, at the start and after the
    DefaultExperiment; the Real ones finite, the Integer ones integers."""
    from fmus._runtime.outputs import reader
    from fmus.docs import standalone_objects
    from fmus.variables import all_specs

    spec = all_specs()[name]
    outputs = [v for v in spec.variables if v["causality"] == "output"]
    assert outputs and all("read" in v for v in outputs)
    assert not any("read" in v for v in spec.variables if v["causality"] != "output")
    objects = list(standalone_objects(spec))
    for t, source in (objects[0], objects[-1]):
        for v in outputs:
            value = reader(v["read"])(source)
            if v["type"] == "Real":
                assert math.isfinite(value), (t, v["name"])
            else:
                assert value == int(value), (t, v["name"])


def test_reader_reads_an_attribute_or_an_element_of_one():
    from types import SimpleNamespace

    from fmus._runtime.outputs import reader

    obj = SimpleNamespace(tau=1.5, x=(0.1, 0.2, 0.3))
    assert reader(("tau",))(obj) == 1.5
    assert reader(("x", 2))(obj) == 0.3
    with pytest.raises(ValueError, match="expected"):
        reader(("x", 1, 2))


def test_only_an_output_has_a_read():
    from fmus.variables import FmuSpec

    spec = FmuSpec("X", "test", (), "x_model")
    spec.add("y", "Real", "output", "continuous", None, "m", "an output")
    assert spec.variables[0]["read"] == ("y",)
    with pytest.raises(ValueError, match="only an output"):
        spec.add("p", "Real", "parameter", "fixed", 1.0, "m", "a parameter", (0.0, 2.0), read=("p",))


def _example(text: str, case: str) -> str:
    """The logged example of one row of docs/fmus.md's refusal table."""
    row = next(line for line in text.splitlines() if line.startswith(f"| {case} |"))
    return re.search(r"`([^`]+)`", row.split(" | ")[2]).group(1)


def test_the_refusals_docs_fmus_md_quotes_are_what_the_plant_fmu_logs(load):
    """Each example message with a value reference, made on BicycleAcrobot.fmu: the same text."""
    from fmpy.fmi1 import FMICallException

    from conftest import last_error

    text = DOC.read_text(encoding="utf-8")
    f = load("BicycleAcrobot")

    def check(case, call, *args):
        with pytest.raises(FMICallException):
            call(*args)
        assert last_error(f) == _example(text, case), case

    check("a parameter outside its declared min/max", f.fmu.setReal, [f.vr("max_substep")], [1e-300])
    f.init()
    check("unknown value reference", f.fmu.getReal, [999])
    check("wrong type", f.fmu.getReal, [f.vr("at_limit_b")])
    check("setting an output or calculated parameter", f.fmu.setReal, [f.vr("theta_b")], [0.0])
    check("a fixed parameter after exitInitializationMode", f.fmu.setReal, [f.vr("m_p")], [5.0])
