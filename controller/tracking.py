"""Strategy ``optimal_tracking``: fly the optimal swing-up of controller.optimal_trajectory, then balance.

The trajectory (nodes, the armature current held over each interval) was found by
controller.optimal for one drive; it is shipped as a module so that the Supervisor FMU needs
no optimiser. At initialisation the tracker

1. samples the reference at the controller's instants n·T: from each node, RK4 with the
   interval's torque R·φm·i_a − c_f·ωp (c_f = k·R², the drive's speed loss, Eq. 2.17) on the
   controller's model, with the frame held on its stop during a rest phase (contact law);
2. linearises the one-sample map there (central differences of the same model, second-order
   hold: A_d = I + A·T + (A·T)²/2, B_d = (I·T + A·T²/2)·B);
3. designs the time-varying LQR backwards, P_n = Q + A_dᵀP_{n+1}(A_d − B_d·K_n),
   K_n = (r + B_dᵀP_{n+1}B_d)⁻¹B_dᵀP_{n+1}A_d, from the discrete Riccati solution of the upright
   with the same weights (scipy), as Drake's acrobot examples do.

In flight the law is τ_ref = R·φm·i_a*(n) − K_n·(x − x*(n)); on the bicycle's other stop the
whole trajectory is mirrored (x → −x, τ → −τ). At the trajectory's end the Supervisor's balance
LQR takes over.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np

from plant import Acrobot, PlantParams, linearize_upright, numerical_jacobian
from plant.kernel import kernel

from . import optimal_trajectory
from .params import ControllerParams

#: The tracker's phases: flying the plan, balancing after it.
TRACK, BALANCE = 0, 1
#: RK4 steps of the reference per controller sample.
REFERENCE_SUBSTEPS = 4
#: The numbers of ``OptimalTracking.get_state``.
STATE_LENGTH = 3


class Trajectory(NamedTuple):
    """A planned swing-up, interval by interval (hashable, so that its design is cached).

    t: each interval's start [s]; x: its start state (θb, θp, θ̇b, θ̇p) [rad, rad/s]; i_a: the armature
    current held over it [A]; rest: whether the frame rests on its stop (the contact law's rest, the one
    the tracker's reference uses); t_end: the end, upright [s];
    torque_constant: R·φm [N m/A]; friction: k·R², the drive's speed loss at the pendulum [N m s/rad].
    """

    t: tuple[float, ...]
    x: tuple[tuple[float, float, float, float], ...]
    i_a: tuple[float, ...]
    rest: tuple[bool, ...]
    t_end: float
    torque_constant: float
    friction: float


def shipped_trajectory() -> Trajectory:
    """The trajectory of controller.optimal_trajectory, the one strategy optimal_tracking flies."""
    m = optimal_trajectory
    return Trajectory(tuple(m.T), tuple(tuple(r) for r in m.X), tuple(m.U), tuple(m.REST), m.T_END,
                      m.TORQUE_CONSTANT, m.FRICTION)


def _rest_derivative(model: Acrobot, x, tau: float):
    """ẋ with the frame resting on its stop: the contact law's θ̈p = (τ − n2)/m22 (plant.limits)."""
    _, _, m22 = model.mass_terms(x[1])
    _, n2 = model.bias_forces((x[0], x[1], 0.0, x[3]))
    return 0.0, x[3], 0.0, (tau - n2) / m22


def _derivative(model: Acrobot, rest: bool, friction: float, x, tau_ref: float):
    """ẋ of the controller's model for the torque reference τ_ref, the drive's speed loss taken off."""
    tau = tau_ref - friction * x[3]
    return _rest_derivative(model, x, tau) if rest else model.derivative(x, tau)


def _rk4(f, x, h: float, n: int) -> tuple[float, ...]:
    """n RK4 steps of length h of ẋ = f(x), on tuples."""
    for _ in range(n):
        k1 = f(x)
        k2 = f(tuple(a + 0.5 * h * b for a, b in zip(x, k1, strict=True)))
        k3 = f(tuple(a + 0.5 * h * b for a, b in zip(x, k2, strict=True)))
        k4 = f(tuple(a + h * b for a, b in zip(x, k3, strict=True)))
        x = tuple(a + h / 6.0 * (b + 2.0 * c + 2.0 * d + e) for a, b, c, d, e in zip(x, k1, k2, k3, k4, strict=True))
    return x


@functools.lru_cache(maxsize=16)
def sampled_plan(trajectory: Trajectory, model_params: PlantParams,
                 sample_period: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x*, τ_ff, rest): a trajectory at the instants n·T, RK4 from each node with its control.

    Parameters
    ----------
    trajectory : Trajectory
    model_params : PlantParams
        The model it is sampled on.
    sample_period : float
        T [s].

    Returns
    -------
    x_ref : ndarray, shape (n, 4)
    tau_ff : ndarray, shape (n,)
        R·φm·i_a*, the torque reference the drive turns into i_a* [N m].
    rest : ndarray of bool, shape (n,)
        Whether the frame rests on its stop at the sample.
    """
    model = Acrobot(model_params)
    t_nodes = np.asarray(trajectory.t)
    x_nodes = np.asarray(trajectory.x)
    u_nodes = np.asarray(trajectory.i_a)
    rest_nodes = np.asarray(trajectory.rest)
    kv, friction = trajectory.torque_constant, trajectory.friction
    T = sample_period
    n = int(math.floor(trajectory.t_end / T)) + 1
    x_ref = np.zeros((n, 4))
    tau_ff = np.zeros(n)
    rest = np.zeros(n, dtype=bool)
    j_prev, x, t_x = -1, None, 0.0
    for k in range(n):
        t = k * T
        j = min(int(np.searchsorted(t_nodes, t, side="right")) - 1, len(u_nodes) - 1)
        if j != j_prev:  # a new interval: restart from its node
            j_prev, x, t_x = j, tuple(x_nodes[j]), t_nodes[j]
        tau_j = kv * u_nodes[j]
        steps = math.ceil((t - t_x) / (T / REFERENCE_SUBSTEPS) - 1e-9)
        if steps > 0:
            x = _rk4(functools.partial(_derivative, model, bool(rest_nodes[j]), friction, tau_ref=tau_j), x,
                     (t - t_x) / steps, steps)
            t_x = t
        x_ref[k] = x
        tau_ff[k] = tau_j
        rest[k] = bool(rest_nodes[j])
    return x_ref, tau_ff, rest


@functools.lru_cache(maxsize=16)
def reference(trajectory: Trajectory, model_params: PlantParams, sample_period: float, q: float, q_rate: float,
              r: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x*, τ_ff, K): a trajectory at the instants n·T (``sampled_plan``) and its time-varying LQR gains.

    Parameters
    ----------
    trajectory : Trajectory
    model_params : PlantParams
        The controller's model.
    sample_period : float
        T [s].
    q, q_rate : float
        Weights of the angles [1/rad²] and of the rates [s²/rad²] in Q.
    r : float
        Weight of the torque [1/(N m)²].

    Returns
    -------
    x_ref : ndarray, shape (n, 4)
    tau_ff : ndarray, shape (n,)
        R·φm·i_a*, the torque reference the drive turns into i_a* [N m].
    K : ndarray, shape (n, 4)
    """
    from scipy.linalg import solve_discrete_are

    model = Acrobot(model_params)
    friction, T = trajectory.friction, sample_period
    x_ref, tau_ff, rest = sampled_plan(trajectory, model_params, sample_period)
    n = len(tau_ff)
    Q = np.diag([q, q, q_rate, q_rate])
    A_up, B_up = linearize_upright(model)
    A_up = A_up.copy()
    A_up[:, 3] -= B_up[:, 0] * friction
    A_d, B_d = _discrete(A_up, B_up, T)
    P = solve_discrete_are(A_d, B_d, Q, np.array([[r]]))
    K = np.zeros((n, 4))
    for k in range(n - 1, -1, -1):
        A, B = numerical_jacobian(functools.partial(_derivative, model, bool(rest[k]), friction), x_ref[k],
                                  tau_ff[k])
        A_d, B_d = _discrete(A, B, T)
        S = r + (B_d.T @ P @ B_d)[0, 0]
        K[k] = (B_d.T @ P @ A_d)[0] / S
        P = Q + A_d.T @ P @ (A_d - B_d @ K[k:k + 1])
        P = 0.5 * (P + P.T)
    return x_ref, tau_ff, K


def _discrete(A, B, T):
    """The one-sample map of ẋ = Ax + Bu with u held, to second order in T."""
    AT = A * T
    A_d = np.eye(4) + AT + 0.5 * AT @ AT
    B_d = (np.eye(4) * T + 0.5 * A * T * T) @ B
    return A_d, B_d


#: The tracker's memory (``OptimalTracking.memory``): its phase, the side ±1 (0 until the first sample) and
#: the first sample's index (−1 until then).
PHASE, SIDE, N0 = range(STATE_LENGTH)
#: A plan's columns (``plan_table``): x*(n) (4), τ*(n), K_n (4).
X_REF, TAU_FF, GAIN = 0, 4, 5
PLAN_COLUMNS = 9


def plan_table(x_ref, tau_ff, K) -> np.ndarray:
    """The plan as the kernels read it: one row per sample, ``PLAN_COLUMNS`` wide."""
    return np.ascontiguousarray(np.column_stack([x_ref, tau_ff, K]), dtype=float)


@kernel
def reset(memory):
    """Before the first sample: tracking, the side and the start instant not yet known."""
    memory[PHASE], memory[SIDE], memory[N0] = TRACK, 0.0, -1.0


@kernel
def track(C, memory, plan, t, x):
    """(balancing, τ_ref [N m]) at sample time t [s] for the state x: τ*(n) − K_n·(x − x*(n)) on the plan,
    mirrored on the other stop; after its last row, the balance LQR −K·x (angles unwrapped)."""
    n = round(t / C.sample_period)
    if memory[N0] < 0.0:
        memory[N0] = float(n)
        memory[SIDE] = 1.0 if x[0] >= 0.0 else -1.0
    k = n - int(memory[N0])
    if memory[PHASE] == TRACK and k >= plan.shape[0]:
        memory[PHASE] = BALANCE
    if memory[PHASE] == BALANCE:
        return True, -(0.0 + C.lqr_k0 * x[0] + C.lqr_k1 * x[1] + C.lqr_k2 * x[2] + C.lqr_k3 * x[3])
    s = memory[SIDE]
    feedback = 0.0
    for j in range(4):
        feedback += plan[k, GAIN + j] * (x[j] - s * plan[k, X_REF + j])
    return False, s * plan[k, TAU_FF] - feedback


class OptimalTracking:
    """The memory of ``optimal_tracking`` and its plan, which the Supervisor's ``strategy_law`` passes to the law
    (``track``).

    Parameters
    ----------
    params : ControllerParams
        track_q, track_q_rate, track_r and sample_period are used.
    model : Acrobot
        The controller's model.
    constants : controller.laws.ControllerConstants
        The controller's constants: the balance LQR's gain, used after the trajectory's end, and the period.
    trajectory : Trajectory, optional
        The plan to fly; the shipped one (``shipped_trajectory``) by default.
    """

    def __init__(self, params: ControllerParams, model: Acrobot, constants,
                 trajectory: Trajectory | None = None) -> None:
        self.params = params
        self.constants = constants
        self.trajectory = trajectory if trajectory is not None else shipped_trajectory()
        #: the plan's rows (``plan_table``)
        self.plan = plan_table(*reference(self.trajectory, model.params, params.sample_period, params.track_q,
                                          params.track_q_rate, params.track_r))
        self.memory = np.zeros(STATE_LENGTH)
        self.reset()

    def reset(self) -> None:
        """Before the first sample: tracking, the side and the start instant not yet known."""
        reset(self.memory)

    def get_state(self) -> tuple[float, ...]:
        """Phase, side and start sample, as floats (the FMU state's model part)."""
        return tuple(self.memory.tolist())

    def set_state(self, state) -> None:
        """Restore ``get_state``'s numbers; ValueError if they are not this law's."""
        if len(state) != STATE_LENGTH:
            raise ValueError(f"an optimal-tracking state has {STATE_LENGTH} numbers, got {len(state)}")
        phase, side, n0 = (float(v) for v in state)
        if phase not in (TRACK, BALANCE) or side not in (-1.0, 0.0, 1.0):
            raise ValueError(f"not an optimal-tracking state: phase {phase!r}, side {side!r}")
        self.memory[:] = (phase, side, n0)
