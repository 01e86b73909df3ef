"""Fixed-step multi-rate co-simulation master on fmpy's FMU2Slave.

Coupling: Gauss-Seidel in the system file's component order (signal flow: controller →
motor → plant). At base tick k (t = k·h, h the smallest communication step) each
component whose step divides k sets its inputs from the latest outputs of the components
it is connected to, steps from t over its own step, and publishes its outputs. Slow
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
from ctypes import c_double, c_int, c_uint
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from .direct import RECORD_DTYPE, base_steps
from .disturbance import Pulse
from .ssp import read_system

_RECORDED = {
    "plant": ("theta_b", "theta_p", "omega_b", "omega_p", "at_limit_b", "at_limit_p"),
    "controller": ("tau_ref", "mode"),
    "motor": ("tau", "i_a", "v_a"),
}


class CoSimulationError(RuntimeError):
    """An FMU refused a call (status and FMU message in the text)."""


class _Instance:
    """One FMU instance. The loop calls the FMI functions through fmpy's ctypes pointers with
    preallocated arrays (fmpy's per-call wrapper costs more than the call itself here) and
    checks the status itself."""

    def __init__(self, name: str, fmu_path: Path, step: float, logger=None):
        self.name = name
        self.step = step
        md = read_model_description(str(fmu_path))
        self.variables = {v.name: v for v in md.modelVariables}
        self.unzipdir = extract(str(fmu_path))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(loggingOn=logger is not None, callbacks=logger)
        self.inputs: list[tuple[str, "_Instance | None", str]] = []  # (input, source, source output)

    def vr(self, name: str) -> int:
        if name not in self.variables:
            raise CoSimulationError(f"{self.name} has no variable {name!r}")
        return self.variables[name].valueReference

    def set_start_values(self, parameters: dict[str, tuple[str, str]]) -> None:
        for name, (kind, text) in parameters.items():
            vr = [self.vr(name)]
            if kind == "Real":
                self.fmu.setReal(vr, [float(text)])
            elif kind == "Integer":
                self.fmu.setInteger(vr, [int(text)])
            elif kind == "Boolean":
                self.fmu.setBoolean(vr, [text == "true"])
            else:
                raise CoSimulationError(f"{self.name}.{name}: unsupported parameter type {kind}")

    def prepare(self) -> None:
        """Fix the value references of the inputs into ctypes arrays, and the raw FMI functions."""
        functions = self.fmu._functions
        self._do_step = functions["fmi2DoStep"]
        self._set_real = functions["fmi2SetReal"]
        self._get_real = functions["fmi2GetReal"]
        self._get_integer = functions["fmi2GetInteger"]
        self._in_vr = (c_uint * len(self.inputs))(*[self.vr(n) for n, _, _ in self.inputs])
        self._in_val = (c_double * len(self.inputs))()
        self._reader = {}

    def reader(self, names: tuple[str, ...]):
        """A function returning the current values of these outputs (one FMI call per type)."""
        key = tuple(names)
        if key not in self._reader:
            reals = [n for n in names if self.variables[n].type == "Real"]
            ints = [n for n in names if self.variables[n].type != "Real"]
            rvr, rval = (c_uint * len(reals))(*[self.vr(n) for n in reals]), (c_double * len(reals))()
            ivr, ival = (c_uint * len(ints))(*[self.vr(n) for n in ints]), (c_int * len(ints))()
            c, get_real, get_integer, order = self.fmu.component, self._get_real, self._get_integer, []
            for n in names:
                order.append((rval, reals.index(n)) if n in reals else (ival, ints.index(n)))

            def read():
                if reals:
                    self._check(get_real(c, rvr, len(reals), rval), "fmi2GetReal")
                if ints:
                    self._check(get_integer(c, ivr, len(ints), ival), "fmi2GetInteger")
                return [arr[i] for arr, i in order]

            self._reader[key] = read
        return self._reader[key]

    def _check(self, status: int, function: str) -> None:
        if status > 1:
            raise CoSimulationError(f"{self.name}: {function} returned status {status} (see the FMU's log)")

    def do_step(self, t: float, extra: dict[str, float]) -> None:
        """Pull the inputs from their sources, then step over [t, t + step]."""
        for i, (name, source, output) in enumerate(self.inputs):
            self._in_val[i] = source.value(output) if source is not None else extra[name]
        c = self.fmu.component
        if self.inputs:
            self._check(self._set_real(c, self._in_vr, len(self.inputs), self._in_val), "fmi2SetReal")
        self._check(self._do_step(c, t, self.step, 1), f"fmi2DoStep(t={t!r}, h={self.step!r})")

    def value(self, name: str) -> float:
        return self.reader((name,))()[0]

    def free(self) -> None:
        try:
            self.fmu.terminate()
        finally:
            self.fmu.freeInstance()
            shutil.rmtree(self.unzipdir, ignore_errors=True)


def co_simulate(ssp_path: Path, stop_time: float, output_interval: float = 1e-3,
                disturbance: Pulse | None = None, progress=None, logger=None) -> np.ndarray:
    """Run the system of an .ssp from 0 to stop_time; returns RECORD_DTYPE rows.

    Every communication step must be an integer multiple of the smallest one, and the
    output interval and the stop time integer multiples of that base step (ValueError).
    An FMU call that returns an error status raises CoSimulationError naming the instance,
    the call and the status; the FMU's own message goes to its logger.
    """
    system = read_system(ssp_path)
    disturbance = disturbance or Pulse()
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
            inst = _Instance(c.name, workdir / c.source, c.step, logger)
            inst.fmu.setupExperiment(startTime=0.0, stopTime=stop_time)
            inst.set_start_values(c.parameters)
            instances[c.name] = inst
        for start, out, end, inp in system.connections:
            instances[end].inputs.append((inp, instances[start], out))
        if "plant" in instances:
            instances["plant"].inputs.append(("tau_d", None, ""))
        for inst in instances.values():
            inst.prepare()
        for inst in instances.values():
            inst.fmu.enterInitializationMode()
            inst.fmu.exitInitializationMode()
        return _loop(system, instances, ratios, base, n_steps, n_out, disturbance, progress)
    finally:
        for inst in instances.values():
            inst.free()
        shutil.rmtree(workdir, ignore_errors=True)


def _loop(system, instances, ratios, base, n_steps, n_out, disturbance, progress) -> np.ndarray:
    rows = np.zeros(n_steps // n_out + 1, dtype=RECORD_DTYPE)
    read_plant = instances["plant"].reader(_RECORDED["plant"])
    read_ctrl = instances["controller"].reader(_RECORDED["controller"])
    read_motor = instances["motor"].reader(_RECORDED["motor"]) if "motor" in instances else None
    order = [instances[c.name] for c in system.components]
    extra = {"tau_d": 0.0}
    progress_every = max(1, n_steps // 100)
    r = 0
    for k in range(n_steps + 1):
        t = k * base
        extra["tau_d"] = disturbance(t)
        for inst in order:
            if inst.name == "plant" and k % n_out == 0:
                theta_b, theta_p, omega_b, omega_p, at_b, at_p = read_plant()
                tau_ref, mode = read_ctrl()
                tau, i_a, v_a = read_motor() if read_motor is not None else (tau_ref, 0.0, 0.0)
                rows[r] = (t, math.degrees(theta_b), math.degrees(theta_p), omega_b, omega_p, tau, tau_ref,
                           extra["tau_d"], mode, at_b, at_p, i_a, v_a)
                r += 1
            if k < n_steps and k % ratios[inst.name] == 0:
                inst.do_step(t, extra)
        if progress is not None and k % progress_every == 0:
            progress(k / n_steps)
    return rows[:r]
