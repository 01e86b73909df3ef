"""The FMU files: valid, self-describing, reproducible, self-contained."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest

import fmus.build
from fmus.build import BUILD_INFO, FMU_NAMES, build_all, is_stale, source_hash


def _md(path: Path) -> ET.Element:
    with zipfile.ZipFile(path) as z:
        return ET.fromstring(z.read("modelDescription.xml"))


@pytest.mark.parametrize("name", FMU_NAMES)
def test_validate_fmu_reports_nothing(fmu_paths, name):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fmu_paths[name])) == []


@pytest.mark.parametrize("name", FMU_NAMES)
def test_model_description_is_complete(fmu_paths, name):
    root = _md(fmu_paths[name])
    units = {u.get("name") for u in root.find("UnitDefinitions")}
    assert root.find("DefaultExperiment").get("stepSize")
    cs = root.find("CoSimulation")
    assert cs.get("canGetAndSetFMUstate") == cs.get("canSerializeFMUstate") == "true"
    assert cs.get("canBeInstantiatedOnlyOncePerProcess") == "false"
    for sv in root.find("ModelVariables"):
        assert sv.get("description"), sv.get("name")
        real = sv.find("Real")
        if real is not None:
            assert real.get("unit") in units, sv.get("name")
    structure = root.find("ModelStructure")
    outputs = [sv for sv in root.find("ModelVariables") if sv.get("causality") == "output"]
    assert len(structure.find("Outputs")) == len(outputs)
    assert all(u.get("dependencies") == "" for u in structure.find("Outputs"))  # no direct feed-through
    assert len(structure.find("InitialUnknowns")) >= len(outputs)


def test_public_variable_names(fmu_paths):
    names = {n: {sv.get("name"): sv for sv in _md(p).find("ModelVariables")} for n, p in fmu_paths.items()}
    plant, motor, sup = names["BicycleAcrobot"], names["DCMotorDrive"], names["Supervisor"]
    assert [n for n, sv in plant.items() if sv.get("causality") == "input"] == ["tau", "tau_d"]
    assert [n for n, sv in plant.items() if sv.get("causality") == "output"] == [
        "theta_b", "theta_p", "omega_b", "omega_p", "at_limit_b", "at_limit_p", "energy"]
    assert {"m_b", "m_p", "r_b", "r_p", "l", "I_b", "I_p", "g", "theta_b_lim", "theta_p_lim", "limit_model",
            "theta_b0", "theta_p0", "omega_b0", "omega_p0", "max_substep"} <= set(plant)
    assert [n for n, sv in motor.items() if sv.get("causality") == "input"] == ["tau_ref", "omega_p"]
    assert [n for n, sv in motor.items() if sv.get("causality") == "output"] == ["tau", "i_a", "v_a", "omega_m"]
    assert motor["reflected_inertia"].get("causality") == "calculatedParameter"
    assert motor["T_s"].find("Real").get("start") == "0.0001"
    inputs = [n for n, sv in sup.items() if sv.get("causality") == "input"]
    assert inputs == ["theta_b", "theta_p", "omega_b", "omega_p"]
    assert [n for n, sv in sup.items() if sv.get("causality") == "output"] == ["tau_ref", "mode"]
    assert {"strategy", "K_1", "K_2", "K_3", "K_4", "kp", "kd", "u0_mode", "u0_gain", "alpha", "beta_1", "beta_2",
            "roa_b", "roa_p", "tau_max", "sample_period", "m_b", "m_p"} <= set(sup)
    assert sup["sample_period"].find("Real").get("start") == "0.001"


def test_each_fmu_bundles_its_code_under_its_own_names(fmu_paths):
    packages, modules = set(), set()
    for path in fmu_paths.values():
        with zipfile.ZipFile(path) as z:
            info = json.loads(z.read(BUILD_INFO))
            assert info["source_sha256"] == source_hash()
            assert z.read("resources/slavemodule.txt").decode() == info["slave_module"]
            assert not [n for n in z.namelist() if n.endswith(".pyc")]
        packages.add(info["private_package"])
        modules.add(info["slave_module"])
    assert len(packages) == len(modules) == len(FMU_NAMES)


def test_build_is_reproducible_and_staleness(fmu_dir, tmp_path, monkeypatch):
    out = build_all(tmp_path / "again")
    for path in out.values():
        assert hashlib.sha256(path.read_bytes()).digest() == hashlib.sha256((fmu_dir / path.name).read_bytes()).digest()
    assert not is_stale(tmp_path / "again")
    (tmp_path / "again" / "Supervisor.fmu").unlink()
    assert is_stale(tmp_path / "again")
    assert is_stale(tmp_path / "missing")
    # the same sources elsewhere give the same hash; one changed character makes the FMUs stale
    copy = _checkout_copy(tmp_path / "checkout")
    monkeypatch.setattr(fmus.build, "ROOT", copy)
    assert not is_stale(fmu_dir)
    source = copy / "plant" / "dynamics.py"
    source.write_text(source.read_text().replace("return kernels.mass_terms(", "return  kernels.mass_terms(", 1))
    assert is_stale(fmu_dir)


def test_the_export_library_does_not_depend_on_where_its_source_lives(fmu_paths, tmp_path):
    """fmi2_slave.c copied to a deeper folder and compiled there: the bytes of the library in this
    checkout's FMUs, and no folder's name in them (before: the source's absolute path, so that FMU
    bytes and GUIDs changed with the checkout's location)."""
    from fmus.library import SOURCE, compile_library

    source = tmp_path / "somewhere" / "much" / "deeper" / "csrc" / SOURCE.name
    source.parent.mkdir(parents=True)
    source.write_bytes(SOURCE.read_bytes())
    built = compile_library(tmp_path / "lib.so", source=source).read_bytes()
    with zipfile.ZipFile(fmu_paths["Sensors"]) as z:
        assert built == z.read("binaries/linux64/Sensors.so")
    assert str(tmp_path).encode() not in built and str(fmus.build.ROOT).encode() not in built
    assert b"/csrc/" not in built


def _checkout_copy(where: Path) -> Path:
    """The sources the FMUs are built from, copied to ``where``."""
    import shutil

    for d in ("plant", "motor", "controller", "fmus"):
        shutil.copytree(Path(fmus.build.ROOT) / d, where / d, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(Path(fmus.build.ROOT) / "pyproject.toml", where / "pyproject.toml")
    return where


@pytest.mark.slow
def test_fmus_built_in_two_checkouts_elsewhere_are_the_same_bytes(fmu_dir, tmp_path):
    """`python -m fmus.build` run in two copies of the sources at other paths: the five FMUs are
    byte-identical to each other and to this checkout's, GUIDs included."""
    outs = []
    for where in ("one", "two/at/another/depth"):
        copy = _checkout_copy(tmp_path / where)
        r = subprocess.run([sys.executable, "-m", "fmus.build", "--out", str(copy / "out")], cwd=copy,
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr[-2000:]
        outs.append(copy / "out")
    for name in FMU_NAMES:
        data = [(d / f"{name}.fmu").read_bytes() for d in (*outs, fmu_dir)]
        assert data[0] == data[1] == data[2], name
        assert _md(outs[0] / f"{name}.fmu").get("guid") == _md(fmu_dir / f"{name}.fmu").get("guid")


def test_build_refuses_a_file_as_output(tmp_path):
    f = tmp_path / "file"
    f.write_text("")
    with pytest.raises(ValueError, match="not a directory"):
        build_all(f)


def test_fmus_run_without_the_project_python_control_or_pythonfmu(fmu_paths, tmp_path):
    """In a process where plant, motor, controller, control and pythonfmu cannot be imported, from
    another directory: the FMUs bring their own code and pythonfmu's runtime modules."""
    script = textwrap.dedent(f"""
        import sys
        class Block:
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] in ("plant", "motor", "controller", "control", "orchestrator"):
                    raise ImportError("blocked: " + name)
                if name == "pythonfmu":  # as if not installed; the FMU's own copy may still load
                    raise ImportError("blocked: " + name)
        sys.meta_path.insert(0, Block())
        sys.path.insert(0, {str(Path(fmus.build.__file__).parent.parent)!r})
        from fmus.host import Fmu
        paths = {dict((k, str(v)) for k, v in fmu_paths.items())!r}
        p = Fmu(paths["BicycleAcrobot"], "p").init({{"theta_b0": 0.005}})
        s = Fmu(paths["Supervisor"], "s").init({{"strategy": 5}})
        m = Fmu(paths["DCMotorDrive"], "m").init()
        t = 0.0
        for k in range(50):
            s.set(theta_b=p.get("theta_b"), theta_p=p.get("theta_p"),
                  omega_b=p.get("omega_b"), omega_p=p.get("omega_p"))
            assert s.step(t, 1e-3) == 0, s.log
            m.set(tau_ref=s.get("tau_ref"), omega_p=p.get("omega_p"))
            for j in range(10):
                assert m.step(t + j * 1e-4, 1e-4) == 0, m.log
            p.set(tau=m.get("tau"))
            assert p.step(t, 1e-3) == 0, p.log
            t += 1e-3
        assert not any(k.split(".")[0] in ("plant", "motor", "controller", "control") for k in sys.modules)
        print("ok", p.get("theta_b"))
        for f in (p, s, m):
            f.close()
    """)
    r = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.startswith("ok")


def test_docs_table_is_current():
    from fmus.docs import render

    doc = Path(fmus.build.ROOT) / "docs" / "fmus.md"
    assert doc.read_text(encoding="utf-8") == render(), "docs/fmus.md is out of date: run python -m fmus.docs"


@pytest.mark.parametrize("name", FMU_NAMES)
def test_run_alone_each_fmu_does_what_docs_fmus_md_shows(fmu_paths, name):
    """fmpy.simulate_fmu with every default gives the numbers of the 'Run alone' table (the
    Python models' run) within 1e-9, and each run shows something happening."""
    import fmpy

    from fmus.docs import STANDALONE, standalone_run

    result = fmpy.simulate_fmu(str(fmu_paths[name]))
    expected = standalone_run(name)
    for t, values in expected:
        row = result[np.argmin(np.abs(result["time"] - t))]
        assert row["time"] == pytest.approx(t, abs=1e-12)
        for output, value in values.items():
            assert row[output] == pytest.approx(value, rel=1e-9, abs=1e-12), (t, output)
    first, last = expected[0][1], expected[-1][1]
    changed = [n for n in STANDALONE[name][0] if abs(last[n] - first[n]) > 1e-3]
    assert len(changed) >= 2, f"{name} run alone shows flat lines"
