"""The torque actuator of the ideal-actuator systems: a first-order torque response and torque noise.

Without a drive (no [motor] block) the plant gets the torque reference. The actuator puts between
them what a torque-controlled drive adds at the level of the joint torque:

* a first-order lag 1/(1 + T_tau·s) of τ_ref, discretised exactly over each communication step h with
  τ_ref held (zero-order hold): y ← τ_ref + (y − τ_ref)·e^(−h/T_tau); T_tau = 0 is no lag, y = τ_ref;
* a white Gaussian torque noise of standard deviation sigma_tau, drawn at the instants n·noise_period
  and held (a step takes the draw of the last instant before its end); the draw is counter-based as
  the sensors' (controller.sensors.gaussian: a function of the seed and n alone), so that every path
  reproduces a run from its seed.

τ = y + noise is held over the step. The actuator steps at the drive's rate (rates.motor) in the
direct simulation, the batch engine and the master. With T_tau = 0 and sigma_tau = 0 (the defaults),
τ = τ_ref bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Mapping, NamedTuple

from controller.sampling import sample_range
from controller.sensors import gaussian
from plant.kernel import kernel
from plant.parameterset import ParameterSet
from plant.parameterset import parameter as _p

#: Added to the actuator's seed for its draws: the sensors' seeds are below 2³¹, so the two streams
#: differ even for equal seeds.
SEED_OFFSET = 2**31


@dataclass(frozen=True)
class ActuatorParams(ParameterSet):
    """The torque response and noise of the ideal actuator; no lag and no noise by default."""

    KIND = "actuator"

    T_tau: float = _p(0.0, "s", "time constant of the first-order torque response 1/(1 + T_tau s), 0: none "
                      "(tau = tau_ref)", "our choice, for the robustness benchmark of docs/benchmark.md", (0.0, 10.0))
    sigma_tau: float = _p(0.0, "N m", "torque noise, standard deviation of the Gaussian draw added to tau, 0: none",
                          "our choice, for the robustness benchmark of docs/benchmark.md", (0.0, 1e4))
    noise_period: float = _p(1e-3, "s", "interval of the noise draws, each held until the next (start: the "
                             "controller's sample period)", "our choice", (1e-6, 1.0))
    seed: int = _p(0, "", "seed of the noise", "our choice", (0, 2**31 - 1))

    def __post_init__(self) -> None:
        value = self.seed
        if isinstance(value, bool) or not isinstance(value, int) and not float(value).is_integer():
            raise ValueError(f"actuator parameter seed must be an integer, got {value!r}")
        object.__setattr__(self, "seed", int(value))
        for name, _, unit, _, _, lo, hi in self.field_info():
            value = getattr(self, name)
            if isinstance(value, bool) or not lo <= value <= hi:
                raise ValueError(f"actuator parameter {name} = {value!r} {unit} is outside its bounds "
                                 f"[{lo!r}, {hi!r}]")


def from_fmu_values(values: Mapping[str, Any]) -> ActuatorParams:
    """The ActuatorParams of TorqueActuator.fmu's parameter values (its fields by name; other names are
    ignored), the one mapping of the FMU and the orchestrator; ValueError for a value ActuatorParams refuses.
    (Here, not in motor.fmu_values: DCMotorDrive.fmu bundles no controller package, which this module needs.)"""
    return ActuatorParams.from_dict({f.name: values[f.name] for f in fields(ActuatorParams)})


class ActuatorConstants(NamedTuple):
    """The actuator's numbers as the kernels read them (``ActuatorParams``, the lag over one step)."""

    sigma_tau: float
    noise_period: float
    seed: float
    lag_coefficient: float
    """a = e^(−h/T_tau), the lag over one held step of h (0 without a lag)"""


def lag_coefficient(T_tau: float, h: float) -> float:
    """e^(−h/T_tau): the lag's decay over a step of h [s] with the input held; 0 for T_tau = 0 (no lag)."""
    return math.exp(-h / T_tau) if T_tau > 0.0 else 0.0


@kernel
def respond(A, lag, tau_ref, t, h):
    """One step of h from t with tau_ref held: (the lag's new state, the torque held over the step) [N m]."""
    a = A.lag_coefficient
    lag = tau_ref if a == 0.0 else tau_ref + (lag - tau_ref) * a
    if A.sigma_tau == 0.0:
        return lag, lag
    n = sample_range(A.noise_period, t, h, 0)[1] - 1   # the last draw's instant before t + h
    return lag, lag + A.sigma_tau * gaussian(int(A.seed) + SEED_OFFSET, max(n, 0), 0)


class TorqueActuator:
    """τ from τ_ref: the first-order lag and the held noise draw (``respond``), one communication step at a time."""

    def __init__(self, params: ActuatorParams | None = None):
        self.params = params if params is not None else ActuatorParams()
        self._coefficients: dict[float, float] = {}
        self.reset()

    def reset(self) -> None:
        """Back to rest: the lag at 0 N m, no torque."""
        self.lag = 0.0
        self.tau = 0.0

    def step_constants(self, h: float) -> ActuatorConstants:
        """The kernels' constants for a step of h [s]."""
        a = self._coefficients.get(h)
        if a is None:
            a = self._coefficients[h] = lag_coefficient(self.params.T_tau, h)
        p = self.params
        return ActuatorConstants(p.sigma_tau, p.noise_period, float(p.seed), a)

    def step(self, t: float, h: float, tau_ref: float) -> float:
        """Advance from t by h with the reference held.

        Parameters
        ----------
        t : float
            Start of the step [s].
        h : float
            Its length [s]; ValueError unless h > 0.
        tau_ref : float
            The torque reference [N m]; ValueError unless finite.

        Returns
        -------
        float
            τ, held over the step [N m].
        """
        if not (math.isfinite(h) and h > 0.0):
            raise ValueError(f"step size h must be > 0 s, got {h!r}")
        if not math.isfinite(tau_ref):
            raise ValueError(f"input tau_ref must be finite, got {tau_ref!r}")
        self.lag, self.tau = respond(self.step_constants(h), self.lag, float(tau_ref), t, h)
        return self.tau

    def get_state(self) -> tuple[float, float]:
        """(the lag's state, τ) [N m]."""
        return self.lag, self.tau

    def set_state(self, state) -> None:
        """Restore ``get_state``'s numbers; ValueError if they do not fit."""
        state = tuple(float(v) for v in state)
        if len(state) != 2:
            raise ValueError(f"not an actuator state: {len(state)} numbers, expected 2")
        self.lag, self.tau = state
