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
inside the sub-step (see plant.simulator). The laws themselves are kernels: plant.kernels's
``limit_accelerations``, ``release`` and ``impact``, with the model's code ``lm``.
"""

from __future__ import annotations

from .kernels import CONTACT, NONE, THESIS, V_REST

#: the limit models by name, and their codes (the plant FMU's ``limit_model``)
LIMIT_MODELS = {"none": NONE, "thesis": THESIS, "contact": CONTACT}

__all__ = ["LIMIT_MODELS", "V_REST"]
