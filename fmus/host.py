"""Host-side helpers: environment for non-Python hosts, log callbacks, an fmpy wrapper."""

from __future__ import annotations

import os
import shutil
import site
import sys
import sysconfig
import tempfile
import zipfile
from ctypes import c_double, c_int, c_size_t, c_uint, c_void_p
from pathlib import Path

from fmpy.fmi1 import FMICallException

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
    from fmpy.fmi2 import (
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
    )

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


class FmuError(FMICallException):
    """An FMU refused a call: the text names the instance, the call, the status and the FMU's logged reason.

    A subclass of fmpy's ``FMICallException`` (``function``, ``status``), so code that handles fmpy's
    errors handles these too.
    """

    def __init__(self, message: str, function: str = "", status: int = 3):
        super().__init__(function, status)
        self.args = (message,)

    def __str__(self) -> str:
        return self.args[0]


class Fmu:
    """One instance of an FMU file on fmpy's FMU2Slave, with its log captured and access by name.

    ``Fmu(path, "plant", logging_on=True).init(params)``, ``set(tau=1.0)``, ``step(t, h)``
    (returns the fmi2Status, 0 OK, 2 Discard), ``get("theta_b")``, ``close()``: fmpy's calls, whose
    errors raise fmpy's ``FMICallException``. For a host loop that makes millions of calls
    (``orchestrator.engines.master``): ``reader``, ``real_setter`` and ``stepper`` call the FMI functions of
    the loaded library (``FMU2Slave.dll``, hence ``fmpy<0.4`` in pyproject.toml) through their own
    ctypes prototypes with preallocated arguments, and ``call`` any FMI function; these raise
    ``FmuError`` with the FMU's logged reason when the status is worse than warning.

    Parameters
    ----------
    path : str or Path
        The .fmu file.
    instance_name : str
        The instance's name, also the first word of each error message.
    logging_on : bool
        fmi2Instantiate's loggingOn. Warnings and errors are logged whatever it says.
    unzip_dir : str or Path, optional
        An extracted copy to use; by default the file is extracted to a temporary folder that
        ``close`` removes.
    """

    def __init__(self, path, instance_name: str = "instance", *, logging_on: bool = True, unzip_dir=None):
        import fmpy
        from fmpy.fmi2 import FMU2Slave

        self.path = Path(path)
        self.name = instance_name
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
        try:
            self.fmu.instantiate(callbacks=self.callbacks, loggingOn=logging_on)
        except Exception:  # noqa: BLE001 - fmpy raises a plain Exception when fmi2Instantiate returns NULL
            self._remove_dir()
            raise FmuError(f"{instance_name}: fmi2Instantiate failed{self.reason()}", "fmi2Instantiate") from None
        self._c = c_void_p(self.fmu.component)
        self._closed = False
        self._initialised = False   # init() ran: the instance is in step mode, where fmi2Terminate is allowed

    # ----- fmpy's calls, by name ----------------------------------------------------------
    def set(self, **values) -> None:
        """Set variables by name, each with fmpy's setter of its declared type."""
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
        """setupExperiment, enterInitializationMode, set ``values``, exitInitializationMode; returns self.

        Parameters
        ----------
        values : dict, optional
            Variable name → start value, set in initialization mode.
        start_time : float
            setupExperiment's start time [s].

        Returns
        -------
        Fmu
            self.
        """
        self.fmu.setupExperiment(startTime=start_time)
        self.fmu.enterInitializationMode()
        if values:
            self.set(**values)
        self.fmu.exitInitializationMode()
        self._initialised = True
        return self

    def step(self, t: float, h: float) -> int:
        """fmi2DoStep; returns the status instead of raising.

        Parameters
        ----------
        t : float
            The communication point [s].
        h : float
            The step [s].

        Returns
        -------
        int
            The fmi2Status.
        """
        try:
            return int(self.fmu.fmi2DoStep(self.fmu.component, t, h, 1))
        except FMICallException as exc:
            return int(exc.status)

    # ----- the library's functions, checked -------------------------------------------------
    def vr(self, name: str) -> int:
        """The value reference of variable ``name``; FmuError if the FMU has none of that name."""
        if name not in self.vars:
            raise FmuError(f"{self.name} has no variable {name!r}")
        return self.vars[name].valueReference

    def raw(self, function: str):
        """The library's FMI function ``function`` with the prototype int(void*, ...): no conversion."""
        f = self.fmu.dll[function]  # a new function object: fmpy's own prototypes stay as they are
        f.restype, f.argtypes = c_int, None
        return f

    def reason(self) -> str:
        """': <the FMU's last warning or error>' (and the log emptied), or ''."""
        messages = [m for m in self.log if m[1] != "OK"]
        self.log.clear()
        return f": {messages[-1][3]}" if messages else ""

    def check(self, status: int, function: str) -> None:
        """FmuError naming the call, the status and the FMU's reason if ``status`` is worse than warning.

        Parameters
        ----------
        status : int
            An fmi2Status.
        function : str
            The call, for the message.
        """
        if status > 1:
            label = STATUS_NAMES[status] if 0 <= status < len(STATUS_NAMES) else str(status)
            raise FmuError(f"{self.name}: {function} returned {label}{self.reason()}", function, status)

    def call(self, function: str, *args) -> None:
        """One FMI call with ctypes arguments after the instance, its status checked."""
        self.check(self.raw(function)(self._c, *args), function)

    def set_value(self, name: str, value) -> None:
        """Set one variable in its declared type (Real, Integer, Boolean), the status checked.

        Parameters
        ----------
        name : str
            The variable.
        value : float, int or bool
            Its new value.
        """
        kind = self.vars[name].type if name in self.vars else None
        vr = (c_uint * 1)(self.vr(name))
        if kind == "Real":
            self.call("fmi2SetReal", vr, c_size_t(1), (c_double * 1)(float(value)))
        elif kind in ("Integer", "Boolean"):
            self.call(f"fmi2Set{kind}", vr, c_size_t(1), (c_int * 1)(int(value)))
        else:
            raise FmuError(f"{self.name}.{name}: unsupported type {kind}")

    def reader(self, names: list[str], out: dict):
        """A function that reads these outputs into ``out``: one fmi2GetReal and one fmi2GetInteger.

        Parameters
        ----------
        names : list of str
            Output variables.
        out : dict
            Where ``read()`` puts their values by name.

        Returns
        -------
        callable
            ``read()``.
        """
        reals = [n for n in names if self.vars[n].type == "Real"]
        ints = [n for n in names if self.vars[n].type != "Real"]
        get_real, get_integer, c = self.raw("fmi2GetReal"), self.raw("fmi2GetInteger"), self._c
        rvr, rval, nr = (c_uint * len(reals))(*map(self.vr, reals)), (c_double * len(reals))(), c_size_t(len(reals))
        ivr, ival, ni = (c_uint * len(ints))(*map(self.vr, ints)), (c_int * len(ints))(), c_size_t(len(ints))
        check = self.check

        def read() -> None:
            if reals:
                check(get_real(c, rvr, nr, rval), "fmi2GetReal")
                out.update(zip(reals, rval, strict=True))
            if ints:
                check(get_integer(c, ivr, ni, ival), "fmi2GetInteger")
                out.update(zip(ints, ival, strict=True))

        return read

    def real_setter(self, names: list[str]):
        """A function that sets these Real variables to a sequence of values in one fmi2SetReal."""
        set_real, c, check = self.raw("fmi2SetReal"), self._c, self.check
        vr, n = (c_uint * len(names))(*map(self.vr, names)), c_size_t(len(names))
        values = (c_double * len(names))()

        def set_reals(new) -> None:
            values[:] = new
            check(set_real(c, vr, n, values), "fmi2SetReal")

        return set_reals

    def stepper(self, h: float):
        """A function ``step(t)``: fmi2DoStep from t over h, the status checked."""
        do_step, c, check, h_c, yes = self.raw("fmi2DoStep"), self._c, self.check, c_double(h), c_int(1)

        def step(t: float) -> None:
            status = do_step(c, c_double(t), h_c, yes)
            if status:
                check(status, f"fmi2DoStep(t={t!r}, h={h!r})")

        return step

    def close(self) -> None:
        """fmi2Terminate (after ``init``, where the state machine allows it) and fmi2FreeInstance (once, in
        whatever state the instance is), and remove the unzipped folder if it is this wrapper's."""
        if self._closed:
            return
        self._closed = True
        try:
            if self._initialised:
                self.raw("fmi2Terminate")(self._c)
        finally:
            free = self.fmu.dll["fmi2FreeInstance"]
            free.restype, free.argtypes = None, None
            free(self._c)
            self._remove_dir()

    def _remove_dir(self) -> None:
        if self._own_dir:
            shutil.rmtree(self.unzip_dir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
