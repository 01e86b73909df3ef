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

from plant import Acrobot

from .laws import state_feedback
from .lqr import design_lqr
from .params import ControllerParams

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


def constants(model: Acrobot) -> tuple[float, ...]:
    """π = (m11_0, m12_0, m22, h, g_b, g_p) of Eq. 3.9c and 3.11, as ``Acrobot`` computes them. [kg m², N m]"""
    return tuple(model.constants)


def mass_terms(pi, theta_p: float) -> tuple[float, float, float]:
    """m11, m12, m22 of Eq. 3.11 for the constants π. [kg m²]

    Parameters
    ----------
    pi : sequence of float
        The constants (m11_0, m12_0, m22, h, g_b, g_p) [kg m², kg m², kg m², kg m², N m, N m].
    theta_p : float
        Pendulum angle [rad].

    Returns
    -------
    tuple of float
    """
    c = math.cos(theta_p)
    return pi[0] + 2.0 * pi[3] * c, pi[1] + pi[3] * c, pi[2]


def bias_forces(pi, x) -> tuple[float, float]:
    """n1, n2 = C(θ, θ̇)θ̇ + G(θ), Eq. 3.9b-c, for the constants π (as ``Acrobot.bias_forces``). [N m]

    Parameters
    ----------
    pi : sequence of float
        The constants (m11_0, m12_0, m22, h, g_b, g_p) [kg m², kg m², kg m², kg m², N m, N m].
    x : sequence of float
        (θb, θp, θ̇b, θ̇p) [rad, rad/s].

    Returns
    -------
    tuple of float
    """
    hs = pi[3] * math.sin(x[1])
    s_bp = math.sin(x[0] + x[1])
    n1 = -hs * (2.0 * x[2] * x[3] + x[3] * x[3]) - pi[4] * math.sin(x[0]) - pi[5] * s_bp
    n2 = hs * x[2] * x[2] - pi[5] * s_bp
    return n1, n2


def pfl_torque(pi, x, u: float) -> float:
    """The torque that gives θ̈p = u with the bicycle free, Eq. 4.31, for the constants π. [N m]

    Parameters
    ----------
    pi : sequence of float
        The constants (m11_0, m12_0, m22, h, g_b, g_p) [kg m², kg m², kg m², kg m², N m, N m].
    x : sequence of float
        (θb, θp, θ̇b, θ̇p) [rad, rad/s].
    u : float
        The pendulum acceleration wanted [rad/s²].

    Returns
    -------
    float
    """
    m11, m12, m22 = mass_terms(pi, x[1])
    n1, n2 = bias_forces(pi, x)
    ratio = m12 / m11
    return (m22 - m12 * ratio) * u + n2 - ratio * n1


def linearize(pi) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of Eq. 3.26-3.27 at the upright for the constants π (``plant.linearize_upright``)."""
    m11, m12, m22 = mass_terms(pi, 0.0)
    M_inv = np.linalg.inv(np.array([[m11, m12], [m12, m22]]))
    stiffness = np.array([[pi[4] + pi[5], pi[5]], [pi[5], pi[5]]])
    A = np.zeros((4, 4))
    A[0:2, 2:4] = np.eye(2)
    A[2:4, 0:2] = M_inv @ stiffness
    B = np.zeros((4, 1))
    B[2:4, 0] = M_inv @ np.array([0.0, 1.0])
    return A, B


def regression_rows(x, accel_b: float, accel_p: float) -> tuple[list[float], list[float]]:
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
        (φ1, φ2), six numbers each.
    """
    tb, tp, wb, wp = x
    c, s = math.cos(tp), math.sin(tp)
    s_bp = math.sin(tb + tp)
    row_b = [accel_b, accel_p, 0.0, 2.0 * c * accel_b + c * accel_p - s * (2.0 * wb * wp + wp * wp),
             -math.sin(tb), -s_bp]
    row_p = [0.0, accel_b, accel_p, c * accel_b + s * wb * wb, 0.0, -s_bp]
    return row_b, row_p


def physical(pi) -> bool:
    """Positive inertias, a positive definite mass matrix and positive gravity moments."""
    m11, m12, m22 = mass_terms(pi, 0.0)
    return all(math.isfinite(v) for v in pi) and m11 > 0.0 and m22 > 0.0 and m11 * m22 > m12 * m12 \
        and pi[4] > 0.0 and pi[5] > 0.0


class LearnedThrow:
    """The state and the law of the learned throw; ``sample`` gives the torque at each sample.

    Parameters
    ----------
    params : ControllerParams
        throw_rate, throw_slope, throw_start, catch_theta_b, catch_band, flight_kp, flight_kd, id_prior,
        lqr_q, lqr_r and sample_period are used.
    model : Acrobot
        The controller's model: the prior of the identification and the first design.
    """

    def __init__(self, params: ControllerParams, model: Acrobot) -> None:
        self.params = params
        self.prior = constants(model)
        self.lim_b = model.params.theta_b_lim
        self.lim_p = model.params.theta_p_lim
        self.prior_K = self._design(self.prior)
        self.reset()

    def reset(self) -> None:
        """Forget every throw and estimate: the next stop starts with throw_rate and the prior model."""
        c = self.params
        self.phase = PREPARE
        self.side = 0.0                      # the stop the throw starts from, ±1; 0 until known
        self.rate2 = c.throw_rate ** 2       # r² of the next throw [1/s²]
        self.thrown_rate2 = math.nan         # r² of the throw in flight
        self.last_rate2 = math.nan           # r² and y of the last measured throw
        self.last_y = math.nan
        self.t0 = 0.0                        # the throw's start time [s] and angle [rad]
        self.p0 = 0.0
        self.prev_omega_b = 0.0
        self.attempts = 0
        self.pi, self.K = self.prior, self.prior_K
        self.normal = [0.0] * (N_CONSTANTS * N_CONSTANTS)   # Σ φφᵀ, row-major
        self.rhs = [0.0] * N_CONSTANTS                      # Σ φ2·τ
        self.prev_x = None
        self.prev_t = math.nan
        self.prev_tau = 0.0

    def _design(self, pi) -> tuple[float, ...]:
        A, B = linearize(pi)
        K = design_lqr(A, B, self.params.lqr_q, self.params.lqr_r, self.params.sample_period)[0]
        return tuple(float(k) for k in K.ravel())

    # ----- identification ----------------------------------------------------------------
    def _accumulate(self, t: float, x) -> None:
        """Add the rows of the interval since the last sample, if both links stayed free in it."""
        prev, T = self.prev_x, self.params.sample_period
        if prev is None or abs(t - self.prev_t - T) > 1e-6 * T or tuple(x) == tuple(prev):
            return
        if max(abs(x[0]), abs(prev[0])) >= self.lim_b - ID_MARGIN or \
                max(abs(x[1]), abs(prev[1])) >= self.lim_p - ID_MARGIN:
            return
        mid = [0.5 * (a + b) for a, b in zip(x, prev, strict=True)]
        row_b, row_p = regression_rows(mid, (x[2] - prev[2]) / T, (x[3] - prev[3]) / T)
        if not self.params.id_torque_equation:
            row_p = [0.0] * N_CONSTANTS
        n = N_CONSTANTS
        for i in range(n):
            self.rhs[i] += row_p[i] * self.prev_tau
            for j in range(n):
                self.normal[i * n + j] += row_b[i] * row_b[j] + row_p[i] * row_p[j]

    def estimate(self) -> tuple[float, ...]:
        """π from the rows so far and the prior (least squares with a Gaussian prior)."""
        n = N_CONSTANTS
        prior = np.array(self.prior)
        weight = 1.0 / (self.params.id_prior * prior) ** 2
        lhs = np.array(self.normal).reshape(n, n) / ID_SIGMA ** 2 + np.diag(weight)
        rhs = np.array(self.rhs) / ID_SIGMA ** 2 + weight * prior
        return tuple(float(v) for v in np.linalg.solve(lhs, rhs))

    def _identify(self) -> None:
        """Switch the PFL torque, the approach curve and K to the estimate, if it is physical."""
        pi = self.estimate()
        if not physical(pi):
            return
        try:
            K = self._design(pi)
        except (ValueError, np.linalg.LinAlgError):
            return
        if all(math.isfinite(k) for k in K):
            self.pi, self.K = pi, K

    def _learn(self, y: float) -> None:
        """Identify, and set the next rate from a flight that ended with energy error y."""
        self._identify()
        slope = self.params.throw_slope
        if math.isfinite(self.last_rate2) and abs(self.thrown_rate2 - self.last_rate2) > 1e-9:
            secant = (y - self.last_y) / (self.thrown_rate2 - self.last_rate2)
            slope = min(max(secant, 0.5 * slope), 2.0 * slope)
        self.last_rate2, self.last_y = self.thrown_rate2, y
        self.rate2 = max(MIN_RATE2, self.thrown_rate2 - y / slope)

    # ----- the law -------------------------------------------------------------------------
    def on_stop(self, x) -> bool:
        """Whether the bicycle rests on one of its stops: |θb| within ON_STOP_ANGLE of its limit, |θ̇b| below
        ON_STOP_RATE."""
        return abs(x[0]) > self.lim_b - ON_STOP_ANGLE and abs(x[2]) < ON_STOP_RATE

    def sample(self, t: float, x) -> tuple[bool, float]:
        """(balancing, torque [N m]) at sample time t [s] for the state x.

        Parameters
        ----------
        t : float
            The sample instant [s].
        x : sequence of float
            (θb, θp, θ̇b, θ̇p) [rad, rad/s].

        Returns
        -------
        tuple
            (whether the LQR balances now, the torque [N m]).
        """
        self._accumulate(t, x)
        tau = self._law(t, x)
        if self.params.limit_torque:
            tau = max(-self.params.tau_max, min(self.params.tau_max, tau))
        self.prev_x, self.prev_t, self.prev_tau = tuple(x), t, tau
        return self.phase == BALANCE, tau

    def _law(self, t: float, x) -> float:
        c = self.params
        tb, tp, wb, wp = x
        if self.phase == BALANCE and self.on_stop(x):
            self.phase = PREPARE                 # the catch failed: identify, throw again at the same rate
            self._identify()
        if self.phase == PREPARE and self.attempts == 0 and abs(tb) <= c.roa_b and abs(tp) <= c.roa_p:
            self.phase = BALANCE                 # starts upright (Eq. 4.18's region)
        u = 0.0
        if self.phase == PREPARE:
            if self.on_stop(x) or self.side == 0.0:
                self.side = 1.0 if tb > 0.0 else -1.0
            s = self.side
            start = s * c.throw_start
            u = -PREP_KP * (tp - start) - PREP_KD * wp
            u = min(u, PREP_LIFT_ACCEL) if s > 0.0 else max(u, -PREP_LIFT_ACCEL)
            u = max(u, -PREP_PRESS_ACCEL) if s > 0.0 else min(u, PREP_PRESS_ACCEL)
            if self.on_stop(x) and abs(tp - start) < START_ANGLE_TOL and abs(wp) < START_RATE_TOL:
                self.phase, self.t0, self.p0 = THROW, t, tp
                self.thrown_rate2 = self.rate2
                self.attempts += 1
        if self.phase == THROW:
            r = math.sqrt(self.thrown_rate2)
            sigma = (t - self.t0) * r
            if sigma >= 1.0:
                self.phase = FLIGHT
                self.prev_omega_b = wb
            else:
                pos = self.p0 * (1.0 - 20.0 * (sigma ** 4 / 4.0 - sigma ** 5 / 5.0))
                vel = -self.p0 * 20.0 * r * (sigma ** 3 - sigma ** 4)
                acc = -self.p0 * 20.0 * r * r * (3.0 * sigma ** 2 - 4.0 * sigma ** 3)
                u = acc + THROW_KP * (pos - tp) + THROW_KD * (vel - wp)
        if self.phase == FLIGHT:
            u = self._flight(x)
        if self.phase == BALANCE:
            return state_feedback(self.K, x)
        return pfl_torque(self.pi, x, u)

    def _flight(self, x) -> float:
        """The pendulum held at 0; the catch, or the measurement that ends the flight."""
        c, s = self.params, self.side
        tb, tp, wb, wp = x
        m11_0 = self.pi[0] + 2.0 * self.pi[3]
        e_top = self.pi[4] + self.pi[5]
        y = math.nan
        if s * tb > 0.0 and s * wb > 0.0 and s * self.prev_omega_b <= 0.0:
            y = math.cos(tb) - 1.0                                   # turned back
        elif s * tb <= 0.0:
            y = 0.5 * m11_0 * wb * wb / e_top                        # went over
        else:
            approach = -s * math.sqrt(max(0.0, 2.0 * e_top * (1.0 - math.cos(tb)) / m11_0))
            if abs(tb) < c.catch_theta_b and abs(wb - approach) < c.catch_band and abs(tp) < CATCH_THETA_P \
                    and abs(wp) < CATCH_OMEGA_P:
                self.phase = BALANCE
        self.prev_omega_b = wb
        if not math.isnan(y):
            self._learn(y)
            self.phase = PREPARE
            if y > 0.0:
                self.side = -s
        return -c.flight_kp * tp - c.flight_kd * wp

    # ----- state -------------------------------------------------------------------------------
    def get_state(self) -> tuple[float, ...]:
        """Everything the law remembers, as floats (the FMU state's model part)."""
        prev = self.prev_x if self.prev_x is not None else (math.nan,) * 4
        return (float(self.phase), self.side, self.rate2, self.thrown_rate2, self.last_rate2, self.last_y,
                self.t0, self.p0, self.prev_omega_b, float(self.attempts), *self.pi, *self.K, *self.normal,
                *self.rhs, *prev, self.prev_t, self.prev_tau)

    def set_state(self, state) -> None:
        """Restore ``get_state``'s numbers; ValueError if their count or phase is not this law's."""
        n = N_CONSTANTS
        if len(state) != STATE_LENGTH:
            raise ValueError(f"a learned-throw state has {STATE_LENGTH} numbers, got {len(state)}")
        v = [float(s) for s in state]
        phase = int(v[0])
        if phase not in (PREPARE, THROW, FLIGHT, BALANCE) or v[0] != phase or v[1] not in (-1.0, 0.0, 1.0):
            raise ValueError(f"not a learned-throw state: phase {v[0]!r}, side {v[1]!r}")
        self.phase, self.side = phase, v[1]
        (self.rate2, self.thrown_rate2, self.last_rate2, self.last_y, self.t0, self.p0,
         self.prev_omega_b) = v[2:9]
        self.attempts = int(v[9])
        i = 10
        self.pi = tuple(v[i:i + n])
        i += n
        self.K = tuple(v[i:i + 4])
        i += 4
        self.normal = v[i:i + n * n]
        i += n * n
        self.rhs = v[i:i + n]
        i += n
        prev = tuple(v[i:i + 4])
        self.prev_x = None if any(math.isnan(p) for p in prev) else prev
        self.prev_t, self.prev_tau = v[i + 4], v[i + 5]


STATE_LENGTH = 10 + N_CONSTANTS + 4 + N_CONSTANTS * N_CONSTANTS + N_CONSTANTS + 4 + 2
