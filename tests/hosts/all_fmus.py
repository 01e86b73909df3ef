"""A plain fmpy host: the four FMUs at once, in a closed loop for 0.2 s (plant -> sensors with their
start values -> supervisor -> drive -> plant), then exit.

usage: all_fmus.py FMU_DIR unload|free|keep
  unload: terminate, fmi2FreeInstance and unload the library (fmpy's freeInstance)
  free:   terminate and fmi2FreeInstance, the library stays loaded (as most C hosts do)
  keep:   exit without terminate or fmi2FreeInstance
"""

import math
import sys

from common import load

fmu_dir, mode = sys.argv[1], sys.argv[2]
plant, pv, _ = load(fmu_dir, "BicycleAcrobot", "plant")
drive, dv, _ = load(fmu_dir, "DCMotorDrive", "drive")
ctrl, cv, _ = load(fmu_dir, "Supervisor", "ctrl")
sensors, sv, _ = load(fmu_dir, "Sensors", "sensors")
fmus = (plant, drive, ctrl, sensors)
for f in fmus:
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
plant.setReal([pv["theta_b0"], pv["theta_p0"]], [math.radians(0.5), math.radians(1.0)])
for f in fmus:
    f.exitInitializationMode()
states = ("theta_b", "theta_p", "omega_b", "omega_p")
for k in range(200):  # 1 ms sensors and control, 0.1 ms drive and plant
    t = k * 1e-3
    sensors.setReal([sv[n] for n in states], plant.getReal([pv[n] for n in states]))
    sensors.doStep(t, 1e-3)
    ctrl.setReal([cv[n] for n in states], sensors.getReal([sv[n + "_m"] for n in states]))
    ctrl.doStep(t, 1e-3)
    for j in range(10):
        tj = t + j * 1e-4
        drive.setReal([dv["tau_ref"], dv["omega_p"]], [ctrl.getReal([cv["tau_ref"]])[0],
                                                       plant.getReal([pv["omega_p"]])[0]])
        drive.doStep(tj, 1e-4)
        plant.setReal([pv["tau"]], drive.getReal([dv["tau"]]))
        plant.doStep(tj, 1e-4)
theta_b = math.degrees(plant.getReal([pv["theta_b"]])[0])
if mode in ("unload", "free"):
    for f in (sensors, ctrl, drive, plant):
        f.terminate()
        if mode == "unload":
            f.freeInstance()
        else:
            f.fmi2FreeInstance(f.component)
print(f"done {theta_b:.6f}", flush=True)
