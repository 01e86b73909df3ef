"""A plain fmpy host whose first FMU calls are made by several threads at once.

usage: threads.py FMU_DIR NAME[,NAME...] THREADS [no-pythonfmu]
Each thread takes the next name (round robin), instantiates its FMU (one unzipped copy per FMU,
shared by its threads) once all threads are ready, initialises it and takes ten steps of 1 ms.
Prints "ok N" with the number of threads that got through and "pythonfmu K" with K = 1 if a
top-level module pythonfmu is loaded afterwards. no-pythonfmu: as if pythonfmu were not installed.
"""

import shutil
import sys
import threading

if len(sys.argv) > 4 and sys.argv[4] == "no-pythonfmu":
    class _NoPythonfmu:
        """A finder that refuses the top-level package pythonfmu, as if it were not installed."""

        @staticmethod
        def find_spec(name, path=None, target=None):
            if name == "pythonfmu" and path is None:
                raise ModuleNotFoundError("No module named 'pythonfmu' (hidden by this host)", name=name)
            return None

    sys.meta_path.insert(0, _NoPythonfmu)

from fmpy import extract, read_model_description  # noqa: E402

from common import NAMES, load  # noqa: E402

fmu_dir, names, n = sys.argv[1], sys.argv[2].split(","), int(sys.argv[3])
assert all(name in NAMES for name in names), names
unzipped = {name: extract(f"{fmu_dir}/{name}.fmu") for name in names}
# read before the threads start: lxml's schema validation is not safe in threads, and the first FMI call is what
# the threads make at once
descriptions = {name: read_model_description(f"{fmu_dir}/{name}.fmu") for name in names}
barrier = threading.Barrier(n)
good = []


def run(i):
    name = names[i % len(names)]
    barrier.wait()
    try:
        f, _, _ = load(fmu_dir, name, f"{name}{i}", unzipdir=unzipped[name], md=descriptions[name])
    except Exception as exc:  # noqa: BLE001 - fmpy raises a bare Exception on NULL
        print(f"thread {i} ({name}): {exc}", flush=True)
        return
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    for k in range(10):
        f.doStep(k * 1e-3, 1e-3)
    f.terminate()
    f.freeInstance()
    good.append(i)


threads = [threading.Thread(target=run, args=(i,)) for i in range(n)]
for t in threads:
    t.start()
for t in threads:
    t.join()
for folder in unzipped.values():
    shutil.rmtree(folder, ignore_errors=True)
print(f"ok {len(good)}")
print(f"pythonfmu {int('pythonfmu' in sys.modules)}", flush=True)
sys.exit(0 if len(good) == n else 3)
