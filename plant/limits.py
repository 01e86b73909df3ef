"""Angular limits of the bicycle (±θb_lim) and of the pendulum relative to the frame (±θp_lim).

Two models, selected by name:

``thesis`` (default) — Figure 3.5's integrators with limitation, Sec. 3.6. When a link reaches
    its limit its velocity integrator is reset to zero, and while it sits there its
    acceleration is grounded (held at zero). The *other* link keeps the free
    dynamics M⁻¹([τd, τ] − Cθ̇ − G), as if the limited link were still free to accelerate;
    actuator torque into the pendulum's limit is blocked (τ := 0 when it pushes into it);
    the link leaves its limit as soon as its free acceleration (with the torque acting)
    points away.

``contact`` — a physically consistent unilateral stop. While a link rests on its stop the
    other moves with the constrained dynamics (the stop's reaction λ is solved for, so that
    the resting link's acceleration is exactly zero); the stop releases when λ would have
    to pull. An impact is plastic: q̇⁺ = (I − M⁻¹Jᵀ(JM⁻¹Jᵀ)⁻¹J) q̇⁻, i.e. at the tilt stop
    θ̇b⁺ = 0 and θ̇p⁺ = θ̇p⁻ + (m12/m22)θ̇b⁻, at the pendulum stop θ̇p⁺ = 0 and
    θ̇b⁺ = θ̇b⁻ + (m12/m11)θ̇p⁻. Kinetic energy never rises across an impact.
    An impact that would lift the other, resting link off its stop slower than V_REST
    leaves it resting (the end of a Zeno sequence of ever smaller impacts).
    Actuator torque into the pendulum's stop needs no blocking: it only enters the
    pendulum's row, whose acceleration the stop's reaction cancels.

Where they differ: the thesis model throws away the momentum of the stopped link (the other
link's velocity is unchanged at impact) and lets the free link accelerate with the free
dynamics while the other rests. With the bicycle on its stop and the pendulum swinging,
the thesis model gives θ̈p = (M⁻¹ f)₂, the contact model θ̈p = f₂/m22.

``none`` — no limits (the unlimited Acrobot of Fig. 4.7 and 4.9).

A release is decided at the start of each integrator sub-step; a limit *crossing* is located
inside the sub-step (see plant.simulator).
"""

from __future__ import annotations

LIMIT_MODELS = {"none": 0, "thesis": 1, "contact": 2}

#: Contact model: a resting link that an impact would lift off its stop slower than this
#: stays on it (rad/s). It ends the Zeno sequence of ever smaller alternating impacts that
#: rigid stops produce when both links come to rest on them.
V_REST = 1e-3


def thesis_accelerations(model, x, tau, tau_d, at_b, at_p):
    """Accelerations of the thesis model; a link on its limit (at_b, at_p ∈ {−1, +1}) is held still.

    Parameters
    ----------
    model : Acrobot
    x : sequence of float
        (θb, θp, θ̇b, θ̇p) [rad, rad/s].
    tau, tau_d : float
        Actuator torque on the pendulum joint and disturbance on the bicycle joint [N m].
    at_b, at_p : int
        −1/0/+1: the bicycle and the pendulum on their lower/no/upper limit.

    Returns
    -------
    tuple of float
        (θ̈b, θ̈p) [rad/s²].
    """
    if at_p * tau > 0.0:
        tau = 0.0
    ab, ap = model.accelerations(x, tau, tau_d)
    return (0.0 if at_b else ab), (0.0 if at_p else ap)


def thesis_release(model, x, tau, tau_d, at_b, at_p):
    """Links whose free acceleration points away from their limit leave it (Sec. 3.6).

    The acceleration is taken with the actuator torque unblocked: the torque acts again as
    soon as the pendulum is off its limit, so a torque pushing into the limit keeps it there.

    Parameters
    ----------
    model : Acrobot
    x : sequence of float
        (θb, θp, θ̇b, θ̇p) [rad, rad/s].
    tau, tau_d : float
        Actuator torque on the pendulum joint and disturbance on the bicycle joint [N m].
    at_b, at_p : int
        −1/0/+1: the bicycle and the pendulum on their lower/no/upper limit.

    Returns
    -------
    tuple of int
        The links still held (at_b, at_p).
    """
    ab, ap = model.accelerations(x, tau, tau_d)
    if at_b and ab * at_b < 0.0:
        at_b = 0
    if at_p and ap * at_p < 0.0:
        at_p = 0
    return at_b, at_p


def contact_accelerations(model, x, tau, tau_d, at_b, at_p):
    """Constrained accelerations with the stops at_b, at_p active (their links' accelerations are 0).

    Parameters
    ----------
    model : Acrobot
    x : sequence of float
        (θb, θp, θ̇b, θ̇p) [rad, rad/s].
    tau, tau_d : float
        Actuator torque on the pendulum joint and disturbance on the bicycle joint [N m].
    at_b, at_p : int
        −1/0/+1: the bicycle and the pendulum on their lower/no/upper limit.

    Returns
    -------
    tuple of float
        (θ̈b, θ̈p) [rad/s²].
    """
    if at_b and at_p:
        return 0.0, 0.0
    m11, m12, m22 = model.mass_terms(x[1])
    n1, n2 = model.bias_forces(x)
    if at_b:
        return 0.0, (tau - n2) / m22
    if at_p:
        return (tau_d - n1) / m11, 0.0
    return model.accelerations(x, tau, tau_d)


def contact_release(model, x, tau, tau_d, at_b, at_p):
    """Active set of the stops: the solution of the two-contact complementarity problem.

    A stop stays active while its reaction pushes (λ·side ≤ 0); a released link must not
    accelerate into its stop. With two unknowns the candidates are enumerated, most
    constrained first; M positive definite makes the consistent one unique.

    Parameters
    ----------
    model : Acrobot
    x : sequence of float
        (θb, θp, θ̇b, θ̇p) [rad, rad/s].
    tau, tau_d : float
        Actuator torque on the pendulum joint and disturbance on the bicycle joint [N m].
    at_b, at_p : int
        −1/0/+1: the bicycle and the pendulum on their lower/no/upper limit.

    Returns
    -------
    tuple of int
        The stops still active (at_b, at_p).
    """
    if not at_b and not at_p:
        return 0, 0
    m11, m12, m22 = model.mass_terms(x[1])
    n1, n2 = model.bias_forces(x)
    f1, f2 = tau_d - n1, tau - n2
    candidates = [(at_b, at_p), (at_b, 0), (0, at_p), (0, 0)]
    for cb, cp in candidates:
        ab, ap = contact_accelerations(model, x, tau, tau_d, cb, cp)
        # reactions λ = M q̈ − f on the active rows
        lam_b = m11 * ab + m12 * ap - f1
        lam_p = m12 * ab + m22 * ap - f2
        ok = True
        if cb and lam_b * cb > 0.0:
            ok = False
        if cp and lam_p * cp > 0.0:
            ok = False
        if at_b and not cb and ab * at_b > 0.0:
            ok = False
        if at_p and not cp and ap * at_p > 0.0:
            ok = False
        if ok:
            return cb, cp
    return 0, 0


def thesis_impact(model, x, hit_b, hit_p, at_b, at_p):
    """Velocity reset of Fig. 3.5: the link that reaches its limit stops, the other keeps its speed.

    Parameters
    ----------
    model : Acrobot
    x : sequence of float
        (θb, θp, θ̇b, θ̇p) [rad, rad/s].
    hit_b, hit_p : int
        −1/0/+1: the limit each link reaches now.
    at_b, at_p : int
        −1/0/+1: the limit each link rests on.

    Returns
    -------
    tuple of float
        The rates after the impact (θ̇b, θ̇p) [rad/s].
    """
    wb = 0.0 if (hit_b or at_b) else x[2]
    wp = 0.0 if (hit_p or at_p) else x[3]
    return wb, wp


def _project(m11, m12, m22, wb, wp, lock_b, lock_p):
    """q̇⁺ = (I − M⁻¹Jᵀ(JM⁻¹Jᵀ)⁻¹J) q̇⁻ for the locked rows J."""
    if lock_b and lock_p:
        return 0.0, 0.0
    if lock_b:
        return 0.0, wp + (m12 / m22) * wb
    if lock_p:
        return wb + (m12 / m11) * wp, 0.0
    return wb, wp


def contact_impact(model, x, hit_b, hit_p, at_b, at_p):
    """Plastic impact of the hitting stops; a resting stop joins the impact only if its impulse pushes.

    Parameters
    ----------
    model : Acrobot
    x : sequence of float
        (θb, θp, θ̇b, θ̇p) [rad, rad/s].
    hit_b, hit_p : int
        −1/0/+1: the limit each link reaches now.
    at_b, at_p : int
        −1/0/+1: the limit each link rests on.

    Returns
    -------
    tuple of float
        The rates after the impact (θ̇b, θ̇p) [rad/s].
    """
    m11, m12, m22 = model.mass_terms(x[1])
    wb, wp = x[2], x[3]
    rest_b = 0 if hit_b else at_b
    rest_p = 0 if hit_p else at_p
    for use_b, use_p in ((bool(rest_b), bool(rest_p)), (bool(rest_b), False), (False, bool(rest_p)), (False, False)):
        lock_b, lock_p = bool(hit_b) or use_b, bool(hit_p) or use_p
        wb_new, wp_new = _project(m11, m12, m22, wb, wp, lock_b, lock_p)
        imp_b = m11 * (wb_new - wb) + m12 * (wp_new - wp)
        imp_p = m12 * (wb_new - wb) + m22 * (wp_new - wp)
        ok = True
        for rest, used, imp, w in ((rest_b, use_b, imp_b, wb_new), (rest_p, use_p, imp_p, wp_new)):
            if rest and used and imp * rest > 0.0:
                ok = False
            if rest and not used and (w * rest > 0.0 or abs(w) < V_REST):
                ok = False
        if ok:
            return wb_new, wp_new
    return _project(m11, m12, m22, wb, wp, True, True)


LIMIT_LAWS = {
    "thesis": (thesis_accelerations, thesis_release, thesis_impact),
    "contact": (contact_accelerations, contact_release, contact_impact),
}
