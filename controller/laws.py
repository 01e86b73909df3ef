"""Control laws of thesis ch. 4 as pure functions of the measured state x = (θb, θp, ωb, ωp)."""

from __future__ import annotations

import math

from plant import Acrobot

from .params import ControllerParams


def wrap_angle(theta: float) -> float:
    """Angle mapped to (−π, π]: the residue modulus 2π of Sec. 4.1.1 on both sides of zero."""
    wrapped = math.remainder(theta, 2.0 * math.pi)
    return math.pi if wrapped == -math.pi else wrapped


def sat(v: float) -> float:
    """Unit saturation, sat(v) = sgn(v) for |v| ≥ 1, v otherwise (Sec. 4.1.2)."""
    return max(-1.0, min(1.0, v))


def state_feedback(K, x) -> float:
    """u = −Kx, Eq. 4.12, with the angles wrapped to (−π, π].

    Parameters
    ----------
    K : sequence of float
        The four gains.
    x : sequence of float
        (θb, θp, θ̇b, θ̇p) [rad, rad/s].

    Returns
    -------
    float
        u = −Kx: a torque [N m] for the LQR gain, θ̈p [rad/s²] for the PFL-LQR gain.
    """
    return -(K[0] * wrap_angle(x[0]) + K[1] * wrap_angle(x[1]) + K[2] * x[2] + K[3] * x[3])


def lai_f_b(model: Acrobot, x) -> tuple[float, float]:
    """(f_η, b_η): the pendulum rows of f(x) = −M⁻¹(Cθ̇ + G) and b(x) = M⁻¹F, Eq. 4.6.

    Parameters
    ----------
    model : plant.Acrobot
    x : sequence of float
        (θb, θp, θ̇b, θ̇p) [rad, rad/s].

    Returns
    -------
    tuple of float
        (f_η [rad/s²], b_η [1/(kg m²)]).
    """
    m11, m12, m22 = model.mass_terms(x[1])
    n1, n2 = model.bias_forces(x)
    det = m11 * m22 - m12 * m12
    return (m12 * n1 - m11 * n2) / det, m11 / det


def lai_denominator(model: Acrobot, x, c: ControllerParams) -> float:
    """k_d1·b_η + k_e1·(E − E0): law 1's denominator and the switching function of Eq. 4.19.

    Parameters
    ----------
    model : plant.Acrobot
    x : sequence of float
        (θb, θp, θ̇b, θ̇p) [rad, rad/s].
    c : ControllerParams
        Its k_d1 and k_e1.

    Returns
    -------
    float
    """
    _, b_eta = lai_f_b(model, x)
    return c.k_d1 * b_eta + c.k_e1 * (model.energy(x) - model.upright_energy)


def lai_law_1(model: Acrobot, x, c: ControllerParams) -> float:
    """τ of V1, Eq. 4.8b. [N m]

    Parameters
    ----------
    model : plant.Acrobot
    x : sequence of float
        (θb, θp, θ̇b, θ̇p) [rad, rad/s].
    c : ControllerParams
        Its k_p1, k_d1, k_e1, λ1 and φ1.

    Returns
    -------
    float
        The torque [N m].
    """
    f_eta, _ = lai_f_b(model, x)
    num = c.k_p1 * x[1] + c.k_d1 * f_eta + c.lambda_1 * sat(x[3] / c.phi_1)
    return -num / lai_denominator(model, x, c)


def lai_law_2(model: Acrobot, x, c: ControllerParams) -> float:
    """τ of V2, Eq. 4.8d with λ2 = λa(1 + r) (Eq. 4.9), proportional term on θp as in V2 and the listing. [N m]

    Parameters
    ----------
    model : plant.Acrobot
    x : sequence of float
        (θb, θp, θ̇b, θ̇p) [rad, rad/s].
    c : ControllerParams
        Its k_p2, k_d2, λa, r and φ2.

    Returns
    -------
    float
        The torque [N m].
    """
    f_eta, b_eta = lai_f_b(model, x)
    lambda_2 = c.lambda_a * (1.0 + c.r)
    i_dot = -(c.k_p2 * x[1] + c.k_d2 * f_eta) / (c.k_d2 * b_eta)
    return i_dot - lambda_2 * sat(x[3] / c.phi_2)


def kobayashi_law(model: Acrobot, x, c: ControllerParams) -> float:
    """τ = −μ·E_z/(θ̇p + ε), Eq. 4.24, E_z = E − E0 (Eq. 4.21). [N m]

    Parameters
    ----------
    model : plant.Acrobot
    x : sequence of float
        (θb, θp, θ̇b, θ̇p) [rad, rad/s].
    c : ControllerParams
        Its μ and ε.

    Returns
    -------
    float
        The torque [N m].
    """
    e_z = model.energy(x) - model.upright_energy
    return -c.mu * e_z / (x[3] + c.epsilon)


def pd_reference(model: Acrobot, x, c: ControllerParams) -> float:
    """Reference input u0 of the PD swing-up: 0, Eq. 4.48 (sat, or its smooth reading tanh, both at the
    level u0_limit of sat2) or Eq. 4.50 (atan). [rad/s²]

    Parameters
    ----------
    model : plant.Acrobot
    x : sequence of float
        (θb, θp, θ̇b, θ̇p) [rad, rad/s].
    c : ControllerParams
        Its u0_mode and the gains of that mode.

    Returns
    -------
    float
        u0 [rad/s²].
    """
    if c.u0_mode in ("sat", "tanh"):
        v, level = (model.energy(x) - model.upright_energy) * x[2], c.u0_limit
        if c.u0_mode == "sat":
            return c.u0_gain * max(-level, min(level, v))
        return c.u0_gain * level * math.tanh(v / level)
    if c.u0_mode == "atan":
        return c.kp * c.alpha * math.atan(x[2])
    return 0.0


def pfl_torque(model: Acrobot, x, u: float, pfl_inertia: str) -> float:
    """The torque that makes θ̈p = u, Eq. 4.31/4.33, with the J_tot ``pfl_inertia`` names:
    ``eq3_19`` (exact) or ``listing`` (the listings' expression, errata 5). [N m]

    Parameters
    ----------
    model : plant.Acrobot
    x : sequence of float
        (θb, θp, θ̇b, θ̇p) [rad, rad/s].
    u : float
        The pendulum acceleration wanted [rad/s²].
    pfl_inertia : str
        ``eq3_19`` or ``listing``.

    Returns
    -------
    float
        The torque [N m].
    """
    return model.pfl_torque(x, u) if pfl_inertia == "eq3_19" else model.pfl_torque_listing(x, u)


def pfl_pd_law(model: Acrobot, x, c: ControllerParams) -> float:
    """PD swing-up u = −kp·θp − kd·ωp + u0 (Eq. 4.35) through the PFL torque (Eq. 4.31/4.33). [N m]

    Parameters
    ----------
    model : plant.Acrobot
    x : sequence of float
        (θb, θp, θ̇b, θ̇p) [rad, rad/s].
    c : ControllerParams
        Its kp, kd, u0 settings and pfl_inertia.

    Returns
    -------
    float
        The torque [N m].
    """
    u = -c.kp * x[1] - c.kd * x[3] + pd_reference(model, x, c)
    return pfl_torque(model, x, u, c.pfl_inertia)


def pfl_lqr_law(model: Acrobot, K_pfl, x, pfl_inertia: str) -> float:
    """PFL LQR: u = −K_pfl·x on Eq. 3.32, torque by Eq. 4.31 (listing FeedbackLinearization_LQR). [N m]

    Parameters
    ----------
    model : plant.Acrobot
    K_pfl : sequence of float
        The four PFL-LQR gains (``lqr.pfl_lqr``).
    x : sequence of float
        (θb, θp, θ̇b, θ̇p) [rad, rad/s].
    pfl_inertia : str
        ``eq3_19`` or ``listing``.

    Returns
    -------
    float
        The torque [N m].
    """
    return pfl_torque(model, x, state_feedback(K_pfl, x), pfl_inertia)
