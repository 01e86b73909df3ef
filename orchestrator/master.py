"""Fixed-step multi-rate co-simulation master on fmpy's FMU2Slave.

Coupling: Gauss-Seidel in the system file's component order (signal flow: controller →
motor → plant). At base tick k (t = k·h, h the smallest communication step) each
component whose step divides k sets its inputs from the latest outputs of the components
it is connected to, steps from t over its own step, and reads back its outputs. Slow
outputs are held between their updates. Communication points are k·h, never accumulated,
and the run ends exactly on the stop time.

The recorded row at t is taken just before the plant steps, as in orchestrator.direct:
the plant's state at t and the outputs of controller and motor applied over the step.
"""

from __future__ import annotations

import math
import shutil
import tempfile
import zipfile
from ctypes import c_double, c_int, c_size_t, c_uint, c_void_p
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from fmus.host import STATUS_NAMES, make_callbacks

from plant import Pulse

from .direct import RECORD_DTYPE, base_steps
from .interrupt import Interrupted
from .parameters import DISTURBANCE_NAMES
from .ssp import read_system

_RECORDED = {
    "plant": ("theta_b", "theta_p", "omega_b", "omega_p", "at_limit_b", "at_limit_p"),
    "controller": ("tau_ref", "mode"),
    "motor": ("tau", "i_a", "v_a"),
}


class CoSimulationError(RuntimeError):
    """An FMU refused a call: the text names the instance, the call, the status and the FMU's message."""


def _typed(kind: str, text: str, where: str):
    """A parameter value from its SSV text, in the FMU's declared type."""
    try:
        if kind == "Real":
            return float(text)
        if kind == "Boolean":
            if text not in ("true", "false", "1", "0"):
                raise ValueError
            return text in ("true", "1")
        value = float(text)
        if value != int(value):
            raise ValueError
        return int(value)
    except ValueError:
        raise CoSimulationError(f"{where}: {text!r} is not a valid {kind} value") from None


class _Instance:
    """One FMU instance, loaded and instantiated by fmpy. The loop calls the FMI functions of
    the loaded library through its own ctypes prototypes (no argument conversion) with
    preallocated arguments, since fmpy's per-call wrapper and conversion cost more than the
    call itself here, and checks each status itself. Every message the FMU logs is kept in
    ``log``."""

    def __init__(self, name: str, fmu_path: Path, step: float):
        self.name = name
        self.step = step
        md = read_model_description(str(fmu_path))
        self.variables = {v.name: v for v in md.modelVariables}
        self.unzipdir = extract(str(fmu_path))
        self.log: list[tuple[str, str, str, str]] = []
        self._callbacks = make_callbacks(self.log)
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.component = None
        self.inputs: list[tuple[str, "_Instance | None", str]] = []  # (input, source, source output)
        self.needed: list[str] = []  # outputs read after each step, for other instances
        self.recorded: list[str] = []  # outputs read at the output instants only
        self.out: dict[str, float] = {}  # the values of both, as last read
        try:
            self.fmu.instantiate(loggingOn=False, callbacks=self._callbacks)
        except Exception:  # noqa: BLE001 - fmpy raises a plain Exception when fmi2Instantiate returns NULL
            raise CoSimulationError(f"{name}: fmi2Instantiate failed{self._reason()}") from None
        self.component = self.fmu.component
        self._c = c_void_p(self.component)

    def _raw(self, function: str):
        """The library's function with our own prototype: int(void*, ...), no conversion."""
        f = self.fmu.dll[function]
        f.restype, f.argtypes = c_int, None
        return f

    def vr(self, name: str) -> int:
        if name not in self.variables:
            raise CoSimulationError(f"{self.name} has no variable {name!r}")
        return self.variables[name].valueReference

    def _reason(self) -> str:
        """': <the FMU's last warning or error>' (and the log emptied), or ''."""
        messages = [m for m in self.log if m[1] != "OK"]
        self.log.clear()
        return f": {messages[-1][3]}" if messages else ""

    def _check(self, status: int, function: str) -> None:
        if status > 1:
            name = STATUS_NAMES[status] if 0 <= status < len(STATUS_NAMES) else str(status)
            raise CoSimulationError(f"{self.name}: {function} returned {name}{self._reason()}")

    def call(self, function: str, *args) -> None:
        """One FMI call with ctypes arguments, its status checked."""
        self._check(self._raw(function)(self._c, *args), function)

    def set_start_values(self, parameters: dict[str, tuple[str, str]]) -> None:
        """Each parameter in the FMU's declared type, whatever type the system file gives it."""
        for name, (_, text) in parameters.items():
            kind = self.variables[name].type if name in self.variables else None
            vr = (c_uint * 1)(self.vr(name))
            value = _typed(kind, text, f"{self.name}.{name}")
            if kind == "Real":
                self.call("fmi2SetReal", vr, c_size_t(1), (c_double * 1)(value))
            elif kind in ("Integer", "Boolean"):
                self.call(f"fmi2Set{kind}", vr, c_size_t(1), (c_int * 1)(int(value)))
            else:
                raise CoSimulationError(f"{self.name}.{name}: unsupported parameter type {kind}")

    def _reader(self, names: list[str]):
        """A function reading these outputs into ``out``: one fmi2GetReal and one fmi2GetInteger."""
        reals = [n for n in names if self.variables[n].type == "Real"]
        ints = [n for n in names if self.variables[n].type != "Real"]
        get_real, get_integer, c = self._raw("fmi2GetReal"), self._raw("fmi2GetInteger"), self._c
        rvr, rval, nr = (c_uint * len(reals))(*map(self.vr, reals)), (c_double * len(reals))(), c_size_t(len(reals))
        ivr, ival, ni = (c_uint * len(ints))(*map(self.vr, ints)), (c_int * len(ints))(), c_size_t(len(ints))
        out, check = self.out, self._check

        def read() -> None:
            if reals:
                check(get_real(c, rvr, nr, rval), "fmi2GetReal")
                out.update(zip(reals, rval, strict=True))
            if ints:
                check(get_integer(c, ivr, ni, ival), "fmi2GetInteger")
                out.update(zip(ints, ival, strict=True))

        return read

    def prepare(self) -> None:
        """Fix value references, arrays and arguments of the calls the loop makes."""
        self._do_step, self._set_real = self._raw("fmi2DoStep"), self._raw("fmi2SetReal")
        self._in_vr = (c_uint * len(self.inputs))(*[self.vr(n) for n, _, _ in self.inputs])
        self._in_val = (c_double * len(self.inputs))()
        self._n_in = c_size_t(len(self.inputs))
        self._h, self._yes = c_double(self.step), c_int(1)
        self.read_needed = self._reader(self.needed)
        self.read_recorded = self._reader([n for n in self.recorded if n not in self.needed])

    def read_outputs(self) -> None:
        self.read_needed()
        self.read_recorded()

    def do_step(self, t: float) -> None:
        """Set the inputs from their sources' last outputs, step over [t, t + step], read the
        outputs other instances need."""
        values = self._in_val
        for i, (_, source, output) in enumerate(self.inputs):
            values[i] = source.out[output]
        c = self._c
        if self.inputs:
            self._check(self._set_real(c, self._in_vr, self._n_in, values), "fmi2SetReal")
        status = self._do_step(c, c_double(t), self._h, self._yes)
        if status:
            self._check(status, f"fmi2DoStep(t={t!r}, h={self.step!r})")
        self.read_needed()

    def free(self) -> None:
        """fmi2Terminate and fmi2FreeInstance, whatever state the instance is in."""
        if self.component:
            self._raw("fmi2Terminate")(self._c)
            free = self._raw("fmi2FreeInstance")
            free.restype = None
            free(self._c)
            self.component = None
        shutil.rmtree(self.unzipdir, ignore_errors=True)


def co_simulate(ssp_path: Path, stop_time: float, output_interval: float = 1e-3, progress=None,
                stop=None) -> np.ndarray:
    """Run the system of an .ssp from 0 to stop_time; returns RECORD_DTYPE rows.

    The push on the bicycle is the plant's (its disturbance_* parameters in the system file);
    the column tau_d records it.

    Every communication step must be an integer multiple of the smallest one, and the
    output interval and the stop time integer multiples of that base step (ValueError).
    An FMU call that returns an error status raises CoSimulationError naming the instance,
    the call, the status and the FMU's logged reason. ``stop``, if given, is called at each
    output instant; when it returns true the run ends with Interrupted. The FMUs are freed in
    every case.
    """
    system = read_system(ssp_path)
    base = min(c.step for c in system.components)
    ratios = {c.name: base_steps(c.step, base, f"{c.name} step") for c in system.components}
    n_out = base_steps(output_interval, base, "output interval")
    n_steps = base_steps(stop_time, base, "stop_time")

    workdir = Path(tempfile.mkdtemp(prefix="acrobike-ssp-"))
    instances: dict[str, _Instance] = {}
    try:
        with zipfile.ZipFile(ssp_path) as zf:
            zf.extractall(workdir)
        for c in system.components:
            inst = _Instance(c.name, workdir / c.source, c.step)
            instances[c.name] = inst
            inst.call("fmi2SetupExperiment", c_int(0), c_double(0.0), c_double(0.0), c_int(1), c_double(stop_time))
            inst.call("fmi2EnterInitializationMode")
            inst.set_start_values(c.parameters)
        for start, out, end, inp in system.connections:
            instances[end].inputs.append((inp, instances[start], out))
            if out not in instances[start].needed:
                instances[start].needed.append(out)
        for name, recorded in _RECORDED.items():
            if name in instances:
                instances[name].recorded = list(recorded)
        for inst in instances.values():
            inst.prepare()
        for inst in instances.values():
            inst.call("fmi2ExitInitializationMode")
            inst.read_outputs()
        return _loop(system, instances, ratios, base, n_steps, n_out, _push(system), progress, stop)
    finally:
        for inst in instances.values():
            inst.free()
        shutil.rmtree(workdir, ignore_errors=True)


def _push(system) -> Pulse:
    """The plant's push as its parameters in the system file set it (the FMU's start values: none)."""
    plant = next((c for c in system.components if c.name == "plant"), None)
    bound = plant.parameters if plant is not None else {}
    return Pulse(**{field: _typed(*bound[name], f"plant.{name}") if name in bound else 0.0
                    for name, field in DISTURBANCE_NAMES.items()})


def _loop(system, instances, ratios, base, n_steps, n_out, disturbance, progress, stop) -> np.ndarray:
    rows = np.zeros(n_steps // n_out + 1, dtype=RECORD_DTYPE)
    plant, ctrl, motor = instances["plant"].out, instances["controller"].out, instances.get("motor")
    motor = motor.out if motor is not None else None
    order = [(instances[c.name], ratios[c.name], c.name == "plant") for c in system.components]
    recorded = [inst for inst in instances.values() if inst.recorded]
    progress_every = max(1, n_steps // 100)
    r = 0
    for k in range(n_steps + 1):
        t = k * base
        record = k % n_out == 0
        if record and stop is not None and stop():
            raise Interrupted(t)
        for inst, ratio, is_plant in order:
            if is_plant and record:  # the plant's state at t and what acts on it over the step
                for other in recorded:
                    other.read_recorded()
                tau, i_a, v_a = ((motor["tau"], motor["i_a"], motor["v_a"]) if motor is not None
                                 else (ctrl["tau_ref"], 0.0, 0.0))
                rows[r] = (t, math.degrees(plant["theta_b"]), math.degrees(plant["theta_p"]), plant["omega_b"],
                           plant["omega_p"], tau, ctrl["tau_ref"], disturbance(t), ctrl["mode"],
                           plant["at_limit_b"], plant["at_limit_p"], i_a, v_a)
                r += 1
            if k < n_steps and k % ratio == 0:
                inst.do_step(t)
        if progress is not None and k % progress_every == 0:
            progress(k / n_steps)
    return rows[:r]
