"""A scenario's swing-up problem for controller.optimal, and the plan re-simulated by the direct simulation.

``problem_for`` poses the problem on a scenario's plant and drive, from its start at rest on a stop;
with a drive whose rotor the scenario's plant leaves out, the rotor is put into the plant
(J_rotor·R², Table 2.2), for the optimiser and for the re-simulation alike. ``resimulate`` flies the
plan through the scenario's blocks: open loop (the plan's current, or torque, replayed by time) or
closed loop (strategy ``optimal_tracking`` on the plan), on either limit model; ``deviation``
says how far the run strays from the plan.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from controller import Supervisor
from controller.optimal import DriveLimits, SwingupProblem, SwingupSolution
from controller.supervisor import MODE_SWING_UP_1
from controller.tracking import Trajectory, sampled_plan
from plant import PlantParams, Pulse

from ..config.scenario import Scenario
from ..engines.blocks import build
from ..engines.direct import run_blocks


def problem_for(scenario: Scenario, **options) -> tuple[SwingupProblem, Scenario]:
    """The swing-up problem of a scenario, and the scenario its plan is checked on.

    Parameters
    ----------
    scenario : Scenario
        Its plant, drive (system ``motor``) or torque limit (``controller.tau_max``), and its start,
        which must be at rest on a stop.
    **options
        SwingupProblem's fields (phases, goal, objective, limit_model, nodes, …); ``current_limit``
        (bool) goes to the drive, and ``drive_margin`` (default 1) plans on that share of its V_batt and
        I_max, leaving the rest to a tracking controller.

    Returns
    -------
    tuple
        (SwingupProblem, the scenario with the rotor in its plant where it was put there).
    """
    setup = scenario.to_setup()
    plant, motor = setup.plant, setup.motor
    current_limit = options.pop("current_limit", True)
    margin = options.pop("drive_margin", 1.0)
    if not 0.0 < margin <= 1.0:
        raise ValueError(f"the drive margin is a share in (0, 1], got {margin!r}")
    if motor is not None and plant.J_rotor == 0.0 and not motor.reflect_rotor_inertia:
        plant = plant.with_(J_rotor=motor.J_rotor, gear_ratio=motor.R)
        scenario = scenario.with_set([f"plant.J_rotor={motor.J_rotor!r}", f"plant.gear_ratio={motor.R!r}"])
    x0 = setup.x0
    if x0[2] != 0.0 or x0[3] != 0.0:
        raise ValueError(f"the swing-up starts at rest: the scenario starts with rates ({x0[2]!r}, {x0[3]!r}) rad/s")
    drive = None
    if motor is not None:
        drive = DriveLimits.from_motor(motor.with_(V_batt=margin * motor.V_batt, I_max=margin * motor.I_max),
                                       current_limit)
    if drive is None:
        options.setdefault("tau_max", setup.controller.tau_max)
    problem = SwingupProblem(plant, drive, x0[0], x0[1], **options)
    return problem, scenario


class Replay:
    """A controller that replays a trajectory's control by time: the open-loop flight of a plan."""

    def __init__(self, trajectory: Trajectory) -> None:
        self.t = np.asarray(trajectory.t)
        self.control = np.asarray(trajectory.i_a) * trajectory.torque_constant
        self.t_end = trajectory.t_end
        self.mode = 0

    def do_step(self, t: float, h: float, x) -> float:
        """τ_ref held over [t, t+h): the plan's control at t, 0 after its end. [N m]"""
        self.mode = MODE_SWING_UP_1
        if t >= self.t_end:
            return 0.0
        j = int(np.searchsorted(self.t, t + 1e-12, side="right")) - 1
        return float(self.control[j])


def resimulate(scenario: Scenario, solution: SwingupSolution, limit_model: str, closed_loop: bool,
               stop_time: float | None = None) -> np.ndarray:
    """The plan flown through the scenario's blocks by the direct simulation.

    Parameters
    ----------
    scenario : Scenario
        The scenario ``problem_for`` returned.
    solution : SwingupSolution
    limit_model : str
        The plant's limit model, ``thesis`` or ``contact``.
    closed_loop : bool
        True: strategy ``optimal_tracking`` on the plan, then the balance LQR; False: the plan's
        control replayed.
    stop_time : float, optional
        Default: the plan's duration plus 2 s.

    Returns
    -------
    ndarray
        The run's RECORD_DTYPE rows.
    """
    stop = stop_time if stop_time is not None else math.ceil(100.0 * (solution.duration + 2.0)) / 100.0
    setup = replace(scenario.to_setup(), limit_model=limit_model, stop_time=stop, disturbance=Pulse())
    blocks = build(setup)
    plan = solution.trajectory()
    if closed_loop:
        blocks.controller = Supervisor(setup.controller.with_(strategy="optimal_tracking"),
                                       setup.controller_model or setup.plant, plan)
    else:
        blocks.controller = Replay(plan)
    return run_blocks(blocks, setup.disturbance)


def deviation(rows: np.ndarray, trajectory: Trajectory, model: PlantParams, sample_period: float = 1e-3) -> dict:
    """How far a run strays from a plan, over the plan's duration.

    The plan is sampled as the tracker samples it (controller.tracking.sampled_plan: RK4 from each node
    with its control) at the run's output instants.

    Parameters
    ----------
    rows : ndarray
        A run (RECORD_DTYPE).
    trajectory : controller.tracking.Trajectory
        The plan (``SwingupSolution.trajectory``).
    model : PlantParams
        The plant the plan is sampled on.
    sample_period : float
        The instants the plan is sampled at [s]; the run's rows are matched to them.

    Returns
    -------
    dict
        max_dtheta_b_deg, max_dtheta_p_deg over the plan; end_dtheta_b_deg, end_dtheta_p_deg at its
        end; t_1deg, the first instant either angle is 1° off (NaN: never); closest_theta_b_deg, the run's
        smallest |θb| over the plan.
    """
    x_ref, _, _ = sampled_plan(trajectory, model, sample_period)
    n = len(x_ref)
    k = np.rint(rows["time"] / sample_period).astype(int)
    keep = k < n
    db = np.abs(rows["theta_b_deg"][keep] - np.degrees(x_ref[k[keep], 0]))
    dp = np.abs(rows["theta_p_deg"][keep] - np.degrees(x_ref[k[keep], 1]))
    off = np.nonzero((db > 1.0) | (dp > 1.0))[0]
    return {
        "max_dtheta_b_deg": float(db.max()),
        "max_dtheta_p_deg": float(dp.max()),
        "end_dtheta_b_deg": float(db[-1]),
        "end_dtheta_p_deg": float(dp[-1]),
        "t_1deg": float(rows["time"][keep][off[0]]) if len(off) else math.nan,
        "closest_theta_b_deg": float(np.abs(rows["theta_b_deg"][keep]).min()),
    }
