"""Fixed-step multi-rate co-simulation master on ``fmus.Fmu`` (fmpy's FMU2Slave).

Coupling: Gauss-Seidel in the system file's component order (signal flow: controller →
motor → plant). At base tick k (t = k·h, h the smallest communication step) each
component whose step divides k sets its inputs from the latest outputs of the components
it is connected to, steps from t over its own step, and reads back its outputs. Slow
outputs are held between their updates. Communication points are k·h, never accumulated,
and the run ends exactly on the stop time.

The recorded row at t is taken just before the plant steps, as in orchestrator.engines.direct, through
the same ``record``: the plant's state at t and the outputs of controller and motor applied over
the step, read where the system file's org.acrobike.record annotation names them.
"""

from __future__ import annotations

import math
import shutil
import tempfile
import zipfile
from ctypes import c_double, c_int
from pathlib import Path

import numpy as np

from fmus.host import Fmu, FmuError
from plant import Pulse

from ..config.parameters import DISTURBANCE_NAMES
from ..config.ssp import read_system
from ..interrupt import Interrupted
from ..runtypes import RECORD_DTYPE, RECORD_VALUES, base_steps, record

#: An FMU refused a call: the text names the instance, the call, the status and the FMU's message.
CoSimulationError = FmuError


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
    """One instance of the system: its ``fmus.Fmu``, where its inputs come from, the outputs read
    after each step (``needed`` by other instances) and at the output instants (``recorded``), and
    their last values (``out``)."""

    def __init__(self, name: str, fmu_path: Path, step: float, unzip_dir=None):
        self.name = name
        self.step = step
        self.inputs: list[tuple[str, _Instance, str]] = []  # (input, source, source output)
        self.needed: list[str] = []
        self.recorded: list[str] = []
        self.out: dict[str, float] = {}
        self.fmu = Fmu(fmu_path, name, logging_on=False, unzip_dir=unzip_dir)

    def set_start_values(self, parameters: dict[str, tuple[str, str]]) -> None:
        """Each parameter in the FMU's declared type, whatever type the system file gives it."""
        for name, (_, text) in parameters.items():
            kind = self.fmu.vars[name].type if name in self.fmu.vars else None
            self.fmu.set_value(name, _typed(kind, text, f"{self.name}.{name}"))

    def prepare(self) -> None:
        """Fix value references, arrays and arguments of the calls the loop makes."""
        self._set_inputs = self.fmu.real_setter([n for n, _, _ in self.inputs]) if self.inputs else None
        self._step = self.fmu.stepper(self.step)
        self.read_needed = self.fmu.reader(self.needed, self.out)
        self.read_recorded = self.fmu.reader([n for n in self.recorded if n not in self.needed], self.out)

    def read_outputs(self) -> None:
        """Read every output the loop uses."""
        self.read_needed()
        self.read_recorded()

    def do_step(self, t: float) -> None:
        """Set the inputs from their sources' last outputs, step over [t, t + step], read the
        outputs other instances need; CoSimulationError for one that is not a finite number."""
        if self._set_inputs is not None:
            self._set_inputs([source.out[output] for _, source, output in self.inputs])
        self._step(t)
        self.read_needed()
        for name in self.needed:
            if not math.isfinite(self.out[name]):
                raise CoSimulationError(f"{self.name}: output {name} is {self.out[name]} after the step from "
                                        f"t = {t:.6g} s")


def co_simulate(ssp_path: Path, stop_time: float, output_interval: float = 1e-3, progress=None,
                stop=None, unpacked=None) -> np.ndarray:
    """Run the system of an .ssp from 0 to stop_time through its FMUs.

    The push on the bicycle is the plant's (its disturbance_* parameters in the system file);
    the column tau_d records it. The FMUs are freed in every case.

    Parameters
    ----------
    ssp_path : Path
        An .ssp as ``ssp.make_ssp`` writes it: the FMUs, their parameters as ParameterBindings and
        their communication steps as osp:StepSizeHint. Every step must be an integer multiple of the
        smallest one (the base step).
    stop_time : float
        End of the run [s], an integer multiple of the base step.
    output_interval : float
        Time between recorded rows [s], an integer multiple of the base step.
    progress, stop : callable, optional
        As in ``direct.simulate_direct``: told the fraction done; asked at each output instant
        whether to end the run (Interrupted).
    unpacked : callable, optional
        An FMU file -> its unzipped folder, kept by the caller (``isolated._Unpacked``: for many runs of the same
        FMUs); by default each FMU is unzipped for the run and removed after it.

    Returns
    -------
    ndarray
        RECORD_DTYPE rows, as ``direct.simulate_direct`` returns them.

    Raises
    ------
    ValueError
        Steps, output interval or stop time that do not fit the base step.
    CoSimulationError
        An FMU call returned an error status: the instance, the call, the status and the FMU's logged reason.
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
        _initialize(system, workdir, stop_time, unpacked, instances)
        push = {"tau_d": 0.0}
        sources = _record_sources(system, instances, push)
        for inst in instances.values():
            inst.prepare()
        for inst in instances.values():
            inst.fmu.call("fmi2ExitInitializationMode")
            inst.read_outputs()
        return _loop(system, instances, sources, push, ratios, base, n_steps, n_out, progress, stop)
    finally:
        for inst in instances.values():
            inst.fmu.close()
        shutil.rmtree(workdir, ignore_errors=True)


def _initialize(system, workdir: Path, stop_time: float, unpacked, instances: dict) -> None:
    """Instantiate each component's FMU from ``workdir`` into ``instances`` (as it goes, so that the caller frees
    what was made), set up its experiment and start values in initialization mode, and wire the connections."""
    for c in system.components:
        fmu = workdir / c.source
        inst = _Instance(c.name, fmu, c.step, unpacked(fmu) if unpacked else None)
        instances[c.name] = inst
        inst.fmu.call("fmi2SetupExperiment", c_int(0), c_double(0.0), c_double(0.0), c_int(1), c_double(stop_time))
        inst.fmu.call("fmi2EnterInitializationMode")
        inst.set_start_values(c.parameters)
    for start, out, end, inp in system.connections:
        instances[end].inputs.append((inp, instances[start], out))
        if out not in instances[start].needed:
            instances[start].needed.append(out)


def _push(system) -> Pulse:
    """The plant's push as its parameters in the system file set it (the FMU's start values: none)."""
    plant = next((c for c in system.components if c.name == "plant"), None)
    bound = plant.parameters if plant is not None else {}
    return Pulse(**{field: _typed(*bound[name], f"plant.{name}") if name in bound else 0.0
                    for name, field in DISTURBANCE_NAMES.items()})


def _record_sources(system, instances, push: dict) -> list[tuple[dict, str]]:
    """For each value of ``record`` after t, the dict and key it is read from, as the system file's
    record annotation names it: an instance's ``out`` (an input: what is connected to it), ``push`` for
    the push, or a constant 0 for a value the system does not name. The instances learn what to read
    at the output instants."""
    feeds = {(end, inp): (start, out) for start, out, end, inp in system.connections}
    sources = []
    for value in RECORD_VALUES:
        source = system.record.get(value)
        if source is None:
            sources.append(({value: 0.0}, value))
            continue
        if source == "push":
            sources.append((push, value))
            continue
        name, variable = feeds.get(tuple(source.split(".", 1)), tuple(source.split(".", 1)))
        if name not in instances or variable not in instances[name].fmu.vars:
            raise CoSimulationError(f"{system.path}: the record's {value} comes from {source}, which the "
                                    "system does not have")
        if variable not in instances[name].recorded:
            instances[name].recorded.append(variable)
        sources.append((instances[name].out, variable))
    return sources


def _loop(system, instances, sources, push, ratios, base, n_steps, n_out, progress, stop) -> np.ndarray:
    rows = np.zeros(n_steps // n_out + 1, dtype=RECORD_DTYPE)
    disturbance = _push(system)
    order = [(instances[c.name], ratios[c.name], c.name == "plant") for c in system.components]
    recorded = [inst for inst in instances.values() if inst.recorded]
    progress_every = max(1, n_steps // 100)
    r = 0
    for k in range(n_steps + 1):
        t = k * base
        is_output = k % n_out == 0
        if is_output and stop is not None and stop():
            raise Interrupted(t)
        for inst, ratio, is_plant in order:
            if is_plant and is_output:  # the plant's state at t and what acts on it over the step
                for other in recorded:
                    other.read_recorded()
                push["tau_d"] = disturbance(t)
                rows[r] = record(t, *[values[key] for values, key in sources])
                r += 1
            if k < n_steps and k % ratio == 0:
                inst.do_step(t)
        if progress is not None and k % progress_every == 0:
            progress(k / n_steps)
    return rows[:r]
