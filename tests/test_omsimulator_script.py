"""The OMSimulator script make_ssp writes beside an .ssp: valid Python that builds the .ssp's system
(its FMUs, parameters, connections, base step and stop time) through OMSimulator's Python API.
OMSimulator is not installed here: a fake module records the calls the script makes."""

from __future__ import annotations

import runpy
import sys
import types
import zipfile

import pytest
from lxml import etree

from orchestrator.config.scenario import load_scenario
from orchestrator.config.ssp import NS, make_ssp, omsimulator_script_path

SYSTEM = "acrobike.root"


class _Recorder:
    """OMSimulator() of the fake module: every call recorded as (name, *args), status 0."""

    system_wc = 2
    calls: list = []

    def __getattr__(self, name):
        def call(*args):
            _Recorder.calls.append((name, *args))
            return 0

        return call


def _ssd_truth(ssp):
    """What the .ssp says, read from its XML (not through orchestrator.config.ssp): FMUs, typed parameters,
    connections, base step, stop time."""
    with zipfile.ZipFile(ssp) as zf:
        root = etree.fromstring(zf.read("SystemStructure.ssd"))
    convert = {"Real": float, "Integer": int, "Boolean": lambda text: text == "true"}
    fmus, parameters = {}, {}
    for comp in root.iterfind(".//ssd:Component", NS):
        fmus[comp.get("name")] = comp.get("source")
        for p in comp.iterfind(".//ssv:Parameter", NS):
            (typed,) = list(p)
            kind = etree.QName(typed).localname
            parameters[f"{SYSTEM}.{comp.get('name')}.{p.get('name')}"] = (kind, convert[kind](typed.get("value")))
    connections = {(f"{SYSTEM}.{c.get('startElement')}.{c.get('startConnector')}",
                    f"{SYSTEM}.{c.get('endElement')}.{c.get('endConnector')}")
                   for c in root.iterfind(".//ssd:Connection", NS)}
    experiment = root.find("ssd:DefaultExperiment", NS)
    base = float(experiment.find(".//osp:FixedStepAlgorithm", NS).get("baseStepSize"))
    return fmus, parameters, connections, base, float(experiment.get("stopTime"))


@pytest.mark.parametrize("name", ["default", "fig4_04_1khz"])
def test_the_omsimulator_script_builds_the_system_of_the_ssp(name, fmu_dir, tmp_path, monkeypatch):
    scenario = load_scenario(name)
    scenario.stop_time = 0.5
    ssp = make_ssp(scenario, fmu_dir, tmp_path / f"{name}.ssp")
    script = omsimulator_script_path(ssp)
    assert script == tmp_path / f"{name}_omsimulator.py"
    compile(script.read_text(encoding="utf-8"), str(script), "exec")  # valid Python

    fake = types.ModuleType("OMSimulator")
    fake.OMSimulator = _Recorder
    monkeypatch.setitem(sys.modules, "OMSimulator", fake)
    monkeypatch.setattr(sys, "argv", [str(script)])
    _Recorder.calls = []
    runpy.run_path(str(script), run_name="__main__")
    calls = _Recorder.calls
    fmus, parameters, connections, base, stop = _ssd_truth(ssp)
    assert len(fmus) >= 2 and len(parameters) > 20 and len(connections) >= 5

    unpacked = tmp_path / f"{name}_omsimulator"
    added = {c[1]: c[2] for c in calls if c[0] == "addSubModel"}
    assert added == {f"{SYSTEM}.{k}": str(unpacked / v) for k, v in fmus.items()}
    with zipfile.ZipFile(ssp) as zf:
        for source in fmus.values():
            assert (unpacked / source).read_bytes() == zf.read(source), "the .ssp's own FMUs"
    assert {c[1:] for c in calls if c[0] == "addConnection"} == connections
    assert len([c for c in calls if c[0] == "addConnection"]) == len(connections)
    setters = {c[1]: (c[0][3:], c[2]) for c in calls if c[0] in ("setReal", "setInteger", "setBoolean")}
    assert setters == parameters
    assert all(type(value) is type(parameters[cref][1]) for cref, (_, value) in setters.items())
    assert ("addSystem", SYSTEM, 2) in calls  # oms_system_wc
    assert ("setFixedStepSize", SYSTEM, base) in calls and ("setStopTime", "acrobike", stop) in calls
    assert stop == 0.5 and base == scenario.rates.base
    assert ("setResultFile", "acrobike", str(tmp_path / f"{name}_omsimulator.csv"), 100) in calls
    order = [c[0] for c in calls if c[0] in ("newModel", "instantiate", "setReal", "initialize", "simulate",
                                              "terminate", "delete")]
    assert order[0] == "newModel" and order[1] == "instantiate" and order[-4:] == [
        "initialize", "simulate", "terminate", "delete"]
    assert set(order[2:-4]) == {"setReal"}


def test_a_failing_call_stops_the_script_with_its_status(fmu_dir, tmp_path, monkeypatch):
    ssp = make_ssp(load_scenario("default"), fmu_dir, tmp_path / "default.ssp")

    class Refusing(_Recorder):
        def __getattr__(self, name):
            return (lambda *args: 3) if name == "initialize" else super().__getattr__(name)

    fake = types.ModuleType("OMSimulator")
    fake.OMSimulator = Refusing
    monkeypatch.setitem(sys.modules, "OMSimulator", fake)
    monkeypatch.setattr(sys, "argv", ["script", str(tmp_path / "elsewhere.csv")])
    _Recorder.calls = []
    with pytest.raises(SystemExit, match="OMSimulator: initialize returned status 3"):
        runpy.run_path(str(omsimulator_script_path(ssp)), run_name="__main__")
    assert "simulate" not in [c[0] for c in _Recorder.calls]
    assert ("setResultFile", "acrobike", str(tmp_path / "elsewhere.csv"), 100) in _Recorder.calls
