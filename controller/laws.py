"""Control laws of thesis ch. 4 and the supervisor's sample, as kernels (plant.kernel).

Every law is a function of the controller's constants C (``ControllerConstants``: its model of the
plant, the terms of Eq. 3.19 and K_pτ, the LQR gains and the parameters, options as their codes) and
the measured state x = (θb, θp, ωb, ωp) [rad, rad/s]. ``Supervisor`` calls them; the batch engine
compiles them. ``x ** 2`` is computed as Python computes it, pow(|x|, 2) with the exponent read from
C (``two``), so that the compiler cannot turn it into x·x.
"""

from __future__ import annotations

import math

import numpy as np

from plant import kernels as pk
from plant.kernel import kernel

from .params import PFL_INERTIAS, STRATEGIES, U0_MODES, ControllerParams

LQR, LAI, KOBAYASHI, PFL_PD, PFL_LQR, LEARNED_THROW, OPTIMAL_TRACKING = (
    STRATEGIES[k] for k in ("lqr", "lai", "kobayashi", "pfl_pd", "pfl_lqr", "learned_throw", "optimal_tracking"))
U0_ZERO, U0_SAT, U0_ATAN, U0_TANH = (U0_MODES[k] for k in ("zero", "sat", "atan", "tanh"))
PFL_EQ3_19 = PFL_INERTIAS["eq3_19"]
#: Controller modes, the ``mode`` output. Law 1 is the strategy's swing-up law
#: (Lai's V1, Kobayashi's energy law, or the PFL PD), law 2 is Lai's V2.
MODE_SWING_UP_1 = 1
MODE_SWING_UP_2 = 2
MODE_BALANCE = 3
TWO_PI = 2.0 * math.pi
#: the parameters C carries, by their ControllerParams names (options as codes)
PARAMETERS = ("strategy", "sample_period", "limit_torque", "tau_max", "balance", "roa_b", "roa_p", "beta_1",
              "beta_2", "kp", "kd", "u0_mode", "u0_gain", "u0_limit", "alpha", "pfl_inertia", "lambda_1", "phi_1",
              "k_p1", "k_d1", "k_e1", "zeta", "k_p2", "k_d2", "phi_2", "lambda_a", "r", "mu", "epsilon",
              "throw_rate", "throw_slope", "throw_start", "catch_theta_b", "catch_band", "flight_kp", "flight_kd",
              "id_prior", "id_torque_equation", "lqr_q", "lqr_r")
_OPTIONS = {"strategy": STRATEGIES, "u0_mode": U0_MODES, "pfl_inertia": PFL_INERTIAS}



#: the terms of Eq. 3.19 and K_pτ: m_b·r_b² and m_p·l [kg m²] of J_tot, m_p·l [kg m] of the listings' J_tot
#: (docs/errata.md item 5), 1 + m_b·r_b²/(m_p·r_p²) + (l/r_p)² and 2·l/r_p of K_pτ (Eq. 3.20b), and 2.0, the
#: exponent of sin²θ
TERMS = ("jt0", "jt1", "jl1", "kp0", "two_lr", "two")
#: the gains: the LQR's (Eq. 4.16), the PFL-LQR's (Eq. 4.40) and the learned throw's first (its sampled-loop LQR
#: on the model, controller.throw.redesign), each on (θb, θp, ωb, ωp)
GAINS = tuple(f"{gain}_k{i}" for gain in ("lqr", "pfl", "throw") for i in range(4))
#: the model's limits [rad] (the learned throw's stops)
LIMITS = ("theta_b_lim", "theta_p_lim")
ControllerConstants = pk.constants_type(
    "ControllerConstants", pk.AcrobotConstants._fields, TERMS, GAINS, LIMITS, PARAMETERS,
    doc="What the laws read: the model (plant.kernels.AcrobotConstants), TERMS, GAINS, LIMITS and the "
        "parameters (PARAMETERS, in their units; options as codes).")


def controller_constants(model, params: ControllerParams, K, K_pfl, K_throw=(math.nan,) * 4) -> ControllerConstants:
    """The constants of a controller: its model (an ``Acrobot``), its parameters and its gains (the learned
    throw's first one, ``K_throw``, for that strategy)."""
    p = model.params
    lr = p.l / p.r_p
    values = {name: float(_OPTIONS[name][getattr(params, name)] if name in _OPTIONS else getattr(params, name))
              for name in PARAMETERS}
    gains = dict(zip(GAINS, (float(k) for k in (*K, *K_pfl, *K_throw)), strict=True))
    return ControllerConstants(
        *model.constants, jt0=p.m_b * p.r_b**2, jt1=p.m_p * p.l**2, jl1=p.m_p * p.l,
        kp0=1.0 + p.m_b * p.r_b**2 / (p.m_p * p.r_p**2) + lr * lr, two_lr=2.0 * lr, two=2.0,
        theta_b_lim=p.theta_b_lim, theta_p_lim=p.theta_p_lim, **gains, **values)


@kernel
def wrap_angle(theta):
    """Angle mapped to (−π, π]: the residue modulus 2π of Sec. 4.1.1 on both sides of zero (math.remainder's
    value, by an exact fmod)."""
    if -math.pi <= theta <= math.pi:
        w = theta
    else:
        w = float(np.fmod(theta, TWO_PI))
        if w > math.pi:
            w -= TWO_PI
        elif w < -math.pi:
            w += TWO_PI
    return math.pi if w == -math.pi else w


@kernel
def sat(v):
    """Unit saturation, sat(v) = sgn(v) for |v| ≥ 1, v otherwise (Sec. 4.1.2)."""
    return max(-1.0, min(1.0, v))


@kernel
def state_feedback(K, x):
    """u = −Kx, Eq. 4.12, with the angles wrapped to (−π, π]: a torque [N m] for the LQR gain, θ̈p [rad/s²] for
    the PFL-LQR gain."""
    return -(K[0] * wrap_angle(x[0]) + K[1] * wrap_angle(x[1]) + K[2] * x[2] + K[3] * x[3])


@kernel
def lqr_gain(C):
    """The LQR gain K of Eq. 4.16, (θb, θp, ωb, ωp)."""
    return C.lqr_k0, C.lqr_k1, C.lqr_k2, C.lqr_k3


@kernel
def pfl_gain(C):
    """The PFL-LQR gain K_pfl of Eq. 4.40, (θb, θp, ωb, ωp)."""
    return C.pfl_k0, C.pfl_k1, C.pfl_k2, C.pfl_k3


@kernel
def pfl_torque(C, x, u):
    """The torque that makes θ̈p = u, Eq. 4.31/4.33, with the J_tot ``pfl_inertia`` names: Eq. 3.19's (exact) or
    the listings' (θ̈p is then not u, errata 5). [N m]"""
    tau = pk.pfl_torque(C, x, u)
    if C.pfl_inertia == PFL_EQ3_19:
        return tau
    s2 = math.pow(abs(math.sin(x[1])), C.two)
    j_tot = C.jt0 + C.jt1 * s2
    j_listing = C.jt0 + C.jl1 * s2
    return tau + (j_listing - j_tot) * u / (C.kp0 + C.two_lr * math.cos(x[1]))


@kernel
def lai_f_b(C, x):
    """(f_η [rad/s²], b_η [1/(kg m²)]): the pendulum rows of f(x) = −M⁻¹(Cθ̇ + G) and b(x) = M⁻¹F, Eq. 4.6."""
    m11, m12, m22 = pk.mass_terms(C, x[1])
    n1, n2 = pk.bias_forces(C, x)
    det = m11 * m22 - m12 * m12
    return (m12 * n1 - m11 * n2) / det, m11 / det


@kernel
def lai_denominator(C, x):
    """k_d1·b_η + k_e1·(E − E0): law 1's denominator and the switching function of Eq. 4.19."""
    _, b_eta = lai_f_b(C, x)
    return C.k_d1 * b_eta + C.k_e1 * (pk.energy(C, x) - pk.upright_energy(C))


@kernel
def lai_law_1(C, x):
    """τ of V1, Eq. 4.8b. [N m]"""
    f_eta, _ = lai_f_b(C, x)
    num = C.k_p1 * x[1] + C.k_d1 * f_eta + C.lambda_1 * sat(x[3] / C.phi_1)
    return -num / lai_denominator(C, x)


@kernel
def lai_law_2(C, x):
    """τ of V2, Eq. 4.8d with λ2 = λa(1 + r) (Eq. 4.9), proportional term on θp as in V2 and the listing. [N m]"""
    f_eta, b_eta = lai_f_b(C, x)
    lambda_2 = C.lambda_a * (1.0 + C.r)
    i_dot = -(C.k_p2 * x[1] + C.k_d2 * f_eta) / (C.k_d2 * b_eta)
    return i_dot - lambda_2 * sat(x[3] / C.phi_2)


@kernel
def kobayashi_law(C, x):
    """τ = −μ·E_z/(θ̇p + ε), Eq. 4.24, E_z = E − E0 (Eq. 4.21). [N m]"""
    e_z = pk.energy(C, x) - pk.upright_energy(C)
    return -C.mu * e_z / (x[3] + C.epsilon)


@kernel
def pd_reference(C, x):
    """Reference input u0 of the PD swing-up: 0, Eq. 4.48 (sat, or its smooth reading tanh, both at the level
    u0_limit of sat2) or Eq. 4.50 (atan). [rad/s²]"""
    mode = C.u0_mode
    if mode == U0_SAT or mode == U0_TANH:
        v, level = (pk.energy(C, x) - pk.upright_energy(C)) * x[2], C.u0_limit
        if mode == U0_SAT:
            return C.u0_gain * max(-level, min(level, v))
        return C.u0_gain * level * math.tanh(v / level)
    if mode == U0_ATAN:
        return C.kp * C.alpha * math.atan(x[2])
    return 0.0


@kernel
def pfl_pd_law(C, x):
    """PD swing-up u = −kp·θp − kd·ωp + u0 (Eq. 4.35) through the PFL torque (Eq. 4.31/4.33). [N m]"""
    u = -C.kp * x[1] - C.kd * x[3] + pd_reference(C, x)
    return pfl_torque(C, x, u)


@kernel
def lqr_on(C, x, engaged):
    """The listing 'hysteresis': in the region of attraction, or engaged and inside the workspace (angles
    wrapped); never with ``balance`` off."""
    if not C.balance:
        return False
    tb, tp = abs(wrap_angle(x[0])), abs(wrap_angle(x[1]))
    if tb <= C.roa_b and tp <= C.roa_p:
        return True
    return engaged and tb <= C.beta_1 and tp <= C.beta_2


@kernel
def law(C, x, engaged):
    """(τ [N m], mode, LQR engaged) of the strategies that remember nothing but the hysteresis (Sec. 4.1.7):
    lqr and pfl_lqr balance all the time; the others swing up until the LQR engages."""
    s = C.strategy
    if s == LQR:
        return state_feedback(lqr_gain(C), x), MODE_BALANCE, engaged
    if s == PFL_LQR:
        return pfl_torque(C, x, state_feedback(pfl_gain(C), x)), MODE_BALANCE, engaged
    engaged = lqr_on(C, x, engaged)
    if engaged:
        return state_feedback(lqr_gain(C), x), MODE_BALANCE, engaged
    if s == LAI:
        if lai_denominator(C, x) <= C.zeta:
            return lai_law_2(C, x), MODE_SWING_UP_2, engaged
        return lai_law_1(C, x), MODE_SWING_UP_1, engaged
    if s == KOBAYASHI:
        return kobayashi_law(C, x), MODE_SWING_UP_1, engaged
    return pfl_pd_law(C, x), MODE_SWING_UP_1, engaged


@kernel
def limited(C, tau):
    """τ clipped to ±tau_max with ``limit_torque``; NaN for a non-finite torque. [N m]"""
    if C.limit_torque:
        tau = max(-C.tau_max, min(C.tau_max, tau))
    return tau if math.isfinite(tau) else math.nan
