"""The swing-up from the stops as a multi-phase optimal-control problem (CasADi, IPOPT).

A swing-up is a sequence of phases chosen by the caller:

``rest``
    the bicycle lies on its stop (θb = s·θb_lim, ωb = 0) and only the pendulum moves. Its
    acceleration is the limit model's: ``contact``, θ̈p = (τ − n2)/m22 with the stop's reaction
    λ = m12·θ̈p + n1 pressing the frame into the stop (s·λ ≤ 0); ``thesis``, θ̈p = (M⁻¹f)₂ with
    the frame's free acceleration pointing into the stop (s·θ̈b,free ≥ 0), plant.limits.
``flight``
    both links free, Eq. 3.10, with |θb| ≤ θb_lim and |θp| ≤ θp_lim at every node.

A flight followed by a rest ends on that rest's stop; the landing is the limit model's impact
(``contact``: the plastic impact θ̇p⁺ = θ̇p⁻ + (m12/m22)·θ̇b⁻; ``thesis``: θ̇p⁺ = θ̇p⁻). A rest
that is not the first names its side: ``rest`` is the start's, ``rest+`` and ``rest-`` are
θb = +θb_lim and −θb_lim.

The actuator is the DC motor drive as constraints on the armature current i_a, the control
(held over each interval), and not as a torque bound (Sec. 2.5):

    τ = R·(φm·i_a − k·R·ωp),  v_a = R_a·i_a + φm·R·ωp,  |i_a| ≤ I_max,  |v_a| ≤ V_batt,

v_a at both ends of every interval; the converter may brake (v_a·i_a < 0). The armature
inductance is left out: its time constant L_a/R_a is 0.9 ms against intervals of 5–20 ms.
``current_limit=False`` drops |i_a| ≤ I_max, a converter whose current only the voltage bounds:
every converter, freewheeling diodes included, lies inside it. Without a drive (``drive=None``)
the control is the torque itself, |τ| ≤ tau_max.

Goals: ``upright`` ends at θ = 0, θ̇ = 0 (objective ``time``, the total duration, or ``energy``,
the electrical energy ∫ v_a·i_a dt); ``reach`` ends the last flight as far towards upright as it
can get, s·θb minimal (s the start's side), at rest or not.

Each phase has N intervals of a free duration; the dynamics are integrated by RK4 between the
nodes (multiple shooting). The solver starts from several initial guesses and keeps the best
solution that IPOPT reports as solved.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from motor.params import MotorParams
from plant.dynamics import Acrobot
from plant.params import PlantParams

PHASES = ("rest", "rest+", "rest-", "flight")
GOALS = ("upright", "reach")
OBJECTIVES = ("time", "energy")
LIMIT_MODELS = ("contact", "thesis")
#: IPOPT's statuses that count as a solution.
SOLVED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@dataclass(frozen=True)
class DriveLimits:
    """The drive as the optimiser sees it (Sec. 2.5, Table 2.2).

    R [1] gear ratio; phi_m [V s] magnet flux (Eq. 2.13); R_a [Ohm] armature resistance (Eq. 2.13);
    k [N m s] speed-proportional loss (Eq. 2.17); V_batt [V] DC-link voltage; I_max [A] current limit;
    current_limit: False drops |i_a| ≤ I_max (the voltage alone bounds the current).
    """

    R: float
    phi_m: float
    R_a: float
    k: float
    V_batt: float
    I_max: float
    current_limit: bool = True

    @classmethod
    def from_motor(cls, motor: MotorParams, current_limit: bool = True) -> DriveLimits:
        """The limits of a drive's parameters."""
        return cls(motor.R, motor.phi_m, motor.R_a, motor.k, motor.V_batt, motor.I_max, current_limit)

    @property
    def torque_constant(self) -> float:
        """R·φm, the pendulum torque per ampere. [N m/A]"""
        return self.R * self.phi_m

    @property
    def speed_limit(self) -> float:
        """(V_batt + R_a·I_max)/(R·φm): above it the drive cannot hold |i_a| ≤ I_max even braking. [rad/s]"""
        return (self.V_batt + self.R_a * self.I_max) / self.torque_constant

    @property
    def no_load_speed(self) -> float:
        """V_batt/(R·φm): above it the drive can only brake. [rad/s]"""
        return self.V_batt / self.torque_constant

    @property
    def power(self) -> float:
        """V_batt·I_max, the converter's rating. [W]"""
        return self.V_batt * self.I_max


@dataclass(frozen=True)
class SwingupProblem:
    """One swing-up problem: plant, drive, start at rest on a stop, phases, goal and objective.

    plant: the plant (with J_rotor and gear_ratio when the rotor is reflected);
    drive: DriveLimits, or None for a torque bounded by ``tau_max`` [N m];
    theta_b0, theta_p0 [rad]: the start at rest, θb0 = ±θb_lim;
    phases: the phase sequence (``PHASES``); nodes: intervals per phase;
    goal, objective, limit_model: see the module; max_duration [s]: the longest total time;
    phase_duration: (shortest, longest) duration of one phase [s];
    substeps: RK4 steps per interval; smoothing: weight of Σ(Δi_a)² in the objective [1/A²];
    theta_p_margin [rad]: in flight the pendulum keeps this far from its stop (a plan to be tracked must
    not ride the stop).
    """

    plant: PlantParams
    drive: DriveLimits | None
    theta_b0: float
    theta_p0: float
    phases: tuple[str, ...] = ("rest", "flight")
    goal: str = "upright"
    objective: str = "time"
    limit_model: str = "contact"
    tau_max: float = 100.0
    max_duration: float = 10.0
    phase_duration: tuple[float, float] = (0.05, 4.0)
    nodes: int = 40
    substeps: int = 2
    smoothing: float = 1e-6
    theta_p_margin: float = 0.0

    def __post_init__(self) -> None:
        problems = []
        if not self.phases or self.phases[0] not in ("rest", "rest+", "rest-"):
            problems.append(f"phases must start with a rest on the stop, got {self.phases!r}")
        problems += [f"unknown phase {p!r} (expected one of {', '.join(PHASES)})" for p in self.phases
                     if p not in PHASES]
        if self.phases and self.phases[-1] != "flight":
            problems.append("the last phase must be a flight")
        for a, b in zip(self.phases, self.phases[1:], strict=False):
            if a != "flight" and b != "flight":
                problems.append(f"two rests in a row ({a}, {b})")
        if self.goal not in GOALS:
            problems.append(f"goal must be one of {', '.join(GOALS)}, got {self.goal!r}")
        if self.objective not in OBJECTIVES:
            problems.append(f"objective must be one of {', '.join(OBJECTIVES)}, got {self.objective!r}")
        if self.objective == "energy" and self.drive is None:
            problems.append("the energy objective needs a drive")
        if self.limit_model not in LIMIT_MODELS:
            problems.append(f"limit_model must be one of {', '.join(LIMIT_MODELS)}, got {self.limit_model!r}")
        if abs(abs(self.theta_b0) - self.plant.theta_b_lim) > 1e-9:
            problems.append(f"the start must rest on a stop: |theta_b0| = {abs(self.theta_b0)!r} rad, "
                            f"the stop is at {self.plant.theta_b_lim!r} rad (e.g. --set plant.theta_b0_deg=30)")
        if abs(self.theta_p0) > self.plant.theta_p_lim + 1e-12:
            problems.append(f"|theta_p0| = {abs(self.theta_p0)!r} rad is beyond the pendulum's stop")
        if not 0.0 <= self.theta_p_margin < self.plant.theta_p_lim:
            problems.append(f"theta_p_margin must lie in [0, theta_p_lim), got {self.theta_p_margin!r}")
        if self.nodes < 4 or self.substeps < 1:
            problems.append(f"nodes >= 4 and substeps >= 1, got {self.nodes!r}, {self.substeps!r}")
        if not self.max_duration > 0.0:
            problems.append(f"max_duration must be positive, got {self.max_duration!r}")
        lo, hi = self.phase_duration
        if not 0.0 < lo < hi:
            problems.append(f"phase_duration must be 0 < shortest < longest, got {self.phase_duration!r}")
        if problems:
            raise ValueError("; ".join(problems))

    @property
    def side(self) -> int:
        """The start's stop, +1 or −1."""
        return 1 if self.theta_b0 > 0.0 else -1

    def rest_sides(self) -> list[int]:
        """The stop of each phase (0 for a flight)."""
        sides = []
        for p in self.phases:
            sides.append(0 if p == "flight" else {"rest": self.side, "rest+": 1, "rest-": -1}[p])
        return sides


@dataclass
class SwingupSolution:
    """A solve's outcome: the trajectory at the nodes and what it costs.

    t [s], x (n, 4) [rad, rad/s] at the nodes; i_a [A], tau [N m], v_a [V] at the nodes (the
    interval's control held, the last repeated); phase (n,) the phase index of each node (a phase's
    last node and the next one's first share their time); phase_durations [s]; objective; solve_time
    [s], all guesses; status: IPOPT's return status of the kept guess; feasible: IPOPT solved it
    within 1e-5 of every constraint; guesses: each guess's status, objective and violation.
    """

    problem: SwingupProblem
    feasible: bool
    status: str
    t: np.ndarray
    x: np.ndarray
    i_a: np.ndarray
    tau: np.ndarray
    v_a: np.ndarray
    phase: np.ndarray
    phase_durations: list[float]
    objective: float
    solve_time: float
    guesses: list[dict] = field(default_factory=list)

    @property
    def duration(self) -> float:
        """Total time. [s]"""
        return float(self.t[-1])

    @property
    def energy(self) -> float:
        """Electrical energy ∫ v_a·i_a dt over the nodes' intervals (trapezoid in v_a). [J]"""
        if self.problem.drive is None:
            return float("nan")
        dt = np.diff(self.t)
        power0 = self.v_a[:-1] * self.i_a[:-1]
        v_end = self.problem.drive.R_a * self.i_a[:-1] + self.problem.drive.torque_constant * self.x[1:, 3]
        return float(np.sum(0.5 * (power0 + v_end * self.i_a[:-1]) * dt))

    def trajectory(self):
        """The plan as controller.tracking's ``Trajectory``: interval starts, the control held, rest flags.

        With a drive the control is the armature current; without, the torque (torque constant 1, no loss).
        """
        from .tracking import Trajectory

        d = self.problem.drive
        starts = [k for k in range(len(self.t) - 1) if self.phase[k] == self.phase[k + 1]]
        rest = tuple(self.problem.phases[self.phase[k]] != "flight" for k in starts)
        x = tuple(tuple(float(v) for v in r) for r in self.x[starts])
        control = self.i_a if d is not None else self.tau
        return Trajectory(tuple(float(v) for v in self.t[starts]), x, tuple(float(v) for v in control[starts]), rest,
                          self.duration, d.torque_constant if d is not None else 1.0,
                          d.k * d.R**2 if d is not None else 0.0)

    def summary(self) -> dict:
        """The numbers ``acrobike optimize`` writes to optimize.json."""
        p = self.problem
        d = p.drive
        out = {
            "feasible": self.feasible,
            "solver_status": self.status,
            "goal": p.goal,
            "objective": p.objective,
            "limit_model": p.limit_model,
            "phases": list(p.phases),
            "phase_durations": [round(v, 6) for v in self.phase_durations],
            "duration": self.duration,
            "theta_b0_deg": math.degrees(p.theta_b0),
            "theta_p0_deg": math.degrees(p.theta_p0),
            "final_theta_b_deg": math.degrees(self.x[-1, 0]),
            "final_theta_p_deg": math.degrees(self.x[-1, 1]),
            "closest_theta_b_deg": float(np.min(np.abs(np.degrees(self.x[:, 0])))),
            "peak_tau": float(np.max(np.abs(self.tau))),
            "peak_i_a": float(np.max(np.abs(self.i_a))),
            "peak_v_a": float(np.max(np.abs(self.v_a))),
            "peak_omega_p": float(np.max(np.abs(self.x[:, 3]))),
            "energy": self.energy,
            "solve_time": self.solve_time,
            "guesses": self.guesses,
        }
        if d is not None:
            out.update(V_batt=d.V_batt, I_max=d.I_max, R=d.R, current_limit=d.current_limit, power=d.power)
        else:
            out.update(tau_max=p.tau_max)
        return out


# ----- the model in CasADi's symbols ---------------------------------------------------------
def _symbolic_model(model: Acrobot):
    """CasADi forms of Eq. 3.9-3.11 on the model's constants (plant.dynamics.Acrobot.constants)."""
    import casadi as ca

    c = model.constants

    def mass_terms(theta_p):
        cp = ca.cos(theta_p)
        return c.m11_0 + 2.0 * c.h * cp, c.m12_0 + c.h * cp, c.m22

    def bias_forces(x):
        hs = c.h * ca.sin(x[1])
        s_bp = ca.sin(x[0] + x[1])
        n1 = -hs * (2.0 * x[2] * x[3] + x[3] * x[3]) - c.gb * ca.sin(x[0]) - c.gp * s_bp
        n2 = hs * x[2] * x[2] - c.gp * s_bp
        return n1, n2

    return mass_terms, bias_forces


def _phase_functions(problem: SwingupProblem, model: Acrobot):
    """(derivative, stop reaction or free acceleration) functions of the flight and the rest phases."""
    import casadi as ca

    mass_terms, bias_forces = _symbolic_model(model)
    drive = problem.drive
    x = ca.SX.sym("x", 4)
    u = ca.SX.sym("u")
    if drive is None:
        tau = u
    else:
        tau = drive.R * (drive.phi_m * u - drive.k * drive.R * x[3])
    m11, m12, m22 = mass_terms(x[1])
    n1, n2 = bias_forces(x)
    f1, f2 = -n1, tau - n2
    det = m11 * m22 - m12 * m12
    ab_free, ap_free = (m22 * f1 - m12 * f2) / det, (m11 * f2 - m12 * f1) / det
    flight = ca.Function("flight", [x, u], [ca.vertcat(x[2], x[3], ab_free, ap_free)])
    if problem.limit_model == "contact":
        ap_rest = f2 / m22
        press = m12 * ap_rest + n1  # the stop's reaction λ: s·λ ≤ 0 presses the frame into it
    else:
        ap_rest = ap_free
        press = -ab_free  # the free acceleration points into the stop: s·(−θ̈b) ≤ 0
    rest = ca.Function("rest", [x, u], [ca.vertcat(0.0, x[3], 0.0, ap_rest)])
    pressing = ca.Function("press", [x, u], [press])
    torque = ca.Function("tau", [x, u], [tau])
    landing_gain = ca.Function("landing", [x], [m12 / m22 if problem.limit_model == "contact" else 0.0 * m12])
    return flight, rest, pressing, torque, landing_gain


def _rk4(f, x, u, h, n):
    for _ in range(n):
        k1 = f(x, u)
        k2 = f(x + 0.5 * h * k1, u)
        k3 = f(x + 0.5 * h * k2, u)
        k4 = f(x + h * k3, u)
        x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def initial_guesses(problem: SwingupProblem, count: int, seed: int = 0) -> list[dict]:
    """Initial guesses: phase durations and node states that interpolate a throw.

    A rest moves the pendulum from where it is to the other side of upright; a flight that
    lands brings the bicycle back to its stop, the last one goes to upright. The first guess
    is deterministic, the rest drawn with the seed.
    """
    rng = np.random.default_rng(seed)
    lim_b, lim_p = problem.plant.theta_b_lim, problem.plant.theta_p_lim
    sides = problem.rest_sides()
    guesses = []
    for g in range(count):
        scale = 1.0 if g == 0 else rng.uniform(0.5, 1.6)
        phases = []
        theta_b, theta_p = problem.theta_b0, problem.theta_p0
        for k, p in enumerate(problem.phases):
            n = problem.nodes
            s = np.linspace(0.0, 1.0, n + 1)
            last = k == len(problem.phases) - 1
            if p != "flight":
                side = sides[k]
                target = -side * lim_p * (0.6 if g == 0 else rng.uniform(0.2, 0.9))
                tb = np.full(n + 1, side * lim_b)
                tp = theta_p + (target - theta_p) * s
                duration = 0.6 * scale
            else:
                end_b = 0.0 if last else sides[k + 1] * lim_b
                tb = theta_b + (end_b - theta_b) * (3 * s**2 - 2 * s**3)
                end_p = 0.0 if last else theta_p * 0.3
                tp = theta_p + (end_p - theta_p) * s
                duration = (1.0 if last else 0.6) * scale
            duration = float(np.clip(duration, *problem.phase_duration))
            wb = np.gradient(tb, s) / duration
            wp = np.gradient(tp, s) / duration
            if p != "flight":
                wb[:] = 0.0
            x = np.column_stack([tb, tp, wb, wp])
            u = rng.normal(0.0, 1.0, n) if g else np.zeros(n)
            phases.append({"duration": duration, "x": x, "u": u})
            theta_b, theta_p = tb[-1], tp[-1]
        guesses.append({"phases": phases})
    return guesses


def solve(problem: SwingupProblem, guesses: int = 3, seed: int = 0, max_iter: int = 3000,
          verbose: bool = False) -> SwingupSolution:
    """Solve the problem from ``guesses`` initial guesses and return the best.

    Parameters
    ----------
    problem : SwingupProblem
    guesses : int
        How many initial guesses (``initial_guesses``) to try.
    seed : int
        Seed of the drawn guesses.
    max_iter : int
        IPOPT's iteration limit per guess.
    verbose : bool
        Print IPOPT's iterations.

    Returns
    -------
    SwingupSolution
        The solved guess with the best objective; if none solved, the one with the smallest
        constraint violation, ``feasible`` False.
    """
    model = Acrobot(problem.plant)
    flight, rest, pressing, torque, landing_gain = _phase_functions(problem, model)
    opti, X, U, T, objective = _transcribe(problem, flight, rest, pressing, landing_gain)
    opts = {"expand": True, "print_time": False,
            "ipopt": {"max_iter": max_iter, "print_level": 5 if verbose else 0, "sb": "yes", "tol": 1e-8,
                      "constr_viol_tol": 1e-6, "acceptable_tol": 1e-6}}
    opti.solver("ipopt", opts)

    best, best_key = None, None
    records = []
    start = time.perf_counter()
    for g, guess in enumerate(initial_guesses(problem, guesses, seed)):
        for k, ph in enumerate(guess["phases"]):
            opti.set_initial(X[k], ph["x"].T)
            opti.set_initial(U[k], ph["u"][None, :])
            opti.set_initial(T[k], ph["duration"])
        t0 = time.perf_counter()
        try:
            sol = opti.solve()
            debug = sol
        except RuntimeError:
            debug = opti.debug
        stats = opti.stats()
        status = stats.get("return_status", "unknown")
        value = debug.value
        xs = [np.atleast_2d(value(Xk)) for Xk in X]
        us = [np.atleast_1d(value(Uk)).ravel() for Uk in U]
        ts = [float(value(Tk)) for Tk in T]
        violation = _violation(opti, debug)
        obj = float(value(objective))
        solved = status in SOLVED and violation <= 1e-5
        records.append({"guess": g, "status": status, "objective": obj, "violation": violation,
                        "iterations": int(stats.get("iter_count", -1)), "time": time.perf_counter() - t0})
        key = (0, obj) if solved else (1, violation)
        if best_key is None or key < best_key:
            best_key, best = key, (status, solved, xs, us, ts, obj)
    status, solved, xs, us, ts, obj = best
    return _assemble(problem, model, torque, status, solved, xs, us, ts, obj, time.perf_counter() - start, records)


def _transcribe(problem: SwingupProblem, flight, rest, pressing, landing_gain):
    """The multiple-shooting NLP: per phase the states X (4 × nodes+1), the currents or torques U (1 × nodes)
    and the duration T, their dynamics, bounds and drive limits, the links between the phases and the goal.

    Returns
    -------
    tuple
        (opti, X, U, T, objective): the ``casadi.Opti`` problem, the per-phase variables and the objective.
    """
    import casadi as ca

    n = problem.nodes
    opti = ca.Opti()
    X, U, T = [], [], []
    objective = 0.0
    energy = 0.0
    sides = problem.rest_sides()
    for k, phase in enumerate(problem.phases):
        Xk, Uk, Tk = opti.variable(4, n + 1), opti.variable(1, n), opti.variable()
        X.append(Xk)
        U.append(Uk)
        T.append(Tk)
        opti.subject_to(opti.bounded(problem.phase_duration[0], Tk, problem.phase_duration[1]))
        h = Tk / n
        f = flight if phase == "flight" else rest
        for j in range(n):
            x_next = _rk4(f, Xk[:, j], Uk[j], h / problem.substeps, problem.substeps)
            opti.subject_to(Xk[:, j + 1] == x_next)
        _phase_bounds(opti, problem, phase, sides[k], Xk, Uk, pressing)
        energy = energy + _drive_limits(opti, problem, Xk, Uk, h)
        if problem.smoothing > 0.0 and n > 1:
            objective = objective + problem.smoothing * ca.sumsqr(Uk[1:] - Uk[:-1])
    _link_phases(opti, problem, X, landing_gain)
    total = sum(T)
    opti.subject_to(total <= problem.max_duration)
    end = X[-1][:, -1]
    if problem.goal == "upright":
        opti.subject_to(end == 0.0)
        objective = objective + (total if problem.objective == "time" else energy)
    else:
        objective = objective + problem.side * end[0]
    opti.minimize(objective)
    return opti, X, U, T, objective


def _phase_bounds(opti, problem: SwingupProblem, phase: str, side: int, Xk, Uk, pressing) -> None:
    """The angle limits of one phase: a flight stays within both links' limits (the pendulum's less its
    margin); a rest starts at rest on its stop (``side`` ±1) and keeps pressing on it."""
    p = problem.plant
    bound_p = p.theta_p_lim - (problem.theta_p_margin if phase == "flight" else 0.0)
    opti.subject_to(opti.bounded(-bound_p, Xk[1, :], bound_p))
    if phase == "flight":
        opti.subject_to(opti.bounded(-p.theta_b_lim, Xk[0, :], p.theta_b_lim))
        return
    opti.subject_to(Xk[0, 0] == side * p.theta_b_lim)
    opti.subject_to(Xk[2, 0] == 0.0)
    n = problem.nodes
    for j in range(n + 1):
        opti.subject_to(side * pressing(Xk[:, j], Uk[min(j, n - 1)]) <= 0.0)


def _drive_limits(opti, problem: SwingupProblem, Xk, Uk, h):
    """The actuator's limits on one phase: |τ| ≤ tau_max without a drive; with one, |i_a| ≤ I_max (when
    current-limited) and the armature voltage R_a i_a + k ω_p within ±V_batt at both ends of each interval.
    Returns the phase's electrical energy ∫ v i dt (midpoint rule) [J], 0 without a drive."""
    import casadi as ca

    d = problem.drive
    if d is None:
        opti.subject_to(opti.bounded(-problem.tau_max, Uk, problem.tau_max))
        return 0.0
    if d.current_limit:
        opti.subject_to(opti.bounded(-d.I_max, Uk, d.I_max))
    kv = d.torque_constant
    opti.subject_to(opti.bounded(-d.V_batt, d.R_a * Uk + kv * Xk[3, :-1], d.V_batt))
    opti.subject_to(opti.bounded(-d.V_batt, d.R_a * Uk + kv * Xk[3, 1:], d.V_batt))
    v_mid = d.R_a * Uk + kv * 0.5 * (Xk[3, :-1] + Xk[3, 1:])
    return h * ca.sum2(v_mid * Uk)


def _link_phases(opti, problem: SwingupProblem, X, landing_gain) -> None:
    """The start at rest, and the links between phases: a flight continues the state; a landing on the stop
    of the next rest arrives moving into it and keeps the pendulum's angle, its rate changed by the impact."""
    import casadi as ca

    opti.subject_to(X[0][:, 0] == ca.DM([problem.theta_b0, problem.theta_p0, 0.0, 0.0]))
    sides = problem.rest_sides()
    lim_b = problem.plant.theta_b_lim
    for k in range(1, len(problem.phases)):
        prev, cur = X[k - 1][:, -1], X[k][:, 0]
        if problem.phases[k] == "flight":
            opti.subject_to(cur == prev)
        else:
            side = sides[k]
            opti.subject_to(prev[0] == side * lim_b)
            opti.subject_to(side * prev[2] >= 0.0)
            opti.subject_to(cur[1] == prev[1])
            opti.subject_to(cur[3] == prev[3] + landing_gain(prev) * prev[2])


def _violation(opti, debug) -> float:
    """The largest constraint violation of the iterate."""
    g = np.asarray(debug.value(opti.g)).ravel()
    lbg = np.asarray(debug.value(opti.lbg)).ravel()
    ubg = np.asarray(debug.value(opti.ubg)).ravel()
    with np.errstate(invalid="ignore"):
        over = np.maximum(np.nan_to_num(lbg - g, nan=0.0, neginf=0.0), np.nan_to_num(g - ubg, nan=0.0, neginf=0.0))
    return float(np.max(over, initial=0.0))


def _assemble(problem, model, torque, status, solved, xs, us, ts, obj, solve_time, records) -> SwingupSolution:
    t_all, x_all, u_all, phase_all = [], [], [], []
    t0 = 0.0
    for k, (x, u, T) in enumerate(zip(xs, us, ts, strict=True)):
        x = x.T if x.shape[0] == 4 else x
        n = len(u)
        t = t0 + np.linspace(0.0, T, n + 1)
        t_all.append(t)
        x_all.append(x)
        u_all.append(np.append(u, u[-1]))
        phase_all.append(np.full(n + 1, k))
        t0 += T
    t = np.concatenate(t_all)
    x = np.vstack(x_all)
    u = np.concatenate(u_all)
    tau = np.array([float(torque(xi, ui)) for xi, ui in zip(x, u, strict=True)])
    d = problem.drive
    if d is None:
        i_a = np.full_like(u, np.nan)
        v_a = np.full_like(u, np.nan)
        tau = u.copy()
    else:
        i_a = u
        v_a = d.R_a * u + d.torque_constant * x[:, 3]
    return SwingupSolution(problem, solved, status, t, x, i_a, tau, v_a, np.concatenate(phase_all), list(ts), obj,
                           solve_time, records)


def rocking_phases(cycles: int) -> tuple[str, ...]:
    """``cycles`` rest–flight pairs on the start's stop: 1 is a single throw."""
    if cycles < 1:
        raise ValueError(f"cycles must be >= 1, got {cycles!r}")
    return ("rest", "flight") * cycles


# ----- what no controller can beat: the momentum bound ----------------------------------------
@dataclass(frozen=True)
class MomentumBound:
    """The momentum bound of docs/optimal_swingup.md for one plant and drive.

    L = m11·ωb + m12·ωp is the momentum conjugate to θb. In flight L̇ = gb·sinθb + gp·sin(θb+θp)
    (Eq. 3.8: T does not depend on θb, the drive's torque is internal), a pendulum-stop impact
    keeps L (contact law) and a landing on the frame's stop ends the flight. A flight therefore
    starts at rest on a stop with L0 = m12(θp)·ωp, and while θb stays beyond θ* = asin(gp/gb)
    gravity only ever pushes L away from upright. With φ = θb + F(θp), F' = m12/m11, φ̇ = L/m11,
    so L² must pay 2·m11_min·∫ k(φ) dφ on the way down, k(φ) = gb·sin(φ − F_max) − gp.

    Fields: F_max [rad], m11_min, m12_max [kg m²]; speed_limit [rad/s], the largest |ωp| the
    drive's limits allow (``DriveLimits.speed_limit``); rest_speed_limit [rad/s], the largest
    |ωp| a pendulum driven from rest reaches on a resting frame with only the voltage bounding the
    current (any converter, freewheeling diodes included); L_available [N m s],
    m12_max·speed_limit; L_needed [N m s], the least |L0| that reaches θ*; theta_b_min [rad],
    the smallest |θb| any flight from the stop can reach with L_available; theta_star [rad].
    """

    F_max: float
    m11_min: float
    m12_max: float
    speed_limit: float
    rest_speed_limit: float
    L_available: float
    L_needed: float
    theta_b_min: float
    theta_star: float

    @property
    def possible(self) -> bool:
        """The bound does not exclude a swing-up (necessary, not sufficient)."""
        return self.L_available >= self.L_needed


def momentum_bound(plant: PlantParams, drive: DriveLimits) -> MomentumBound:
    """The momentum bound (``MomentumBound``) of a plant and its drive.

    Parameters
    ----------
    plant : PlantParams
        The plant, with the rotor in J_rotor and gear_ratio when it is reflected.
    drive : DriveLimits

    Returns
    -------
    MomentumBound
    """
    from scipy.integrate import quad
    from scipy.optimize import brentq

    c = Acrobot(plant).constants
    lim_b, lim_p = plant.theta_b_lim, plant.theta_p_lim

    def m11(theta_p):
        return c.m11_0 + 2.0 * c.h * math.cos(theta_p)

    def m12(theta_p):
        return c.m12_0 + c.h * math.cos(theta_p)

    grid = np.linspace(0.0, lim_p, 401)
    ratio = np.array([m12(a) / m11(a) for a in grid])
    F = np.concatenate([[0.0], np.cumsum(0.5 * (ratio[1:] + ratio[:-1]) * np.diff(grid))])
    F_max = float(np.max(np.abs(F)))  # F is odd: F(θp) ∈ [−F_max, F_max]
    m11_min = min(m11(a) for a in grid)
    m12_max = max(abs(m12(a)) for a in grid)
    kv = drive.torque_constant
    # on a resting frame the drive accelerates the pendulum up to V_batt/(R·φm); beyond, it must
    # brake with at least kv·(kv·ωp − V_batt)/R_a, and gravity pushes it with at most gp
    rest_speed = (drive.V_batt / kv + c.gp * drive.R_a / kv**2) / (1.0 + drive.k * drive.R**2 * drive.R_a / kv**2)
    theta_star = math.asin(min(1.0, c.gp / c.gb))
    phi0 = lim_b - F_max

    def push(phi):
        return max(0.0, c.gb * math.sin(phi - F_max) - c.gp)

    def cost(phi_low):
        return 2.0 * m11_min * quad(push, phi_low, phi0, limit=200)[0]

    L_available = m12_max * drive.speed_limit
    L_needed = math.sqrt(cost(theta_star + F_max))
    if cost(-lim_b) <= L_available**2:
        theta_b_min = -lim_b
    else:
        theta_b_min = brentq(lambda ph: cost(ph) - L_available**2, -lim_b, phi0) - F_max
    return MomentumBound(F_max, m11_min, m12_max, drive.speed_limit, rest_speed, L_available, L_needed,
                         max(theta_b_min, 0.0), theta_star)
