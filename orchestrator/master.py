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

from .direct import RECORD_DTYPE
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
    """One FMU instance with preallocated value-reference arrays for its inputs and outputs."""

    def __init__(self, name: str, fmu_path: Path, step: float, logger=None):
        self.name = name
        self.step = step
        md = read_model_description(str(fmu_path))
        self.variables = {v.name: v for v in md.modelVariables}
        self.unzipdir = extract(str(fmu_path))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(loggingOn=logger is not None, callbacks=logger)
        self.real_out: list[str] = []
        self.int_out: list[str] = []
        self.inputs: list[tuple[str, str, str]] = []  # (input, source instance, source output)
        self.values: dict[str, float] = {}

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
        """Fix the value references used in the loop into ctypes arrays."""
        self._in_names = [i for i, _, _ in self.inputs]
        self._in_vr = (c_uint * len(self.inputs))(*[self.vr(n) for n in self._in_names])
        self._in_val = (c_double * len(self.inputs))()
        self._real_vr = (c_uint * len(self.real_out))(*[self.vr(n) for n in self.real_out])
        self._real_val = (c_double * len(self.real_out))()
        self._int_vr = (c_uint * len(self.int_out))(*[self.vr(n) for n in self.int_out])
        self._int_val = (c_int * len(self.int_out))()

    def read_outputs(self) -> None:
        f = self.fmu
        if self.real_out:
            f.fmi2GetReal(f.component, self._real_vr, len(self.real_out), self._real_val)
            for i, n in enumerate(self.real_out):
                self.values[n] = self._real_val[i]
        if self.int_out:
            f.fmi2GetInteger(f.component, self._int_vr, len(self.int_out), self._int_val)
            for i, n in enumerate(self.int_out):
                self.values[n] = self._int_val[i]

    def do_step(self, t: float, instances: dict[str, "_Instance"], extra: dict[str, float]) -> None:
        f = self.fmu
        for i, (name, src, out) in enumerate(self.inputs):
            self._in_val[i] = instances[src].values[out] if src else extra[name]
        if self.inputs:
            f.fmi2SetReal(f.component, self._in_vr, len(self.inputs), self._in_val)
        f.fmi2DoStep(f.component, t, self.step, 1)
        self.read_outputs()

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
    fmpy raises on an FMU error status; the message names the call.
    """
    system = read_system(ssp_path)
    disturbance = disturbance or Pulse()
    base = min(c.step for c in system.components)
    ratios = {}
    for c in system.components:
        n = round(c.step / base)
        if n < 1 or abs(n * base - c.step) > 1e-9 * c.step:
            raise ValueError(f"{c.name} step {c.step!r} s is not an integer multiple of the base step {base!r} s")
        ratios[c.name] = n
    n_out = round(output_interval / base)
    if n_out < 1 or abs(n_out * base - output_interval) > 1e-9 * output_interval:
        raise ValueError(f"output interval {output_interval!r} s is not a multiple of the base step {base!r} s")
    n_steps = round(stop_time / base)
    if not (stop_time > 0.0) or abs(n_steps * base - stop_time) > 1e-9 * stop_time:
        raise ValueError(f"stop_time {stop_time!r} s is not a positive whole number of base steps {base!r} s")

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
            instances[end].inputs.append((inp, start, out))
        if "plant" in instances:
            instances["plant"].inputs.append(("tau_d", "", ""))
        for name, inst in instances.items():
            wanted = set(_RECORDED.get(name, ())) | {o for s, o, _, _ in system.connections if s == name}
            for out in sorted(wanted):
                kind = inst.variables[out].type
                (inst.int_out if kind == "Integer" else inst.real_out).append(out)
            inst.prepare()
        for inst in instances.values():
            inst.fmu.enterInitializationMode()
            inst.fmu.exitInitializationMode()
        for inst in instances.values():
            inst.read_outputs()
        return _loop(system, instances, ratios, base, n_steps, n_out, disturbance, progress)
    finally:
        for inst in instances.values():
            inst.free()
        shutil.rmtree(workdir, ignore_errors=True)


def _loop(system, instances, ratios, base, n_steps, n_out, disturbance, progress) -> np.ndarray:
    rows = np.zeros(n_steps // n_out + 1, dtype=RECORD_DTYPE)
    plant = instances["plant"].values
    ctrl = instances["controller"].values
    motor = instances["motor"].values if "motor" in instances else None
    order = [instances[c.name] for c in system.components]
    extra = {"tau_d": 0.0}
    progress_every = max(1, n_steps // 100)
    r = 0
    for k in range(n_steps + 1):
        t = k * base
        extra["tau_d"] = disturbance(t)
        for inst in order:
            if inst.name == "plant" and k % n_out == 0:
                tau = motor["tau"] if motor is not None else ctrl["tau_ref"]
                rows[r] = (t, math.degrees(plant["theta_b"]), math.degrees(plant["theta_p"]), plant["omega_b"],
                           plant["omega_p"], tau, ctrl["tau_ref"], extra["tau_d"], ctrl["mode"],
                           plant["at_limit_b"], plant["at_limit_p"],
                           motor["i_a"] if motor is not None else 0.0, motor["v_a"] if motor is not None else 0.0)
                r += 1
            if k < n_steps and k % ratios[inst.name] == 0:
                inst.do_step(t, instances, extra)
        if progress is not None and k % progress_every == 0:
            progress(k / n_steps)
    return rows[:r]
