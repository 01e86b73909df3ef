"""The plant FMU asked to step compiled in a Python without numba: it logs why and steps as Python.

usage: without_numba.py FMU_DIR
Two instances, compiled = true and false, from a swing of the pendulum into its stop; their outputs after
each of 1000 steps must be equal, and the compiled one must have logged one warning naming numba.
"""

import math
import sys

sys.modules["numba"] = None  # import numba raises ImportError, as in a Python without it

from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE  # noqa: E402

from common import check, load  # noqa: E402

fmu_dir = sys.argv[1]
received = {}
keep = []


def callbacks(tag):
    def logger(env, instance, status_, category, message):
        received.setdefault(tag, []).append((status_, message.decode()))

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    keep.append((cb, logger))
    return cb


outputs = {}
unzipdir = None
for tag, compiled in (("python", False), ("asked_compiled", True)):
    f, vr, unzipdir = load(fmu_dir, "BicycleAcrobot", tag, unzipdir=unzipdir, callbacks=callbacks(tag),
                           logging_on=True)
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.setBoolean([vr["compiled"]], [compiled])
    f.setReal([vr["theta_p0"]], [1.5])
    f.exitInitializationMode()
    names = ("theta_b", "theta_p", "omega_b", "omega_p")
    rows = []
    for k in range(1000):
        f.setReal([vr["tau"]], [2.0 * math.sin(0.01 * k)])
        f.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
        rows.append(tuple(f.getReal([vr[n] for n in names])) + tuple(f.getInteger([vr["at_limit_p"]])))
    outputs[tag] = rows
    f.terminate()
    f.freeInstance()

check(outputs["python"] == outputs["asked_compiled"], "the two instances' outputs differ")
check(any(r[4] != 0 for r in outputs["python"]), "the pendulum never reached its stop: the run tests too little")
warnings = [m for s, m in received.get("asked_compiled", []) if s == 1]
check(len(warnings) == 1 and "numba" in warnings[0], f"compiled instance logged {received.get('asked_compiled')}")
check(not received.get("python"), f"the Python instance logged {received.get('python')}")
print("done", flush=True)
