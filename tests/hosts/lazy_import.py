"""A plain fmpy host that deletes the unzipped copy of an FMU it is done with, as fmpy's
simulate_fmu does, then instantiates the FMU again from a new copy and imports a module of the
FMU's private package that no call has imported yet (what ``from . import x`` inside a function
does when it first runs).

usage: lazy_import.py FMU_DIR NAME MODULE (MODULE relative to the private package: plant.linearize)
Prints "imported <module> from <file>" and exits 0, or the error and exits 3.
"""

import importlib
import json
import shutil
import sys
import zipfile

from fmpy import extract

from common import load

fmu_dir, name, module = sys.argv[1], sys.argv[2], sys.argv[3]
first = extract(f"{fmu_dir}/{name}.fmu")
f, _, _ = load(fmu_dir, name, "first", unzipdir=first)
f.setupExperiment(startTime=0.0)
f.enterInitializationMode()
f.exitInitializationMode()
f.doStep(0.0, 1e-3)
f.terminate()
f.freeInstance()
shutil.rmtree(first)

second = extract(f"{fmu_dir}/{name}.fmu")
g, _, _ = load(fmu_dir, name, "second", unzipdir=second)
with zipfile.ZipFile(f"{fmu_dir}/{name}.fmu") as z:
    package = json.loads(z.read("resources/acrobike_build.json"))["private_package"]
parent, _, child = f"{package}.{module}".rpartition(".")
if f"{parent}.{child}" in sys.modules or parent not in sys.modules:
    print(f"FAILED: {module} is imported already, or its package is not", flush=True)
    sys.exit(3)
try:
    mod = importlib.import_module("." + child, parent)
except ImportError as exc:
    print(f"FAILED: {type(exc).__name__}: {exc}", flush=True)
    sys.exit(3)
g.freeInstance()
shutil.rmtree(second)
print(f"imported {mod.__name__} from {mod.__file__}", flush=True)
