"""Base class of the acrobike slaves: variables from a spec table, checked calls, a binary state.

Runs inside the FMUs, called by the export library (fmus/csrc/fmi2_slave.c), which turns an
``FmiError`` into fmi2Error with its message and keeps the FMI 2.0 calling sequence.
"""

from __future__ import annotations

import copy
import math
import struct
import traceback
import weakref
import zlib
from functools import partial
from pathlib import Path

from .outputs import reader
from .plant.tolerances import RATIO_TOL
from .pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from .pythonfmu.enums import Fmi2Status

_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean}

#: FMU state layout, little-endian: magic, format version, model identifier, GUID (each a
#: u16 length and UTF-8 bytes), the FMI state it was taken in (u8, an index of PHASES), time (f64),
#: the parameter and input values (u32 count, f64 each, in valueReference order), the model's state
#: (u32 count, f64 each; none before initialisation has ended), CRC-32 of all before it.
STATE_MAGIC = b"ACROBIKE"
STATE_VERSION = 2
#: The FMI 2.0 states an instance can be in, as the export library names them (slave._phase).
PHASES = ("instantiated", "initialization", "step", "terminated")


class FmiError(Exception):
    """A call the FMU refuses; the export library returns fmi2Error and logs this message."""


def _guid_of(resources) -> str:
    """The FMU's guid, which the build writes to resources/guid.txt; FmiError if it cannot be read
    (the GUID the host passes could not be checked)."""
    path = Path(str(resources)) / "guid.txt"
    try:
        guid = path.read_text(encoding="utf-8").strip()
    except (OSError, UnicodeDecodeError) as exc:
        raise FmiError(f"cannot read {path} to check the GUID: {exc}") from None
    if not guid:
        raise FmiError(f"{path} is empty")
    return guid


class AcrobikeSlave(Fmi2Slave):
    """Co-simulation slave around one stepping model (subclasses set VARIABLES and MODEL).

    VARIABLES: dicts with name, type, causality, variability, start, description and, for
    parameters, min and max, for outputs read (from the build). MODEL: a class with
    ``__init__(values)`` (raises on bad parameters), optionally ``notices`` (messages logged as warnings
    when initialisation ends), ``step(t, h, values)``, ``source`` (the object the outputs are read from,
    each by its ``read``), ``output(name)`` for each calculated parameter, ``get_state()`` (a tuple of
    numbers) and ``set_state(state)``; see the *_model modules.

    Host mistakes (unknown value reference, wrong type, setting an output, a fixed parameter
    after initialisation, a parameter outside its bounds, state bytes that are not this FMU's)
    raise FmiError. A step that fails or would give a non-finite output returns False
    (fmi2Discard) with a logged message, and leaves the model at its state before the step.
    """

    VARIABLES: tuple = ()
    MODEL = None
    MODEL_IDENTIFIER = ""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._guid = str(kwargs.get("guid") or "")
        if "guid" in kwargs:  # the export library always passes it; pythonfmu's builder never does
            expected = _guid_of(self.resources)
            if self._guid != expected:
                raise FmiError(f"GUID {self._guid or '(empty)'} does not match this FMU's {expected}")
        # _values (parameters, inputs) and _outputs (outputs, calculated parameters) are changed in
        # place only: the readers below are bound to them
        self._values = {v["name"]: v["start"] for v in self.VARIABLES if v["causality"] in ("parameter", "input")}
        self._outputs = {}
        self._model = None
        self._time = 0.0
        self._phase = "instantiated"
        self._inputs = [v["name"] for v in self.VARIABLES if v["causality"] == "input" and v["type"] == "Real"]
        outputs = [v for v in self.VARIABLES if v["causality"] == "output"]
        self._step_outputs = tuple(v["name"] for v in outputs)  # valueReference order
        self._output_readers = tuple(reader(v["read"]) for v in outputs)
        self._real_output_index = [i for i, v in enumerate(outputs) if v["type"] == "Real"]
        self._calculated = [v["name"] for v in self.VARIABLES if v["causality"] == "calculatedParameter"]
        self._state_variables = [v for v in self.VARIABLES if v["causality"] in ("parameter", "input")]
        self._by_vr: dict[int, dict] = {}
        self._read = {t: {} for t in _TYPES}  # type -> vr -> reader of the current value
        self._real_inputs = {}  # vr -> name: the Real inputs, settable in every phase without checks
        for v in self.VARIABLES:
            self._register(v)

    # ----- variables ----------------------------------------------------------------
    def _register(self, v):
        name, typ = v["name"], v["type"]
        kw = dict(causality=getattr(Fmi2Causality, v["causality"]),
                  variability=getattr(Fmi2Variability, v["variability"]), description=v["description"])
        if v["causality"] in ("parameter", "input"):
            var = _TYPES[typ](name, start=v["start"], getter=partial(self._values.__getitem__, name),
                              setter=partial(self._values.__setitem__, name), **kw)
        else:
            # through a weak proxy: no reference cycle, so a freed instance goes at once (no wait for the gc)
            var = _TYPES[typ](name, getter=partial(AcrobikeSlave._output, weakref.proxy(self), name), **kw)
        self.register_variable(var)
        vr = var.value_reference
        self._by_vr[vr] = dict(v, vr=vr)
        store = self._values if v["causality"] in ("parameter", "input") else self._outputs
        self._read[typ][vr] = partial(store.__getitem__, name)
        if v["causality"] == "input" and typ == "Real":
            self._real_inputs[vr] = name

    def _output(self, name):
        """Output or calculated parameter; before initialisation from a model of the current
        parameters; NaN (Integer: 0) when they are invalid."""
        if name in self._outputs:
            return self._outputs[name]
        default = math.nan if next(v["type"] for v in self.VARIABLES if v["name"] == name) == "Real" else 0
        try:
            model = self.MODEL(dict(self._values))
            if name in self._step_outputs:
                return self._output_readers[self._step_outputs.index(name)](model.source)
            return model.output(name)
        except Exception:  # noqa: BLE001 - nothing may escape a getter
            return default

    def _read_outputs(self, model) -> list:
        """The outputs' values on the model, in valueReference order."""
        source = model.source
        return [read(source) for read in self._output_readers]

    def _publish_outputs(self):
        """The model's outputs into _outputs, where the readers find them."""
        self._outputs.update(zip(self._step_outputs, self._read_outputs(self._model), strict=True))

    def _describe(self, vr) -> str:
        v = self._by_vr.get(vr)
        return f"value reference {vr}" if v is None else f"value reference {vr} ({v['name']})"

    def _lookup(self, vr, typ: str) -> dict:
        """The variable of a value reference of type typ; FmiError otherwise."""
        v = self._by_vr.get(vr)
        if v is None:
            raise FmiError(f"{self._describe(vr)} does not exist in {self.MODEL_IDENTIFIER} "
                           f"(valid: 0..{len(self._by_vr) - 1})")
        if v["type"] != typ:
            raise FmiError(f"{self._describe(vr)} is {v['type']}, not {typ}: use fmi2Get/Set{v['type']}")
        return v

    def _get(self, typ, vrs):
        read = self._read[typ]
        try:
            return [read[vr]() for vr in vrs]
        except KeyError:  # an unknown reference, or an output before initialisation
            return [self.vars[self._lookup(vr, typ)["vr"]].getter() for vr in vrs]

    def _check_settable(self, v, vr):
        causality = v["causality"]
        if causality not in ("parameter", "input"):
            raise FmiError(f"{self._describe(vr)} is {'an' if causality == 'output' else 'a'} {causality} "
                           "and cannot be set")
        if causality == "parameter" and v["variability"] == "fixed" and self._phase == "step":
            raise FmiError(f"{self._describe(vr)} is a fixed parameter: set it before fmi2ExitInitializationMode")

    def _convert(self, v, vr, value):
        """The value in the variable's type, checked against its bounds (parameters)."""
        if v["type"] == "Boolean":
            return bool(value)
        if v["type"] == "Integer":
            value = int(value)
        else:
            value = float(value)
        lo, hi = v.get("min"), v.get("max")
        if v["causality"] == "parameter" and lo is not None and not lo <= value <= hi:
            raise FmiError(f"{self._describe(vr)} = {value!r} is outside its bounds [{lo!r}, {hi!r}]")
        return value

    def _set(self, typ, vrs, values):
        if len(vrs) != len(values):
            raise FmiError(f"{len(vrs)} value references but {len(values)} values")
        checked = []
        for vr, value in zip(vrs, values, strict=True):
            v = self._lookup(vr, typ)
            self._check_settable(v, vr)
            checked.append((v["name"], self._convert(v, vr, value)))
        self._values.update(checked)  # all or nothing

    def get_real(self, vrs):
        return self._get("Real", vrs)

    def get_integer(self, vrs):
        return self._get("Integer", vrs)

    def get_boolean(self, vrs):
        return self._get("Boolean", vrs)

    def get_string(self, vrs):
        for vr in vrs:
            self._lookup(vr, "String")
        return []

    def set_real(self, vrs, values):
        try:
            names = [self._real_inputs[vr] for vr in vrs]
        except KeyError:  # parameters, or a mistake
            return self._set("Real", vrs, values)
        if len(names) != len(values):
            raise FmiError(f"{len(vrs)} value references but {len(values)} values")
        for name, value in zip(names, values, strict=True):
            self._values[name] = value

    def set_integer(self, vrs, values):
        self._set("Integer", vrs, values)

    def set_boolean(self, vrs, values):
        self._set("Boolean", vrs, values)

    def set_string(self, vrs, values):
        for vr in vrs:
            self._lookup(vr, "String")

    def _fail(self, message):
        """Log why doStep returns False (fmi2Discard)."""
        self.log(message, Fmi2Status.discard)

    # ----- life cycle ---------------------------------------------------------------
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        if not math.isfinite(start_time):
            raise FmiError(f"start time must be finite, got {start_time!r}")
        self._time = float(start_time)

    def enter_initialization_mode(self):
        self._phase = "initialization"

    def exit_initialization_mode(self):
        try:
            self._model = self.MODEL(dict(self._values))
        except Exception as exc:  # noqa: BLE001
            self._model = None
            self._outputs.clear()
            raise FmiError(f"invalid parameters: {exc}; set valid ones and call it again") from None
        for notice in getattr(self._model, "notices", ()):
            self.log(notice, Fmi2Status.warning)
        self._outputs.clear()
        self._outputs.update((name, self._model.output(name)) for name in self._calculated)
        self._publish_outputs()
        self._phase = "step"

    def do_step(self, current_time, step_size):
        try:
            if self._model is None:
                self._fail("doStep refused: the FMU is not initialised")
                return False
            t, h = float(current_time), float(step_size)
            if not (math.isfinite(h) and h > 0.0):
                self._fail(f"doStep refused: communication step size must be > 0 s, got {h!r}")
                return False
            if not math.isfinite(t) or abs(t - self._time) > max(RATIO_TOL * h, 64 * 2.2e-16 * abs(self._time)):
                self._fail(f"doStep refused: step starts at t = {t!r} s, but the FMU is at t = {self._time!r} s")
                return False
            for name in self._inputs:
                value = self._values[name]
                if not math.isfinite(value):
                    self._fail(f"doStep refused at t = {t!r} s: input {name} must be finite, got {value!r}")
                    return False
            model = self._model
            saved, saved_outputs = model.get_state(), dict(self._outputs)
            try:   # the step, its outputs and the FMU's time change together or not at all (a SIGINT inside)
                model.step(t, h, self._values)
                outputs = self._read_outputs(model)
                bad = next((i for i in self._real_output_index if not math.isfinite(outputs[i])), None)
                if bad is None:
                    self._outputs.update(zip(self._step_outputs, outputs, strict=True))
                    self._time = t + h
            except BaseException:
                model.set_state(saved)
                self._outputs.clear()
                self._outputs.update(saved_outputs)
                raise
            if bad is not None:
                model.set_state(saved)
                self._fail(f"doStep discarded at t = {t!r} s, h = {h!r} s: output {self._step_outputs[bad]} "
                           f"would be {outputs[bad]!r}; the FMU stays at its state before the step")
                return False
            return True
        except Exception as exc:  # noqa: BLE001 - an escaping exception would be fmi2Error, not Discard
            detail = "" if isinstance(exc, ValueError) else "\n" + traceback.format_exc()
            self._fail(f"doStep failed at t = {current_time!r} s, h = {step_size!r} s: {exc}{detail}")
            return False

    def terminate(self):
        self._phase = "terminated"

    # ----- FMU state: a fixed binary layout, never pickle ------------------------------
    def _get_fmu_state(self):
        model_state = [] if self._model is None else [float(x) for x in self._model.get_state()]
        return self._encode_state(self._time, [float(self._values[v["name"]]) for v in self._state_variables],
                                  model_state)

    def _set_fmu_state(self, state):
        """Restore (phase, time, values, model): the instance is then in the FMI state the FMU state was
        taken in (before initialisation has ended: no model, the outputs follow the parameters)."""
        self._phase, self._time, values, self._model = state
        self._values.update(values)
        self._outputs.clear()
        if self._model is not None:
            self._outputs.update((name, self._model.output(name)) for name in self._calculated)
            self._publish_outputs()

    def _fmu_state_to_bytes(self, state):
        return state

    def _fmu_state_from_bytes(self, data):
        """Decode and check state bytes: (phase, time, values, restored model or None); FmiError if not
        this FMU's."""
        phase, time, numbers, model_state = self._decode_state(bytes(data))
        values = {}
        for v, x in zip(self._state_variables, numbers, strict=True):
            values[v["name"]] = x if v["type"] == "Real" else (bool(x) if v["type"] == "Boolean" else int(x))
        if phase in ("instantiated", "initialization"):
            if model_state:
                raise FmiError(f"not a state of this FMU: a model state in phase {phase}")
            return phase, time, values, None
        try:
            if values == self._values and self._model is not None:
                model = copy.copy(self._model)  # set_state replaces attributes, never mutates shared ones
            else:
                model = self.MODEL(dict(values))
            model.set_state(model_state)
        except Exception as exc:  # noqa: BLE001
            raise FmiError(f"not a state of this FMU: {exc}") from None
        return phase, time, values, model

    def _encode_state(self, time, values, model_state) -> bytes:
        ident, guid = self.MODEL_IDENTIFIER.encode(), self._guid.encode()
        out = bytearray(STATE_MAGIC)
        out += struct.pack("<HH", STATE_VERSION, len(ident)) + ident
        out += struct.pack("<H", len(guid)) + guid
        out += struct.pack("<B", PHASES.index(self._phase))
        out += struct.pack("<dI", time, len(values)) + struct.pack(f"<{len(values)}d", *values)
        out += struct.pack("<I", len(model_state)) + struct.pack(f"<{len(model_state)}d", *model_state)
        out += struct.pack("<I", zlib.crc32(out))
        return bytes(out)

    def _decode_state(self, data: bytes):
        """(phase, time, values, model state) from bytes of _encode_state; FmiError naming what is wrong."""
        if len(data) < len(STATE_MAGIC) + 4 or not data.startswith(STATE_MAGIC):
            raise FmiError(f"not a state of this FMU: {len(data)} bytes without the acrobike state header")
        if struct.unpack("<I", data[-4:])[0] != zlib.crc32(data[:-4]):
            raise FmiError("not a state of this FMU: checksum mismatch (truncated or altered bytes)")
        read = _Reader(data[len(STATE_MAGIC):-4])
        version = read("<H", "format version")[0]
        if version != STATE_VERSION:
            raise FmiError(f"state format version {version} is not supported (this FMU reads {STATE_VERSION})")
        ident = read.text("model identifier")
        if ident != self.MODEL_IDENTIFIER:
            raise FmiError(f"not a state of this FMU: it belongs to {ident!r}, this is {self.MODEL_IDENTIFIER!r}")
        guid = read.text("GUID")
        if guid != self._guid:
            raise FmiError(f"not a state of this FMU: it was saved by GUID {guid}, this is {self._guid}")
        code = read("<B", "FMI state")[0]
        if code >= len(PHASES):
            raise FmiError(f"not a state of this FMU: FMI state code {code}")
        time = read("<d", "time")[0]
        values = read.numbers("values")
        if len(values) != len(self._state_variables) or not math.isfinite(time):
            raise FmiError(f"not a state of this FMU: {len(values)} values at t = {time!r}, "
                           f"expected {len(self._state_variables)}")
        model_state = read.numbers("model state")
        if read.pos != len(read.data):
            raise FmiError(f"not a state of this FMU: {len(read.data) - read.pos} bytes too many")
        return PHASES[code], time, values, model_state


class _Reader:
    """Reads the fields of a state's bytes in order; FmiError when they run out."""

    def __init__(self, data: bytes):
        self.data, self.pos = data, 0

    def __call__(self, fmt: str, what: str) -> tuple:
        size = struct.calcsize(fmt)
        if self.pos + size > len(self.data):
            raise FmiError(f"not a state of this FMU: truncated in its {what}")
        values = struct.unpack_from(fmt, self.data, self.pos)
        self.pos += size
        return values

    def text(self, what: str) -> str:
        """A u16 length and that many UTF-8 bytes."""
        (n,) = self("<H", what)
        return self(f"<{n}s", what)[0].decode("utf-8", "replace")

    def numbers(self, what: str) -> tuple:
        """A u32 count and that many float64."""
        (n,) = self("<I", what)
        return self(f"<{n}d", what)
