"""Direct simulation: plant, motor drive and controller composed in-process (no FMI).

It steps the blocks in the signal-flow order the co-simulation master uses (Gauss-Seidel:
sensors → controller → motor or actuator → plant) on a common base step, each block at its own communication
step, so it is the reference the FMUs and the master are held to. ``simulate_direct`` runs the batch
engine's loop over the models' kernels (orchestrator.engines.batch); ``run_blocks`` steps the blocks as
objects in the same order (a controller that is not a kernel, the sweeps' scalar engine), as
orchestrator.engines.blocks builds them.

Recorded row at time t: the plant's state at t, and the controller and actuator outputs
applied over the plant step that starts at t.
"""

from __future__ import annotations

import numpy as np

from plant import Pulse

from ..interrupt import Interrupted
from ..runtypes import RECORD_DTYPE, Setup, record
from .batch import STATUS_TEXT, simulate_batch
from .blocks import Blocks


def simulate_direct(setup: Setup, progress=None, stop=None) -> np.ndarray:
    """Run the setup in-process: plant, controller and drive stepped as the master steps the FMUs.

    The run is the batch engine's (orchestrator.engines.batch.run_one): numba's build of the kernels when numba is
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
    not a kernel (a replayed plan, orchestrator.studies.optimal_check) and the scalar engine of the sweeps (the classes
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
    plant, ctrl = blocks.plant, blocks.controller
    h, n_plant, n_motor, n_ctrl, n_out, n_steps = (blocks.h, blocks.n_plant, blocks.n_motor, blocks.n_ctrl,
                                                   blocks.n_out, blocks.n_steps)
    h_plant, h_motor, h_ctrl = n_plant * h, n_motor * h, n_ctrl * h
    sensors, n_sens = blocks.sensors, blocks.n_sens
    seen = plant.x  # what the controller sees: the state, or the sensors' outputs
    torque_only = blocks.drive is None and blocks.actuator is None   # the ideal actuator: τ = τ_ref

    rows = np.zeros(n_steps // n_out + 1, dtype=RECORD_DTYPE)
    tau = tau_ref = i_a = v_a = 0.0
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
            if torque_only:
                tau = tau_ref
            elif k % n_motor == 0:
                tau, i_a, v_a = _actuate(blocks, t, h_motor, tau_ref, x[3])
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


def _actuate(blocks: Blocks, t: float, h_motor: float, tau_ref: float, omega_p: float) -> tuple[float, float, float]:
    """One step of the torque actuator or of the drive from t: (τ [N m], i_a [A], v_a [V]; 0 A, 0 V without the
    drive). A user's controller that measures the drive (``drive_values``) is told its current and torque."""
    if blocks.actuator is not None:
        return blocks.actuator.step(t, h_motor, tau_ref), 0.0, 0.0
    drive = blocks.drive
    drive.step(h_motor, tau_ref, omega_p)
    drive_values = getattr(blocks.controller, "drive_values", None)
    if drive_values is not None:
        drive_values["i_a"], drive_values["tau"] = drive.i_a, drive.tau
    return drive.tau, drive.i_a, drive.v_a
