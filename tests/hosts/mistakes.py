"""A careless host: wrong value references, wrong types, setting outputs, then carry on.

Every mistake must return fmi2Error (3) with a logged message naming the reference, and the
instance must go on working: later steps, terminate, free and exit.
usage: mistakes.py FMU_DIR
"""

import gc
import sys

from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

from common import NAMES, check, integers, load, reals, status, vrs

fmu_dir = sys.argv[1]
messages = []


def logger(env, instance, status_, category, message):
    messages.append((instance.decode(), status_, message.decode()))


cb = fmi2CallbackFunctions()
cb.logger = fmi2CallbackLoggerTYPE(logger)
for name in NAMES:
    f, vr, _ = load(fmu_dir, name, name, callbacks=cb)
    fn, c = f._functions, f.component
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    real_out = {"BicycleAcrobot": "theta_b", "DCMotorDrive": "tau", "Supervisor": "tau_ref",
                "Sensors": "theta_b_m", "TorqueActuator": "tau"}[name]
    integer = {"BicycleAcrobot": "at_limit_b", "DCMotorDrive": "control_mode", "Supervisor": "mode",
               "Sensors": "delay", "TorqueActuator": "seed"}[name]
    cases = [
        ("getReal", fn["fmi2GetReal"], vrs(9999), "value reference 9999"),
        ("getReal of an Integer", fn["fmi2GetReal"], vrs(vr[integer]), f"({integer}) is Integer, not Real"),
        ("getInteger of a Real", fn["fmi2GetInteger"], vrs(vr[real_out]), f"({real_out}) is Real, not Integer"),
        ("setReal on an output", fn["fmi2SetReal"], vrs(vr[real_out]), f"({real_out}) is an output"),
        ("setReal", fn["fmi2SetReal"], vrs(4000000000), "value reference 4000000000"),
        ("getInteger", fn["fmi2GetInteger"], vrs(777), "value reference 777"),
    ]
    for what, call, refs, expected in cases:
        messages.clear()
        s = status(call, c, refs, 1, integers(1) if what.startswith("getInteger") else reals(1))
        gc.collect()
        check(s == 3, f"{name} {what}: status {s}, expected 3 (error)")
        check(any(expected in m[2] and m[0] == name for m in messages), f"{name} {what}: messages {messages}")
    h = 1e-4 if name == "DCMotorDrive" else 1e-3
    for k in range(20):
        check(status(fn["fmi2DoStep"], c, k * h, h, 1) == 0, f"{name}: doStep after the mistakes")
    check(status(fn["fmi2Terminate"], c) == 0, f"{name}: terminate")
    fn["fmi2FreeInstance"](c)
gc.collect()
print("done", flush=True)
