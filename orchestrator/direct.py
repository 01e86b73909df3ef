"""Direct simulation: plant, motor drive and controller composed in-process (no FMI).

It steps the blocks in the signal-flow order the co-simulation master uses (Gauss-Seidel:
sensors → controller → motor or actuator → plant) on a common base step, each block at its own communication
step, so it is the reference the FMUs and the master are held to. ``simulate_direct`` runs the batch
engine's loop over the models' kernels (orchestrator.batch); ``run_blocks`` steps the blocks as
objects in the same order (a controller that is not a kernel, the sweeps' scalar engine).

Recorded row at time t: the plant's state at t, and the controller and actuator outputs
applied over the plant step that starts at t.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from controller import ControllerParams, SensorParams, Sensors, Supervisor
from motor import DCMotorDrive, MotorParams
from motor.actuator import ActuatorParams, TorqueActuator
from plant import BicyclePlant, PlantParams, Pulse
from plant.tolerances import RATIO_TOL

from .interrupt import Interrupted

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
#: (its org.acrobike.record annotation, orchestrator.ssp).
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


@dataclass
class Blocks:
    """The blocks of a setup, reset to its start, and their steps as whole numbers of the base step h."""

    plant: BicyclePlant
    controller: Supervisor
    drive: DCMotorDrive | None
    h: float
    n_plant: int
    n_motor: int
    n_ctrl: int
    n_out: int
    n_steps: int
    sensors: Sensors | None = None
    n_sens: int = 1
    actuator: TorqueActuator | None = None  # at the drive's step n_motor


def build(setup: Setup) -> Blocks:
    """The setup's plant, controller and drive; a rate, stop time, step or parameter that does not fit raises
    ValueError, so that the loop raises only the model's own errors."""
    rates = setup.rates
    n_plant, n_motor, n_ctrl, n_out = (rates.ratio(k) for k in ("plant", "motor", "controller", "output"))
    n_steps = base_steps(setup.stop_time, rates.base, "stop_time")
    plant_params = setup.plant
    if setup.motor is not None and setup.motor.reflect_rotor_inertia:
        # the rotor turns at θ̇b + R·θ̇p: its inertia belongs in the plant's M(θ)
        plant_params = plant_params.with_(J_rotor=setup.motor.J_rotor, gear_ratio=setup.motor.R)
    plant = BicyclePlant(plant_params, setup.limit_model, setup.max_substep)
    plant.reset(*setup.x0)
    ctrl = Supervisor(setup.controller, setup.controller_model or setup.plant)
    drive = DCMotorDrive(setup.motor) if setup.motor is not None else None
    sensors = Sensors(setup.sensors) if setup.sensors is not None else None
    if setup.actuator is not None and drive is not None:
        raise ValueError("a system has a motor drive or a torque actuator, not both")
    actuator = TorqueActuator(setup.actuator) if setup.actuator is not None else None
    # steps the blocks would refuse in the loop are refused here, before it
    plant.substeps(n_plant * rates.base)
    check_push(setup.disturbance, n_plant * rates.base)
    ctrl.check_step(n_ctrl * rates.base)
    if drive is not None:
        drive.step_ratio(n_motor * rates.base)
    n_sens = rates.ratio("sensors") if sensors is not None else 1
    if sensors is not None:
        sensors.check_step(n_sens * rates.base)
    return Blocks(plant, ctrl, drive, rates.base, n_plant, n_motor, n_ctrl, n_out, n_steps, sensors, n_sens,
                  actuator)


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


def simulate_direct(setup: Setup, progress=None, stop=None) -> np.ndarray:
    """Run the setup in-process: plant, controller and drive stepped as the master steps the FMUs.

    The run is the batch engine's (orchestrator.batch.run_one): numba's build of the kernels when numba is
    installed, the same kernels as Python otherwise, to the same bits.

    Parameters
    ----------
    setup : Setup
        Blocks' parameters, initial state, push, rates and stop time (``Scenario.to_setup``).
    progress : callable, optional
        Called with the fraction done, 0 before the run and 1 after it.
    stop : callable, optional
        Called before the run; when it returns true the run does not start (Interrupted).

    Returns
    -------
    ndarray
        RECORD_DTYPE rows, one per output instant from 0 to the stop time.

    Raises
    ------
    ValueError
        A rate, stop time, step or parameter that does not fit (before the run), or a run the models stop
        (a non-finite torque, say), with the instant it stopped at.
    """
    from .batch import STATUS_TEXT, simulate_batch

    if stop is not None and stop():
        raise Interrupted(0.0)
    if progress is not None:
        progress(0.0)
    table, traces = simulate_batch([setup], traces=True)
    rows, status = traces[0], int(table["status"][0])
    if status:
        at = rows["time"][-1] if len(rows) else 0.0
        raise ValueError(f"the run stopped at t = {at:.6g} s: {STATUS_TEXT[status]}")
    if progress is not None:
        progress(1.0)
    return rows


def run_blocks(blocks: Blocks, disturbance: Pulse, progress=None, stop=None) -> np.ndarray:
    """Step built blocks, objects, to the end in the batch engine's order: the loop for a controller that is
    not a kernel (a replayed plan, orchestrator.optimal_check) and the scalar engine of the sweeps (the classes
    the FMUs run); the model's errors raise with their messages.

    Parameters
    ----------
    blocks : Blocks
        What ``build`` returns.
    disturbance : plant.Pulse
        The push on the bicycle joint.
    progress, stop : callable, optional
        As in ``simulate_direct``.

    Returns
    -------
    ndarray
        RECORD_DTYPE rows.
    """
    plant, ctrl, drive = blocks.plant, blocks.controller, blocks.drive
    h, n_plant, n_motor, n_ctrl, n_out, n_steps = (blocks.h, blocks.n_plant, blocks.n_motor, blocks.n_ctrl,
                                                   blocks.n_out, blocks.n_steps)
    h_plant, h_motor, h_ctrl = n_plant * h, n_motor * h, n_ctrl * h
    sensors, n_sens, actuator = blocks.sensors, blocks.n_sens, blocks.actuator
    seen = plant.x  # what the controller sees: the state, or the sensors' outputs
    drive_values = getattr(ctrl, "drive_values", None)

    rows = np.zeros(n_steps // n_out + 1, dtype=RECORD_DTYPE)
    tau = tau_ref = 0.0
    i_a = v_a = 0.0
    r = 0
    progress_every = max(1, n_steps // 100)
    for k in range(n_steps + 1):
        t = k * h
        x = plant.x
        if sensors is None:   # the controller sees the state (recorded at every row, the last one too)
            seen = x
        if k < n_steps:
            if sensors is not None and k % n_sens == 0:
                seen = sensors.do_step(t, n_sens * h, x)
            if k % n_ctrl == 0:
                tau_ref = ctrl.do_step(t, h_ctrl, seen)
            if actuator is not None:
                if k % n_motor == 0:
                    tau = actuator.step(t, h_motor, tau_ref)
            elif drive is None:
                tau = tau_ref
            elif k % n_motor == 0:
                drive.step(h_motor, tau_ref, x[3])
                tau, i_a, v_a = drive.tau, drive.i_a, drive.v_a
                if drive_values is not None:   # what a user's controller may measure of the drive
                    drive_values["i_a"], drive_values["tau"] = i_a, tau
        tau_d = disturbance(t)
        if k % n_out == 0:
            if stop is not None and stop():
                raise Interrupted(t)
            rows[r] = record(t, x[0], x[1], x[2], x[3], tau, tau_ref, tau_d, ctrl.mode, plant.at_limit_b,
                             plant.at_limit_p, i_a, v_a, seen[0], seen[1], seen[2], seen[3])
            r += 1
        if k < n_steps and k % n_plant == 0:
            plant.step(h_plant, tau, tau_d)
        if progress is not None and k % progress_every == 0:
            progress(k / n_steps)
    return rows[:r]
