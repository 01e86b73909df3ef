"""Base class of the acrobike slaves: variables from a spec table, guarded callbacks, full state."""

from __future__ import annotations

import math
import pickle
import traceback

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status

_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean}
_CAST = {"Real": float, "Integer": int, "Boolean": bool}


class StepError(Exception):
    """A step or an initialisation that must be refused; the message names the variable and value."""


def option(values, name: str, names: dict[int, str]) -> str:
    """The option name for the Integer parameter ``name``; an unknown code raises StepError."""
    code = values[name]
    if code not in names:
        choices = ", ".join(f"{c} {n}" for c, n in sorted(names.items()))
        raise StepError(f"parameter {name} must be one of {choices}; got {code!r}")
    return names[code]


class AcrobikeSlave(Fmi2Slave):
    """Co-simulation slave around one stepping model (subclasses set VARIABLES and MODEL).

    VARIABLES: dicts with name, type, causality, variability, start, description (from the build).
    MODEL: a class with ``__init__(values)`` (raises on bad parameters), ``step(t, h, values)``,
    ``output(name)`` and ``get_state()``/``set_state()``; see the *_model modules.

    Every callback that can fail is guarded: a failure is logged (category logStatusError) and
    turns into fmi2Discard for doStep; the model state is then the one before the step.
    Bad parameters found at exitInitializationMode are logged there and make every doStep
    return fmi2Discard.
    """

    VARIABLES: tuple = ()
    MODEL = None
    _STATE_KEYS = ("_values", "_model", "_time", "_error", "_phase")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._values = {v["name"]: v["start"] for v in self.VARIABLES if v["causality"] in ("parameter", "input")}
        self._model = None
        self._time = 0.0
        self._error = None  # sticky error: bad parameters
        self._phase = "instantiated"
        self._inputs = [v["name"] for v in self.VARIABLES if v["causality"] == "input" and v["type"] == "Real"]
        self._real_params = [v["name"] for v in self.VARIABLES if v["causality"] == "parameter" and v["type"] == "Real"]
        for v in self.VARIABLES:
            self._register(v)

    # ----- variables ----------------------------------------------------------------
    def _register(self, v):
        name, typ = v["name"], v["type"]
        kw = dict(causality=getattr(Fmi2Causality, v["causality"]),
                  variability=getattr(Fmi2Variability, v["variability"]), description=v["description"])
        if v["causality"] in ("parameter", "input"):
            cast = _CAST[typ]
            getter = lambda n=name: self._values[n]  # noqa: E731
            setter = lambda value, n=name, c=cast: self._values.__setitem__(n, c(value))  # noqa: E731
            var = _TYPES[typ](name, start=v["start"], getter=getter, setter=setter, **kw)
        else:
            nan = math.nan if typ == "Real" else 0
            var = _TYPES[typ](name, getter=lambda n=name, d=nan: self._output(n, d), **kw)
        self.register_variable(var)

    def _output(self, name, default):
        """Output or calculated parameter; NaN (Integer: 0) when the parameters are invalid."""
        try:
            model = self._model if self._model is not None else self._provisional()
            return default if model is None else model.output(name)
        except Exception:  # noqa: BLE001 - nothing may escape a getter
            return default

    def _provisional(self):
        """The model of the current parameters, for getReal before exitInitializationMode."""
        if self._error is not None:
            return None
        try:
            return self.MODEL(dict(self._values))
        except Exception:  # noqa: BLE001
            return None

    def _fail(self, message):
        self.log(message, Fmi2Status.error)

    # ----- life cycle ---------------------------------------------------------------
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        try:
            self._time = float(start_time)
        except Exception as exc:  # noqa: BLE001
            self._error = f"setupExperiment: bad start time {start_time!r}: {exc}"
            self._fail(self._error)

    def enter_initialization_mode(self):
        self._phase = "initialization"

    def exit_initialization_mode(self):
        self._phase = "step"
        try:
            for name in self._real_params:
                value = self._values[name]
                if not math.isfinite(value):
                    raise StepError(f"parameter {name} must be finite, got {value!r}")
            self._model = self.MODEL(dict(self._values))
        except Exception as exc:  # noqa: BLE001
            self._model = None
            self._error = f"invalid parameters: {exc}"
            self._fail(f"exitInitializationMode: {self._error}; every doStep will be refused (fmi2Discard)")

    def do_step(self, current_time, step_size):
        try:
            if self._error is not None:
                self._fail(f"doStep refused: {self._error}")
                return False
            if self._model is None:
                self._fail("doStep refused: called before exitInitializationMode")
                return False
            t, h = float(current_time), float(step_size)
            if not (math.isfinite(h) and h > 0.0):
                self._fail(f"doStep refused: communication step size must be > 0 s, got {h!r}")
                return False
            if not math.isfinite(t) or abs(t - self._time) > max(1e-9 * h, 64 * 2.2e-16 * abs(self._time)):
                self._fail(f"doStep refused: step starts at t = {t!r} s, but the FMU is at t = {self._time!r} s")
                return False
            for name in self._inputs:
                value = self._values[name]
                if not math.isfinite(value):
                    self._fail(f"doStep refused at t = {t!r} s: input {name} must be finite, got {value!r}")
                    return False
            saved = self._model.get_state()
            try:
                self._model.step(t, h, self._values)
            except Exception:
                self._model.set_state(saved)
                raise
            self._time = t + h
            return True
        except Exception as exc:  # noqa: BLE001 - an escaping exception would be fmi2Fatal
            detail = "" if isinstance(exc, (ValueError, StepError)) else "\n" + traceback.format_exc()
            self._fail(f"doStep failed at t = {current_time!r} s, h = {step_size!r} s: {exc}{detail}")
            return False

    def terminate(self):
        self._phase = "terminated"

    # ----- full FMU state (hooks of the pythonfmu binary) -----------------------------
    def _get_fmu_state(self):
        # The binary keeps the returned object as the fmi2FMUstate: return an immutable snapshot.
        try:
            return pickle.dumps({k: getattr(self, k) for k in self._STATE_KEYS}, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception as exc:  # noqa: BLE001
            self._fail(f"getFMUstate failed: {exc}")
            return b""

    def _set_fmu_state(self, state):
        try:
            self.__dict__.update(pickle.loads(state))
        except Exception as exc:  # noqa: BLE001
            self._fail(f"setFMUstate: not a state of this FMU: {exc}")

    @staticmethod
    def _fmu_state_to_bytes(state):
        return state

    @staticmethod
    def _fmu_state_from_bytes(state):
        return bytes(state)
