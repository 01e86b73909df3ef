"""A plain fmpy host stepping the plant until SIGINT: the KeyboardInterrupt must reach this
script (not vanish inside the FMU), the FMU must stay usable, and the exit must be clean.

The interrupt may land in this script after the FMU took a step and before ``t += h``; the host then
asks the FMU where it is (fmi2LastSuccessfulTime), as the standard has it, and steps on from there.

usage: interrupt.py FMU_DIR   (prints "stepping" once running; the parent then sends SIGINT)
"""

import math
import sys

from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2LastSuccessfulTime

from common import load

plant, vr, _ = load(sys.argv[1], "BicycleAcrobot", "plant")
plant.setupExperiment(startTime=0.0)
plant.enterInitializationMode()
plant.setReal([vr["theta_p0"]], [0.5])
plant.exitInitializationMode()
t, h = 0.0, 1e-3
print("stepping", flush=True)
failed = []
try:
    while t < 600.0:
        plant.setReal([vr["tau"]], [20.0 * math.sin(5 * t)])
        try:
            plant.doStep(t, h)
            t += h
        except FMICallException as exc:  # the interrupted step: refused, the clock unchanged
            failed.append(exc.status)
except KeyboardInterrupt:
    t = plant.getRealStatus(fmi2LastSuccessfulTime)
    plant.doStep(t, h)  # the instance still steps from where it was (raises if refused)
    print(f"interrupted at t = {t:.3f} s; failed calls {failed}; it still steps", flush=True)
plant.terminate()
plant.fmi2FreeInstance(plant.component)
