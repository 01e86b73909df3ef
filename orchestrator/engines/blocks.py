"""The blocks of a run as objects: a setup's plant, controller, drive and sensors, built, reset to the start
and checked against the run's steps (``build``), for the loop that steps them (orchestrator.engines.direct.run_blocks)
and the batch engine, which refuses what the blocks would.
"""

from __future__ import annotations

from dataclasses import dataclass

from controller import Sensors, Supervisor
from motor import DCMotorDrive
from motor.actuator import TorqueActuator
from plant import BicyclePlant

from ..runtypes import Setup, base_steps, check_push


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
    plant = BicyclePlant(plant_params, setup.limit_model, setup.max_substep, setup.compiled_plant)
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
