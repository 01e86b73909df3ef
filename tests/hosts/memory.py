"""Instantiate/free cycles in one process: RSS growth per FMU, in kB (prints one line per FMU).

usage: memory.py FMU_DIR CYCLES
"""

import os
import sys

from common import NAMES, load

fmu_dir, cycles = sys.argv[1], int(sys.argv[2])
PAGE_KB = os.sysconf("SC_PAGE_SIZE") // 1024


def rss_kb():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * PAGE_KB


for name in NAMES:
    f, vr, unzipdir = load(fmu_dir, name, "warm-up")
    f.freeInstance()
    h = 1e-4 if name == "DCMotorDrive" else 1e-3

    def cycle(f=f, h=h):
        f.instantiate()
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.exitInitializationMode()
        f.doStep(0.0, h)
        f.terminate()
        f.freeInstance()

    for _ in range(20):
        cycle()
    before = rss_kb()
    for _ in range(cycles):
        cycle()
    print(f"{name} {rss_kb() - before}", flush=True)
