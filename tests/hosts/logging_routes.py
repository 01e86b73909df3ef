"""Five instances of the three FMUs, each FMU extracted once and shared by its instances.

Each instance's messages must reach the callback it was instantiated with; freeing one
instance (and dropping its callbacks) must not affect the others.
usage: logging_routes.py FMU_DIR plain|project [PROJECT_ROOT]
  plain:   each instance gets a ctypes logger of its own
  project: each instance gets fmus.host.make_callbacks (what the acrobike master uses)
"""

import gc
import math
import sys

from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

from common import check, load, status

fmu_dir, kind = sys.argv[1], sys.argv[2]
received = {}
keep = {}


def callbacks(tag):
    if kind == "project":
        sys.path.insert(0, sys.argv[3])
        from fmus.host import make_callbacks

        sink = received.setdefault(tag, [])
        cb = make_callbacks(sink)
        keep[tag] = cb
        return cb

    def logger(env, instance, status_, category, message):
        received.setdefault(tag, []).append((instance.decode(), message.decode()))

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    keep[tag] = (cb, logger)
    return cb


def messages(tag):
    """(instance name, text) of the messages the callbacks of ``tag`` received."""
    return [(m[0], m[-1]) for m in received.get(tag, [])]


plan = [("BicycleAcrobot", "plant1", "tau"), ("DCMotorDrive", "drive1", "tau_ref"),
        ("BicycleAcrobot", "plant2", "tau"), ("Supervisor", "ctrl1", "theta_b"),
        ("DCMotorDrive", "drive2", "omega_p")]
unzipped = {}
instances = {}
for model, tag, nan_input in plan:
    f, vr, unzipped[model] = load(fmu_dir, model, tag, unzipdir=unzipped.get(model), callbacks=callbacks(tag))
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    instances[tag] = (f, vr, nan_input, 1e-4 if model == "DCMotorDrive" else 1e-3)


def provoke(tag):
    """A NaN input and a doStep: the FMU logs why it discards the step."""
    f, vr, nan_input, h = instances[tag]
    f.setReal([vr[nan_input]], [math.nan])
    s = status(f._functions["fmi2DoStep"], f.component, 0.0, h, 1)
    check(s == 2, f"{tag}: status {s}, expected 2 (discard)")
    f.setReal([vr[nan_input]], [0.0])


order = [tag for _, tag, _ in plan]
for tag in order:
    provoke(tag)
for tag in order:
    got = messages(tag)
    check(len(got) == 1 and got[0][0] == tag and f"input {instances[tag][2]}" in got[0][1],
          f"{tag} received {got}")
last = order[-1]
f = instances.pop(last)[0]
f.terminate()
f.fmi2FreeInstance(f.component)
del keep[last]
gc.collect()
for sink in received.values():
    sink.clear()
for tag in order[:-1]:
    provoke(tag)
for tag in order[:-1]:
    check([m[0] for m in messages(tag)] == [tag], f"after freeing {last}: {tag} received {messages(tag)}")
for f, *_ in instances.values():
    f.terminate()
    f.freeInstance()
print("done", flush=True)
