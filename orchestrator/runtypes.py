"""The types every path of a run shares: what a run needs (``Setup``, ``Rates``) and what it records
(``RECORD_DTYPE``, one row per output instant, made by ``record``).

The direct simulation, the batch engine and the co-simulation master take a ``Setup`` (``Scenario.to_setup``)
and return ``RECORD_DTYPE`` rows; a scenario's checks (``base_steps``, ``check_push``) are the engines' own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from controller import ControllerParams, SensorParams
from motor import MotorParams
from motor.actuator import ActuatorParams
from plant import PlantParams, Pulse
from plant.tolerances import RATIO_TOL

RECORD_DTYPE = np.dtype(
    [
        ("time", "f8"),
        ("theta_b_deg", "f8"),
        ("theta_p_deg", "f8"),
        ("omega_b", "f8"),
        ("omega_p", "f8"),
        ("tau", "f8"),
        ("tau_ref", "f8"),
        ("tau_d", "f8"),
        ("mode", "i4"),
        ("at_limit_b", "i4"),
        ("at_limit_p", "i4"),
        ("i_a", "f8"),
        ("v_a", "f8"),
        ("theta_b_m_deg", "f8"),
        ("theta_p_m_deg", "f8"),
        ("omega_b_m", "f8"),
        ("omega_p_m", "f8"),
    ]
)


#: The values of a row after t, ``record``'s arguments; a system file names where each comes from
#: (its org.acrobike.record annotation, orchestrator.config.ssp).
RECORD_VALUES = ("theta_b", "theta_p", "omega_b", "omega_p", "tau", "tau_ref", "tau_d", "mode", "at_limit_b",
                 "at_limit_p", "i_a", "v_a", "theta_b_m", "theta_p_m", "omega_b_m", "omega_p_m")


def record(t, theta_b, theta_p, omega_b, omega_p, tau, tau_ref, tau_d, mode, at_limit_b, at_limit_p, i_a, v_a,
           theta_b_m, theta_p_m, omega_b_m, omega_p_m):
    """One row of RECORD_DTYPE: the plant's state at t (angles in degrees), what acts on it over the
    plant step from t, and what the controller sees at t. The direct simulation and the master record
    through it.

    Parameters
    ----------
    t : float
        The output instant [s].
    theta_b, theta_p, omega_b, omega_p : float
        The plant's state [rad, rad/s].
    tau, tau_ref, tau_d : float
        The torques acting over the step [N m].
    mode : int
        The Supervisor's mode.
    at_limit_b, at_limit_p : int
        The limit flags.
    i_a, v_a : float
        Armature current [A] and voltage [V] (0 without a drive).
    theta_b_m, theta_p_m, omega_b_m, omega_p_m : float
        What the controller sees [rad, rad/s]: the sensors' measured angles and estimated rates, the plant's
        state without sensors.

    Returns
    -------
    tuple
    """
    return (t, math.degrees(theta_b), math.degrees(theta_p), omega_b, omega_p, tau, tau_ref, tau_d, mode,
            at_limit_b, at_limit_p, i_a, v_a, math.degrees(theta_b_m), math.degrees(theta_p_m), omega_b_m, omega_p_m)

def base_steps(duration: float, base: float, what: str) -> int:
    """``duration`` as a whole number (≥ 1) of base steps; anything else raises ValueError naming ``what``.

    Parameters
    ----------
    duration : float
        [s]
    base : float
        The base step [s].
    what : str
        Its name, for the message.

    Returns
    -------
    int
    """
    if not (math.isfinite(duration) and duration > 0.0):
        raise ValueError(f"{what} must be > 0 s, got {duration!r}")
    n = round(duration / base)
    if n < 1 or abs(n * base - duration) > RATIO_TOL * duration:
        raise ValueError(f"{what} {duration!r} s is not an integer multiple of the base step {base!r} s")
    return n


@dataclass(frozen=True)
class Rates:
    """Communication steps of the blocks, s; each an integer multiple of ``base``."""

    plant: float = 1e-4
    motor: float = 1e-4
    controller: float = 1e-3
    output: float = 1e-3
    sensors: float = 1e-3

    @property
    def base(self) -> float:
        """The base step: the shortest of the communication steps [s]."""
        return min(self.plant, self.motor, self.controller, self.sensors)

    def ratio(self, name: str) -> int:
        """The block's step as a whole number of base steps; a non-integer ratio raises ValueError."""
        return base_steps(getattr(self, name), self.base, f"{name} step")


@dataclass
class Setup:
    """Everything a run needs: blocks' parameters, initial state, disturbance and rates."""

    plant: PlantParams = field(default_factory=PlantParams)
    limit_model: str = "thesis"
    controller: ControllerParams = field(default_factory=ControllerParams)
    controller_model: PlantParams | None = None  # the controller's model of the plant; None: exact
    motor: MotorParams | None = None  # None: ideal actuator, τ = τ_ref
    sensors: SensorParams | None = None  # None: the controller sees the plant's state
    actuator: ActuatorParams | None = None  # without a drive: the torque's lag and noise; None: τ = τ_ref
    x0: tuple = (0.0, 0.0, 0.0, 0.0)
    disturbance: Pulse = field(default_factory=Pulse)
    rates: Rates = field(default_factory=Rates)
    stop_time: float = 5.0
    max_substep: float = 1e-4
    compiled_plant: bool = False  # the plant steps with numba's build of its step (plant.compiler)



def check_push(pulse: Pulse, h_plant: float) -> None:
    """ValueError unless the push begins and ends on plant steps, where every path of a run applies it
    alike (the plant FMU splits a step across an edge, the direct and batch loops do not).

    Parameters
    ----------
    pulse : plant.Pulse
    h_plant : float
        The plant's communication step [s].
    """
    if pulse.duration <= 0.0:
        return
    for what, edge in (("start", pulse.start), ("end", pulse.start + pulse.duration)):
        steps = edge / h_plant
        if abs(steps - round(steps)) > 1e-6:
            raise ValueError(f"the push's {what} at {edge!r} s is not on a plant step ({h_plant!r} s); "
                             "move it or make the plant step divide it")
