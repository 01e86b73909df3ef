"""The supervisor, its control laws and the sensors as numba-compiled functions, for the batch engine.

The same laws and sampling as ``Supervisor``, controller.laws and ``Sensors``, operation for operation
(``x ** 2`` included: the C library's pow, as Python's float power calls it, with the exponent
read from the vector so that the compiler cannot turn it into x·x), so that
the batch engine's torques are the scalar path's to the last bit. A controller is a float
vector (``constants``): its model of the plant (plant.batch's layout), then its parameters; the
sensors are a vector too (``sensor_constants``), their state a tuple and a ring of delayed samples.
"""

from __future__ import annotations

import math

import numpy as np

from plant import batch as pb
from plant.tolerances import RATIO_TOL

from .params import PFL_INERTIAS, STRATEGIES, U0_MODES
from .sensors import DRIFT, GYRO, IMU, POT, RATE_ESTIMATORS, Sensors
from .supervisor import MODE_BALANCE, MODE_SWING_UP_1, MODE_SWING_UP_2, Supervisor

jit, inline = pb.jit, pb.inline

LQR, LAI, KOBAYASHI, PFL_PD, PFL_LQR = (STRATEGIES[k] for k in ("lqr", "lai", "kobayashi", "pfl_pd", "pfl_lqr"))
U0_ZERO, U0_SAT, U0_ATAN, U0_TANH = (U0_MODES[k] for k in ("zero", "sat", "atan", "tanh"))
PFL_EQ3_19 = PFL_INERTIAS["eq3_19"]

#: the constants vector: the model (plant.batch indices 0-5), the terms of Eq. 3.19 and K_pτ, gains, parameters
_MODEL = ("JT0", "JT1", "JL1", "KP0", "TWO_LR", "TWO")
_GAINS = ("K0", "K1", "K2", "K3", "KF0", "KF1", "KF2", "KF3")
_PARAMS = ("strategy", "sample_period", "limit_torque", "tau_max", "balance", "roa_b", "roa_p", "beta_1", "beta_2",
           "kp", "kd", "u0_mode", "u0_gain", "u0_limit", "alpha", "pfl_inertia", "lambda_1", "phi_1", "k_p1", "k_d1",
           "k_e1", "zeta", "k_p2", "k_d2", "phi_2", "lambda_a", "r", "mu", "epsilon")
INDEX = {name: pb.N_CONSTANTS + i for i, name in enumerate(_MODEL + _GAINS + _PARAMS)}
N_CONSTANTS = pb.N_CONSTANTS + len(INDEX)
(JT0, JT1, JL1, KP0, TWO_LR, TWO, K0, KF0, STRATEGY, SAMPLE_PERIOD, LIMIT_TORQUE, TAU_MAX, BALANCE, ROA_B, ROA_P,
 BETA_1, BETA_2, KP, KD, U0_MODE, U0_GAIN, U0_LIMIT, ALPHA, PFL_INERTIA, LAMBDA_1, PHI_1, K_P1, K_D1, K_E1, ZETA,
 K_P2, K_D2, PHI_2, LAMBDA_A, R, MU, EPSILON) = (INDEX[k] for k in (*_MODEL, "K0", "KF0", *_PARAMS))
TWO_PI = 2.0 * math.pi


#: The strategies compiled here; the others (learned_throw) run on the scalar path only.
STRATEGIES_COMPILED = ("lqr", "lai", "kobayashi", "pfl_pd", "pfl_lqr")


def constants(supervisor: Supervisor) -> np.ndarray:
    """The constants vector of a Supervisor: its model, its designed gains and its parameters.
    ValueError for a strategy that is not compiled (``STRATEGIES_COMPILED``)."""
    model, c = supervisor.model, supervisor.params
    if c.strategy not in STRATEGIES_COMPILED:
        raise ValueError(f"the batch engine has no strategy {c.strategy!r}; run it with engine scalar")
    p = model.params
    lr = p.l / p.r_p
    out = np.zeros(N_CONSTANTS)
    out[:pb.N_CONSTANTS] = pb.constants(model, 0.0, 0.0)
    out[JT0], out[JT1], out[JL1] = p.m_b * p.r_b**2, p.m_p * p.l**2, p.m_p * p.l
    out[KP0], out[TWO_LR], out[TWO] = 1.0 + p.m_b * p.r_b**2 / (p.m_p * p.r_p**2) + lr * lr, 2.0 * lr, 2.0
    out[K0:K0 + 4], out[KF0:KF0 + 4] = supervisor.K, supervisor.K_pfl
    options = {"strategy": STRATEGIES, "u0_mode": U0_MODES, "pfl_inertia": PFL_INERTIAS}
    for name in _PARAMS:
        value = getattr(c, name)
        out[INDEX[name]] = options[name][value] if name in options else float(value)
    return out


@inline
def wrap_angle(theta):
    """controller.laws.wrap_angle (math.remainder by an exact fmod)."""
    if -math.pi <= theta <= math.pi:
        w = theta
    else:
        w = np.fmod(theta, TWO_PI)
        if w > math.pi:
            w -= TWO_PI
        elif w < -math.pi:
            w += TWO_PI
    return math.pi if w == -math.pi else w


@inline
def sat(v):
    """laws.sat."""
    return max(-1.0, min(1.0, v))


@inline
def state_feedback(C, k0, x):
    """laws.state_feedback with the gain at C[k0:k0 + 4]: τ = −K·x, angles wrapped."""
    return -(C[k0] * wrap_angle(x[0]) + C[k0 + 1] * wrap_angle(x[1]) + C[k0 + 2] * x[2] + C[k0 + 3] * x[3])


@inline
def _sin_squared(C, theta):
    """math.sin(θ) ** 2 as Python computes it: pow(|sin θ|, 2)."""
    return math.pow(abs(math.sin(theta)), C[TWO])


@jit
def pfl_torque(C, x, u):
    """laws.pfl_torque on the packed constants C: the torque that gives θ̈p = u (Eq. 3.19-3.21)."""
    m11, m12, m22 = pb.mass_terms(C, x[1])
    n1, n2 = pb.bias_forces(C, x)
    ratio = m12 / m11
    tau = (m22 - m12 * ratio) * u + n2 - ratio * n1
    if C[PFL_INERTIA] == PFL_EQ3_19:
        return tau
    s2 = _sin_squared(C, x[1])
    j_tot = C[JT0] + C[JT1] * s2
    j_listing = C[JT0] + C[JL1] * s2
    return tau + (j_listing - j_tot) * u / (C[KP0] + C[TWO_LR] * math.cos(x[1]))


@inline
def lai_f_b(C, x):
    """laws.lai_f_b on the packed constants C."""
    m11, m12, m22 = pb.mass_terms(C, x[1])
    n1, n2 = pb.bias_forces(C, x)
    det = m11 * m22 - m12 * m12
    return (m12 * n1 - m11 * n2) / det, m11 / det


@inline
def lai_denominator(C, x):
    """laws.lai_denominator on the packed constants C."""
    _, b_eta = lai_f_b(C, x)
    return C[K_D1] * b_eta + C[K_E1] * (pb.energy(C, x) - pb.upright_energy(C))


@inline
def pd_reference(C, x):
    """laws.pd_reference on the packed constants C: the PD's reference input u0 (Eq. 4.48/4.50)."""
    mode = C[U0_MODE]
    if mode == U0_SAT or mode == U0_TANH:
        v, level = (pb.energy(C, x) - pb.upright_energy(C)) * x[2], C[U0_LIMIT]
        if mode == U0_SAT:
            return C[U0_GAIN] * max(-level, min(level, v))
        return C[U0_GAIN] * level * math.tanh(v / level)
    if mode == U0_ATAN:
        return C[KP] * C[ALPHA] * math.atan(x[2])
    return 0.0


@jit
def sample(C, x, engaged):
    """Supervisor.sample: (τ_ref, mode, LQR engaged); a non-finite torque gives NaN."""
    s = C[STRATEGY]
    if s == LQR:
        mode, tau = MODE_BALANCE, state_feedback(C, K0, x)
    elif s == PFL_LQR:
        mode, tau = MODE_BALANCE, pfl_torque(C, x, state_feedback(C, KF0, x))
    else:
        tb, tp = abs(wrap_angle(x[0])), abs(wrap_angle(x[1]))
        if not C[BALANCE]:
            engaged = False
        elif tb <= C[ROA_B] and tp <= C[ROA_P]:
            engaged = True
        else:
            engaged = engaged and tb <= C[BETA_1] and tp <= C[BETA_2]
        if engaged:
            mode, tau = MODE_BALANCE, state_feedback(C, K0, x)
        elif s == LAI:
            f_eta, b_eta = lai_f_b(C, x)
            if lai_denominator(C, x) <= C[ZETA]:
                lambda_2 = C[LAMBDA_A] * (1.0 + C[R])
                i_dot = -(C[K_P2] * x[1] + C[K_D2] * f_eta) / (C[K_D2] * b_eta)
                mode, tau = MODE_SWING_UP_2, i_dot - lambda_2 * sat(x[3] / C[PHI_2])
            else:
                num = C[K_P1] * x[1] + C[K_D1] * f_eta + C[LAMBDA_1] * sat(x[3] / C[PHI_1])
                mode, tau = MODE_SWING_UP_1, -num / lai_denominator(C, x)
        elif s == KOBAYASHI:
            e_z = pb.energy(C, x) - pb.upright_energy(C)
            mode, tau = MODE_SWING_UP_1, -C[MU] * e_z / (x[3] + C[EPSILON])
        else:
            u = -C[KP] * x[1] - C[KD] * x[3] + pd_reference(C, x)
            mode, tau = MODE_SWING_UP_1, pfl_torque(C, x, u)
    if C[LIMIT_TORQUE]:
        tau = max(-C[TAU_MAX], min(C[TAU_MAX], tau))
    if not math.isfinite(tau):
        tau = math.nan
    return tau, mode, engaged


@inline
def sample_range(T, t, h, n_next):
    """controller.sampling.sample_instants: (the first index n ≥ n_next with n·T ≥ t, the first at or after t + h)."""
    return max(n_next, math.ceil(t / T - RATIO_TOL)), math.ceil((t + h) / T - RATIO_TOL)


@jit
def do_step(C, t, h, x, tau_ref, mode, engaged, n_next):
    """Supervisor.do_step: sample at every n·T in [t, t+h). Returns (τ_ref, mode, engaged, n_next, samples taken)."""
    n_first, n_end = sample_range(C[SAMPLE_PERIOD], t, h, n_next)
    for _ in range(n_first, n_end):
        tau_ref, mode, engaged = sample(C, x, engaged)
        if math.isnan(tau_ref):
            break
    return tau_ref, mode, engaged, max(n_next, n_end), max(0, n_end - n_first)


# ----- Sensors, controller.sensors ------------------------------------------------------------
#: the sensor constants vector
(S_PERIOD, S_POT_RES, S_POT_NOISE, S_IMU_NOISE, S_IMU_BIAS, S_IMU_DRIFT, S_GYRO_NOISE, S_ESTIMATOR, S_A, S_DELAY,
 S_SEED, S_PASSES) = range(12)
N_SENSOR_CONSTANTS = 12
RATES_TRUE, RATES_GYRO, RATES_GYRO_FILTERED = (RATE_ESTIMATORS[k] for k in ("true", "gyro", "gyro_filtered"))
_GOLDEN, _MIX1, _MIX2 = np.uint64(0x9E3779B97F4A7C15), np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB)
_U2, _U11, _U27, _U30, _U31 = np.uint64(2), np.uint64(11), np.uint64(27), np.uint64(30), np.uint64(31)
_ONE = np.uint64(1)


def sensor_constants(sensors: Sensors) -> np.ndarray:
    """The constants vector of a Sensors block: its parameters, the low-pass's a = e^(−T/T_f), pass-through."""
    p = sensors.params
    return np.array([p.sample_period, p.pot_resolution, p.pot_noise, p.imu_noise, p.imu_bias, p.imu_drift,
                     p.gyro_noise, RATE_ESTIMATORS[p.rate_estimator], sensors.filter_coefficient, p.delay, p.seed,
                     p.passes_through])


@inline
def _splitmix64(z):
    """sensors._splitmix64 in uint64 arithmetic (wrapping as its masks do)."""
    z = z + _GOLDEN
    z = (z ^ (z >> _U30)) * _MIX1
    z = (z ^ (z >> _U27)) * _MIX2
    return z ^ (z >> _U31)


@inline
def gaussian(seed, n, channel):
    """sensors.gaussian: the N(0, 1) draw of ``channel`` at sample ``n`` for ``seed``."""
    key = _splitmix64(_splitmix64(np.uint64(seed)) ^ ((np.uint64(n) << _U2) | np.uint64(channel)))
    u1 = float((key >> _U11) + _ONE) / 2.0**53
    u2 = float(_splitmix64(key) >> _U11) / 2.0**53
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@jit
def sensor_sample(S, n, x, state, ring):
    """Sensors.sample at sample n of the state x. ``state`` is (outputs, bias, last angles, filtered rates,
    samples taken) and ``ring`` (delay + 1 rows) holds the measurements of the delay; returns the new state."""
    outputs, bias, last, filtered, taken = state
    if S[S_PASSES]:
        return (x[0], x[1], x[2], x[3]), bias, last, filtered, taken + 1
    seed = int(S[S_SEED])
    theta_p = x[1] if S[S_POT_NOISE] == 0.0 else x[1] + S[S_POT_NOISE] * gaussian(seed, n, POT)
    if S[S_POT_RES] > 0.0:
        theta_p = S[S_POT_RES] * np.rint(theta_p / S[S_POT_RES])
    if n > 0 and S[S_IMU_DRIFT] > 0.0:
        bias += S[S_IMU_DRIFT] * math.sqrt(S[S_PERIOD]) * gaussian(seed, n, DRIFT)
    theta_b = x[0] + bias
    if S[S_IMU_NOISE] > 0.0:
        theta_b += S[S_IMU_NOISE] * gaussian(seed, n, IMU)
    if S[S_ESTIMATOR] == RATES_TRUE:
        rate_b, rate_p = x[2], x[3]
    else:
        prev_b, prev_p = last if n > 0 and math.isfinite(last[0]) else (theta_b, theta_p)
        raw_b, raw_p = (theta_b - prev_b) / S[S_PERIOD], (theta_p - prev_p) / S[S_PERIOD]
        gyro = 0.0
        if S[S_ESTIMATOR] == RATES_GYRO or S[S_ESTIMATOR] == RATES_GYRO_FILTERED:
            gyro = x[2] + (S[S_GYRO_NOISE] * gaussian(seed, n, GYRO) if S[S_GYRO_NOISE] > 0.0 else 0.0)
            if S[S_ESTIMATOR] == RATES_GYRO_FILTERED:
                raw_b = gyro
        a = S[S_A]
        filtered = (a * filtered[0] + (1.0 - a) * raw_b, a * filtered[1] + (1.0 - a) * raw_p)
        rate_b, rate_p = filtered
        if S[S_ESTIMATOR] == RATES_GYRO:
            rate_b = gyro
    last = (theta_b, theta_p)
    delay = int(S[S_DELAY])
    if delay == 0:
        return (theta_b, theta_p, rate_b, rate_p), bias, last, filtered, taken + 1
    slot = taken % (delay + 1)
    ring[slot, 0], ring[slot, 1], ring[slot, 2], ring[slot, 3] = theta_b, theta_p, rate_b, rate_p
    out = 0 if taken < delay else (taken + 1) % (delay + 1)   # the sample of ``delay`` samples before
    return (ring[out, 0], ring[out, 1], ring[out, 2], ring[out, 3]), bias, last, filtered, taken + 1


@jit
def sensor_do_step(S, t, h, x, state, ring, n_next):
    """Sensors.do_step: sample at every n·T in [t, t + h) with x held. Returns (state, n_next)."""
    n_first, n_end = sample_range(S[S_PERIOD], t, h, n_next)
    for n in range(n_first, n_end):
        state = sensor_sample(S, n, x, state, ring)
    return state, max(n_next, n_end)


@jit
def sensor_initial_state(S):
    """Sensors.reset's state as ``sensor_sample`` takes it, and its empty ring."""
    return ((0.0, 0.0, 0.0, 0.0), S[S_IMU_BIAS], (math.nan, math.nan), (0.0, 0.0), 0), \
        np.zeros((int(S[S_DELAY]) + 1, 4))
