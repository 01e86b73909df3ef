"""Swing-up by a learned throw, with the plant identified in flight (docs/swingup.md).

The thesis's swing-up laws act continuously and need their gain right to four digits; at 1 kHz,
on a plant known to ±10 %, they almost never balance. This law does not rely on the model's
numbers. It throws, watches where the throw went, and learns.

1. **Prepare.** The bicycle rests on its stop, on side s = sign θb. The pendulum goes to
   θp = s·throw_start. The acceleration that lifts the frame off its stop is limited to
   ``PREP_LIFT_ACCEL``.
2. **Throw.** The pendulum moves rest to rest from p0 to 0 on the profile
   θp = p0·(1 − 20(σ⁴/4 − σ⁵/5)), σ = r·(t − t0) ∈ [0, 1]. Its velocity σ³(1 − σ) peaks late and
   its deceleration is hardest at the end, so the frame is pressed onto its stop while the pendulum
   gathers speed and is thrown off it when the pendulum brakes. The rate r (1/s) is the only
   number the throw has. The profile is tracked through the PFL torque (Eq. 4.31) with a PD on
   the error.
3. **Flight.** A stiff PD holds the pendulum at 0. The bicycle is then one rigid body whose
   upright energy is E_top = g_b + g_p. On the locked body's approach curve
   θ̇b = −s·√(2E_top(1 − cos θb)/I0) it coasts into the upright.
   - The LQR takes over when |θb| ≤ catch_theta_b and θ̇b lies within catch_band of that curve.
   - A catch that fails (the bicycle lands on a stop) switches to the estimate below and throws
     again at the same rate.
   - Otherwise the flight ends in a measurement of the energy error y, in units of E_top. A
     bicycle that turns back at θb had y = cos θb − 1 < 0, which needs no model. One that crosses
     upright at ω had y = I0·ω²/(2E_top) > 0.
4. **Learn.** y is close to linear in r². The next rate is r² − y/slope. The slope is throw_slope
   for the first correction, then the secant through the last two throws, kept within a factor 2
   of throw_slope. The bicycle lands on a stop and the next throw starts from there.

**Identification.** Whenever both links are off their stops between two samples, the two equations
of motion (Eq. 3.8, M and G of Eq. 3.9–3.11) give two rows that are linear in the constants
π = (m11_0, m12_0, m22, h, g_b, g_p). The accelerations are the rates' differences over the sample
period, and the torque is the one held over it. The estimate is the least-squares solution with
a prior: the model's π with a relative standard deviation ``id_prior``, rows weighted by
1/``ID_SIGMA``². The pendulum's row holds the torque, so it counts only with ``id_torque_equation``:
a drive that saturates applies another torque than the one commanded. The bicycle's row alone gives
π up to its scale, and the prior sets the scale. After each flight, the PFL torque, the approach curve
and the LQR gain (the sampled-loop design of ``design_lqr``, weights lqr_q and lqr_r) switch to the
estimate.

Why: on 18 % of the plants within ±10 % of Table 2.1, the LQR designed on the nominal plant does
not stabilise the upright (docs/swingup.md), so no fixed design can meet 95 %.
"""

from __future__ import annotations

import math

import numpy as np

from plant import kernels
from plant.dynamics import AcrobotConstants
from plant.kernel import kernel
from plant.linearize import linearize_constants

from .laws import state_feedback
from .lqr import design_lqr

PREPARE, THROW, FLIGHT, BALANCE = 0, 1, 2, 3
#: The pendulum's largest acceleration toward the frame's stop side while it prepares: its reaction
#: (m12·u ≤ 55 N m) stays below the frame's weight on its stop at 30° (78 N m). [rad/s²]
PREP_LIFT_ACCEL = 60.0
#: The largest acceleration away from the stop side, which presses the frame onto its stop. [rad/s²]
PREP_PRESS_ACCEL = 800.0
#: The PD that moves the pendulum to its throw start. [1/s², 1/s]
PREP_KP, PREP_KD = 400.0, 40.0
#: The PD on the throw profile's tracking error: a 50 rad/s double pole. [1/s², 1/s]
THROW_KP, THROW_KD = 2500.0, 100.0
#: The tolerance of "at its throw start": angle [rad] and rate [rad/s].
START_ANGLE_TOL, START_RATE_TOL = 0.1, 0.1
#: The frame rests on its stop: within this angle of it [rad] and slower than this [rad/s].
ON_STOP_ANGLE, ON_STOP_RATE = 1e-3, 1e-3
#: The pendulum at the catch: |θp| [rad] and |ωp| [rad/s] at most.
CATCH_THETA_P, CATCH_OMEGA_P = 0.05, 0.5
#: Identification rows count only when both links are this far from their stops. [rad]
ID_MARGIN = 0.01
#: The weight of an identification row, 1/ID_SIGMA², a torque residual of ID_SIGMA. [N m]
ID_SIGMA = 0.05
#: The smallest learned rate², so that a throw always moves. [1/s²]
MIN_RATE2 = 1.0
N_CONSTANTS = 6


def redesign(pi, q, r, period):
    """(1, K) with K the sampled-loop LQR gain (``design_lqr``, weights q and r, period [s]) on the
    upright linearisation of the constants π (``plant.linearize.linearize_constants``); (0, NaN, …) if the
    design fails or is not finite."""
    try:
        A, B = linearize_constants(AcrobotConstants(*pi))
        K = design_lqr(A, B, q, r, period)[0].ravel()
    except (ValueError, np.linalg.LinAlgError):
        return 0.0, math.nan, math.nan, math.nan, math.nan
    k0, k1, k2, k3 = (float(k) for k in K)
    ok = math.isfinite(k0 + k1 + k2 + k3)
    return (1.0 if ok else 0.0), k0, k1, k2, k3


@kernel
def regression_rows(x, accel_b, accel_p):
    """The rows φ1, φ2 with φ1·π = 0 and φ2·π = τ: the two lines of Eq. 3.8, linear in π.

    Parameters
    ----------
    x : sequence of float
        (θb, θp, θ̇b, θ̇p) [rad, rad/s].
    accel_b, accel_p : float
        The measured accelerations θ̈b, θ̈p [rad/s²].

    Returns
    -------
    tuple of list of float
        (φ1, φ2), six numbers each (tuples).
    """
    tb, tp, wb, wp = x
    c, s = math.cos(tp), math.sin(tp)
    s_bp = math.sin(tb + tp)
    row_b = (accel_b, accel_p, 0.0, 2.0 * c * accel_b + c * accel_p - s * (2.0 * wb * wp + wp * wp),
             -math.sin(tb), -s_bp)
    row_p = (0.0, accel_b, accel_p, c * accel_b + s * wb * wb, 0.0, -s_bp)
    return row_b, row_p


def physical(pi: AcrobotConstants) -> bool:
    """Positive inertias, a positive definite mass matrix and positive gravity moments."""
    m11, m12, m22 = kernels.mass_terms(pi, 0.0)
    return all(math.isfinite(v) for v in pi) and m11 > 0.0 and m22 > 0.0 and m11 * m22 > m12 * m12 \
        and pi.gb > 0.0 and pi.gp > 0.0


#: The law's memory, one float vector (``LearnedThrow.state``; the FMU state's model part): the indices of
#: its numbers. phase, side ±1 (0 until known), r² of the next throw, of the throw in flight and of the last
#: measured one [1/s²], that one's y, the throw's start time [s] and angle [rad], θ̇b at the last sample
#: [rad/s], throws so far, the model π, the gain K, Σ φφᵀ (row-major) and Σ φ2·τ, the last sample's x, t, τ.
(PHASE, SIDE, RATE2, THROWN_RATE2, LAST_RATE2, LAST_Y, T0, P0, PREV_OMEGA_B, ATTEMPTS) = range(10)
PI = 10
K_GAIN = PI + N_CONSTANTS
NORMAL = K_GAIN + 4
RHS = NORMAL + N_CONSTANTS * N_CONSTANTS
PREV_X = RHS + N_CONSTANTS
PREV_T = PREV_X + 4
PREV_TAU = PREV_T + 1
STATE_LENGTH = PREV_TAU + 1


@kernel
def prior(C):
    """The identification's prior π: the controller's model (the constants of C)."""
    return AcrobotConstants(C.m11_0, C.m12_0, C.m22, C.h, C.gb, C.gp)


@kernel
def model_of(T):
    """The model π the law uses now."""
    return AcrobotConstants(T[PI], T[PI + 1], T[PI + 2], T[PI + 3], T[PI + 4], T[PI + 5])


@kernel
def reset(C, T):
    """Forget every throw and estimate: the next stop starts with throw_rate and the prior model."""
    T[:] = 0.0
    T[PHASE] = PREPARE
    T[RATE2] = math.pow(C.throw_rate, C.two)
    T[THROWN_RATE2] = T[LAST_RATE2] = T[LAST_Y] = math.nan
    pi = prior(C)
    for i in range(N_CONSTANTS):
        T[PI + i] = pi[i]
    T[K_GAIN], T[K_GAIN + 1], T[K_GAIN + 2], T[K_GAIN + 3] = C.throw_k0, C.throw_k1, C.throw_k2, C.throw_k3
    for i in range(4):
        T[PREV_X + i] = math.nan
    T[PREV_T] = math.nan


@kernel
def identify(pi0, id_prior, q, r, period, T):
    """(1, π, K): the least-squares estimate with a Gaussian prior (π0, relative deviation ``id_prior``) from
    the rows in T, and its sampled-loop LQR gain (``redesign``); (0, …) if the estimate is not physical or
    the design fails. The batch engine calls it through numba.objmode (orchestrator.engines.jit)."""
    n = N_CONSTANTS
    p = np.array(pi0)
    weight = 1.0 / (id_prior * p) ** 2
    lhs = np.asarray(T[NORMAL:NORMAL + n * n]).reshape(n, n) / ID_SIGMA ** 2 + np.diag(weight)
    rhs = np.asarray(T[RHS:RHS + n]) / ID_SIGMA ** 2 + weight * p
    pi = AcrobotConstants(*(float(v) for v in np.linalg.solve(lhs, rhs)))
    if not physical(pi):
        return (0.0, *pi, math.nan, math.nan, math.nan, math.nan)
    ok, k0, k1, k2, k3 = redesign(pi, q, r, period)
    return (ok, *pi, k0, k1, k2, k3)


@kernel
def accumulate(C, T, t, x):
    """Add the rows of the interval since the last sample, if both links stayed free in it."""
    period = C.sample_period
    if math.isnan(T[PREV_X]) or abs(t - T[PREV_T] - period) > 1e-6 * period:
        return
    pb, pp, pwb, pwp = T[PREV_X], T[PREV_X + 1], T[PREV_X + 2], T[PREV_X + 3]
    if x[0] == pb and x[1] == pp and x[2] == pwb and x[3] == pwp:
        return
    if max(abs(x[0]), abs(pb)) >= C.theta_b_lim - ID_MARGIN or max(abs(x[1]), abs(pp)) >= C.theta_p_lim - ID_MARGIN:
        return
    mid = (0.5 * (x[0] + pb), 0.5 * (x[1] + pp), 0.5 * (x[2] + pwb), 0.5 * (x[3] + pwp))
    row_b, row_p = regression_rows(mid, (x[2] - pwb) / period, (x[3] - pwp) / period)
    if not C.id_torque_equation:
        row_p = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    n = N_CONSTANTS
    for i in range(n):
        T[RHS + i] += row_p[i] * T[PREV_TAU]
        for j in range(n):
            T[NORMAL + i * n + j] += row_b[i] * row_b[j] + row_p[i] * row_p[j]


@kernel
def switch_model(C, T):
    """Switch the PFL torque, the approach curve and K to the estimate, if it is physical and designs."""
    out = identify(prior(C), C.id_prior, C.lqr_q, C.lqr_r, C.sample_period, T)
    if out[0] == 1.0:
        for i in range(N_CONSTANTS + 4):
            T[PI + i] = out[1 + i]


@kernel
def learn(C, T, y):
    """Identify, and set the next rate from a flight that ended with energy error y."""
    switch_model(C, T)
    slope = C.throw_slope
    if math.isfinite(T[LAST_RATE2]) and abs(T[THROWN_RATE2] - T[LAST_RATE2]) > 1e-9:
        secant = (y - T[LAST_Y]) / (T[THROWN_RATE2] - T[LAST_RATE2])
        slope = min(max(secant, 0.5 * slope), 2.0 * slope)
    T[LAST_RATE2], T[LAST_Y] = T[THROWN_RATE2], y
    T[RATE2] = max(MIN_RATE2, T[THROWN_RATE2] - y / slope)


@kernel
def on_stop(C, x):
    """Whether the bicycle rests on one of its stops: |θb| within ON_STOP_ANGLE of its limit, |θ̇b| below
    ON_STOP_RATE."""
    return abs(x[0]) > C.theta_b_lim - ON_STOP_ANGLE and abs(x[2]) < ON_STOP_RATE


@kernel
def flight(C, T, x):
    """The pendulum held at 0 (the acceleration asked for [rad/s²]); the catch, or the measurement that ends
    the flight."""
    s = T[SIDE]
    tb, tp, wb, wp = x
    m11_0 = T[PI] + 2.0 * T[PI + 3]
    e_top = T[PI + 4] + T[PI + 5]
    y = math.nan
    if s * tb > 0.0 and s * wb > 0.0 and s * T[PREV_OMEGA_B] <= 0.0:
        y = math.cos(tb) - 1.0                                   # turned back
    elif s * tb <= 0.0:
        y = 0.5 * m11_0 * wb * wb / e_top                        # went over
    else:
        approach = -s * math.sqrt(max(0.0, 2.0 * e_top * (1.0 - math.cos(tb)) / m11_0))
        if abs(tb) < C.catch_theta_b and abs(wb - approach) < C.catch_band and abs(tp) < CATCH_THETA_P \
                and abs(wp) < CATCH_OMEGA_P:
            T[PHASE] = BALANCE
    T[PREV_OMEGA_B] = wb
    if not math.isnan(y):
        learn(C, T, y)
        T[PHASE] = PREPARE
        if y > 0.0:
            T[SIDE] = -s
    return -C.flight_kp * tp - C.flight_kd * wp


@kernel
def law(C, T, t, x):
    """The torque of the phase the law is in at sample time t [s], state x. [N m]"""
    tb, tp, wb, wp = x
    if T[PHASE] == BALANCE and on_stop(C, x):
        T[PHASE] = PREPARE                 # the catch failed: identify, throw again at the same rate
        switch_model(C, T)
    if T[PHASE] == PREPARE and T[ATTEMPTS] == 0.0 and abs(tb) <= C.roa_b and abs(tp) <= C.roa_p:
        T[PHASE] = BALANCE                 # starts upright (Eq. 4.18's region)
    u = 0.0
    if T[PHASE] == PREPARE:
        if on_stop(C, x) or T[SIDE] == 0.0:
            T[SIDE] = 1.0 if tb > 0.0 else -1.0
        s = T[SIDE]
        start = s * C.throw_start
        u = -PREP_KP * (tp - start) - PREP_KD * wp
        u = min(u, PREP_LIFT_ACCEL) if s > 0.0 else max(u, -PREP_LIFT_ACCEL)
        u = max(u, -PREP_PRESS_ACCEL) if s > 0.0 else min(u, PREP_PRESS_ACCEL)
        if on_stop(C, x) and abs(tp - start) < START_ANGLE_TOL and abs(wp) < START_RATE_TOL:
            T[PHASE], T[T0], T[P0] = THROW, t, tp
            T[THROWN_RATE2] = T[RATE2]
            T[ATTEMPTS] += 1.0
    if T[PHASE] == THROW:
        r = math.sqrt(T[THROWN_RATE2])
        sigma = (t - T[T0]) * r
        if sigma >= 1.0:
            T[PHASE] = FLIGHT
            T[PREV_OMEGA_B] = wb
        else:
            p0 = T[P0]
            pos = p0 * (1.0 - 20.0 * (math.pow(sigma, 4.0) / 4.0 - math.pow(sigma, 5.0) / 5.0))
            vel = -p0 * 20.0 * r * (math.pow(sigma, 3.0) - math.pow(sigma, 4.0))
            acc = -p0 * 20.0 * r * r * (3.0 * math.pow(sigma, 2.0) - 4.0 * math.pow(sigma, 3.0))
            u = acc + THROW_KP * (pos - tp) + THROW_KD * (vel - wp)
    if T[PHASE] == FLIGHT:
        u = flight(C, T, x)
    if T[PHASE] == BALANCE:
        return state_feedback((T[K_GAIN], T[K_GAIN + 1], T[K_GAIN + 2], T[K_GAIN + 3]), x)
    return kernels.pfl_torque(model_of(T), x, u)


@kernel
def sample(C, T, t, x):
    """(balancing, torque [N m]) at sample time t [s] for the state x; the memory T updated."""
    accumulate(C, T, t, x)
    tau = law(C, T, t, x)
    if C.limit_torque:
        tau = max(-C.tau_max, min(C.tau_max, tau))
    for i in range(4):
        T[PREV_X + i] = x[i]
    T[PREV_T], T[PREV_TAU] = t, tau
    return T[PHASE] == BALANCE, tau


class LearnedThrow:
    """The memory of the learned throw (``state``, the layout above), which the Supervisor's ``strategy_law``
    passes to the law (``sample``).

    Parameters
    ----------
    constants : controller.laws.ControllerConstants
        The controller's constants: its model (the prior) and throw_rate, throw_slope, throw_start,
        catch_theta_b, catch_band, flight_kp, flight_kd, id_prior, id_torque_equation, lqr_q, lqr_r,
        sample_period and the prior's gain throw_k0…3 (``redesign``).
    """

    def __init__(self, constants) -> None:
        self.constants = constants
        self.state = np.zeros(STATE_LENGTH)
        self.reset()

    def reset(self) -> None:
        """Forget every throw and estimate: the next stop starts with throw_rate and the prior model."""
        reset(self.constants, self.state)

    @property
    def phase(self) -> int:
        """PREPARE, THROW, FLIGHT or BALANCE."""
        return int(self.state[PHASE])

    @property
    def attempts(self) -> int:
        """The throws so far."""
        return int(self.state[ATTEMPTS])

    @property
    def pi(self) -> AcrobotConstants:
        """The model the law uses now (the prior until a flight identified another)."""
        return AcrobotConstants(*self.state[PI:PI + N_CONSTANTS].tolist())

    @property
    def K(self) -> tuple[float, ...]:
        """The balance gain now."""
        return tuple(self.state[K_GAIN:K_GAIN + 4].tolist())

    # ----- state -------------------------------------------------------------------------------
    def get_state(self) -> tuple[float, ...]:
        """Everything the law remembers, as floats (the FMU state's model part)."""
        return tuple(self.state.tolist())

    def set_state(self, state) -> None:
        """Restore ``get_state``'s numbers; ValueError if their count or phase is not this law's."""
        if len(state) != STATE_LENGTH:
            raise ValueError(f"a learned-throw state has {STATE_LENGTH} numbers, got {len(state)}")
        v = [float(s) for s in state]
        phase = int(v[PHASE])
        if phase not in (PREPARE, THROW, FLIGHT, BALANCE) or v[PHASE] != phase or v[SIDE] not in (-1.0, 0.0, 1.0):
            raise ValueError(f"not a learned-throw state: phase {v[PHASE]!r}, side {v[SIDE]!r}")
        self.state[:] = v
