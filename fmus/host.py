"""Host-side helpers: environment for non-Python hosts, log callbacks, an fmpy wrapper."""

from __future__ import annotations

import os
import shutil
import site
import sys
import sysconfig
import tempfile
import zipfile
from pathlib import Path

STATUS_NAMES = ("OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING")


# ----- non-Python hosts ----------------------------------------------------------------
def libpython_path() -> str:
    """The shared libpython of this interpreter; RuntimeError if it was built without one."""
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        raise RuntimeError(f"{sys.base_prefix}: Python was built without --enable-shared (no libpython*.so); "
                           "a non-Python host cannot run the FMUs with it")
    libdir = sysconfig.get_config_var("LIBDIR") or ""
    for name in (sysconfig.get_config_var("INSTSONAME"), sysconfig.get_config_var("LDLIBRARY")):
        path = os.path.join(libdir, name or "")
        if name and os.path.isfile(path):
            return os.path.realpath(path)
    raise RuntimeError(f"no shared libpython found in {libdir!r}")


def python_path() -> str:
    """This environment's site-packages (numpy, scipy), for an interpreter embedded by a non-Python host."""
    seen: list[str] = []
    for p in [*site.getsitepackages(), sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]]:
        if p not in seen and os.path.isdir(p):
            seen.append(p)
    return os.pathsep.join(seen)


def host_env() -> dict[str, str]:
    """The environment a non-Python host needs: LD_PRELOAD (libpython) and PYTHONPATH (site-packages)."""
    return {"LD_PRELOAD": libpython_path(), "PYTHONPATH": python_path()}


def host_env_lines() -> list[str]:
    """``LD_PRELOAD=…`` and ``PYTHONPATH=…`` for running the FMUs in a non-Python host (C, Java, …)."""
    return [f"{k}={v}" for k, v in host_env().items()]


# ----- fmpy wrapper --------------------------------------------------------------------
def make_callbacks(sink: list):
    """fmi2CallbackFunctions whose logger appends (instance, status, category, message) to sink.

    The logger is called by the FMU directly, not through fmpy's ``addLoggerProxy``: that proxy
    keeps one process-wide logger, so every instance's messages would go to the callbacks
    registered last (and to freed memory once those are gone). These FMUs pass each message
    fully formatted, with every '%' doubled so that formatting loggers print it unchanged; the
    doubling is undone here. Keep the returned object alive as long as the instance.
    """
    from fmpy import calloc, free
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                           fmi2CallbackLoggerTYPE)

    def _log(env, instance, status, category, message):
        text = (message or b"").decode("utf-8", "replace").replace("%%", "%")
        sink.append(((instance or b"").decode(), STATUS_NAMES[status] if 0 <= status < 6 else str(status),
                     (category or b"").decode(), text))

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(_log)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    cb._keepalive = _log
    return cb


class Fmu:
    """One fmpy FMU2Slave instance of an FMU file, with captured log messages and by-name access.

    ``Fmu(path, "plant", logging_on=True).init(params)``, ``set(tau=1.0)``, ``step(t, h)``
    (returns the fmi2Status, 0 OK, 2 Discard), ``get("theta_b")``, ``close()``.
    """

    def __init__(self, path, instance_name: str = "instance", *, logging_on: bool = True, unzip_dir=None):
        import fmpy
        from fmpy.fmi2 import FMU2Slave

        self.path = Path(path)
        self.md = fmpy.read_model_description(str(path))
        self._own_dir = unzip_dir is None
        if unzip_dir is None:
            unzip_dir = tempfile.mkdtemp(prefix=f"acrobike_{self.path.stem}_")
            with zipfile.ZipFile(self.path) as z:
                z.extractall(unzip_dir)
        self.unzip_dir = str(unzip_dir)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.log: list = []
        self.callbacks = make_callbacks(self.log)
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzip_dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=instance_name)
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=logging_on)
        self._closed = False

    def set(self, **values) -> None:
        """Set variables by name, each with the setter of its declared type."""
        for name, value in values.items():
            v = self.vars[name]
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(value)])
            elif v.type == "Integer":
                self.fmu.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean([v.valueReference], [bool(value)])
            else:
                raise ValueError(f"unsupported type of {name}")

    def get(self, *names):
        """The values of variables by name (one value for one name, else a tuple)."""
        out = []
        for name in names:
            v = self.vars[name]
            getter = {"Real": self.fmu.getReal, "Integer": self.fmu.getInteger, "Boolean": self.fmu.getBoolean}[v.type]
            out.append(getter([v.valueReference])[0])
        return out[0] if len(out) == 1 else tuple(out)

    def init(self, values: dict | None = None, start_time: float = 0.0) -> "Fmu":
        """setupExperiment, enterInitializationMode, set ``values``, exitInitializationMode; returns self."""
        self.fmu.setupExperiment(startTime=start_time)
        self.fmu.enterInitializationMode()
        if values:
            self.set(**values)
        self.fmu.exitInitializationMode()
        return self

    def step(self, t: float, h: float) -> int:
        """fmi2DoStep; returns the status instead of raising."""
        from fmpy.fmi1 import FMICallException

        try:
            return int(self.fmu.fmi2DoStep(self.fmu.component, t, h, 1))
        except FMICallException as exc:
            return int(exc.status)

    def close(self) -> None:
        """fmi2Terminate and fmi2FreeInstance (once), and remove the unzipped folder if it is this wrapper's."""
        if self._closed:
            return
        self._closed = True
        try:
            self.fmu.terminate()
        finally:
            self.fmu.fmi2FreeInstance(self.fmu.component)
            if self._own_dir:
                shutil.rmtree(self.unzip_dir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
