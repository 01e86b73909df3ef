"""The arithmetic of the limited Acrobot, once: dynamics, limit laws, RK4 and event location.

``Acrobot``, the limit models and ``BicyclePlant`` (plant.dynamics, plant.limits, plant.simulator)
call these kernels; the batch engine compiles them (plant.kernel). A plant is a named tuple of
constants (``PlantConstants``, or any record with its fields); a state is (x, at_b, at_p), x the
tuple (θb, θp, ωb, ωp) [rad, rad/s] and at_b, at_p ∈ {−1, 0, +1} the links resting on their
lower/no/upper limit. Errors are status codes, not exceptions (``OK``, ``EVENTS``, ``NONFINITE``);
the classes turn them into exceptions.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from .kernel import kernel

#: the limit models' codes (plant.limits.LIMIT_MODELS)
NONE, THESIS, CONTACT = 0, 1, 2
#: Contact model: a resting link that an impact would lift off its stop slower than this stays on it
#: (rad/s). It ends the Zeno sequence of ever smaller alternating impacts that rigid stops produce
#: when both links come to rest on them.
V_REST = 1e-3
#: status codes of a step
OK, EVENTS, NONFINITE = 0, 1, 2
#: the most limit events located in one RK4 sub-step (more: status EVENTS)
MAX_EVENTS_PER_SUBSTEP = 8


class AcrobotConstants(NamedTuple):
    """The constants of Eq. 3.9c and 3.11: M(θ) = [[m11_0 + 2h·cosθp, m12_0 + h·cosθp], [·, m22]],
    G(θ) = [−gb·sinθb − gp·sin(θb+θp), −gp·sin(θb+θp)]; h = m_p·r_p·l, gb = (m_b·r_b + m_p·l)·g,
    gp = m_p·r_p·g. [kg m², N m]"""

    m11_0: float
    m12_0: float
    m22: float
    h: float
    gb: float
    gp: float


def constants_type(name: str, *groups, doc: str = ""):
    """A named tuple of floats whose fields are the groups' names, in order (a kernels' constants)."""
    fields = [field for group in groups for field in group]
    cls = NamedTuple(name, [(field, float) for field in fields])
    cls.__doc__ = doc
    return cls


#: ``AcrobotConstants`` and the limits of Sec. 3.6, theta_b_lim and theta_p_lim [rad]
PlantConstants = constants_type("PlantConstants", AcrobotConstants._fields, ("theta_b_lim", "theta_p_lim"),
                                doc="The Acrobot's constants (AcrobotConstants) and its limits θb_lim, θp_lim [rad].")


# ----- Acrobot, plant.dynamics -------------------------------------------------------------
@kernel
def mass_terms(P, theta_p):
    """(m11, m12, m22) of M(θ), Eq. 3.11. [kg m²]"""
    c = math.cos(theta_p)
    return P.m11_0 + 2.0 * P.h * c, P.m12_0 + P.h * c, P.m22


@kernel
def bias_forces(P, x):
    """(n1, n2) = C(θ,θ̇)θ̇ + G(θ), Eq. 3.9b-c. [N m]"""
    hs = P.h * math.sin(x[1])
    s_bp = math.sin(x[0] + x[1])
    n1 = -hs * (2.0 * x[2] * x[3] + x[3] * x[3]) - P.gb * math.sin(x[0]) - P.gp * s_bp
    n2 = hs * x[2] * x[2] - P.gp * s_bp
    return n1, n2


@kernel
def accelerations(P, x, tau, tau_d):
    """Free accelerations (θ̈b, θ̈p) = M⁻¹([τd, τ] − Cθ̇ − G), Eq. 3.10 with Eq. 4.34's τd. [rad/s²]"""
    m11, m12, m22 = mass_terms(P, x[1])
    n1, n2 = bias_forces(P, x)
    f1 = tau_d - n1
    f2 = tau - n2
    det = m11 * m22 - m12 * m12
    return (m22 * f1 - m12 * f2) / det, (m11 * f2 - m12 * f1) / det


@kernel
def kinetic_energy(P, x):
    """T = ½ θ̇ᵀ M(θ) θ̇, Eq. 3.4 (Eq. 3.3a when I_b = I_p = 0). [J]"""
    m11, m12, m22 = mass_terms(P, x[1])
    wb, wp = x[2], x[3]
    return 0.5 * m11 * wb * wb + m12 * wb * wp + 0.5 * m22 * wp * wp


@kernel
def potential_energy(P, x):
    """U, Eq. 3.3b. [J]"""
    return P.gb * math.cos(x[0]) + P.gp * math.cos(x[0] + x[1])


@kernel
def energy(P, x):
    """E = T + U, Eq. 3.2-3.4 and 4.1 (with θ̇b squared, docs/errata.md). [J]"""
    return kinetic_energy(P, x) + potential_energy(P, x)


@kernel
def upright_energy(P):
    """The energy at the upright rest, Eq. 4.1."""
    return P.gb + P.gp


@kernel
def pfl_torque(P, x, u):
    """The torque that makes θ̈p = u with the bicycle free: τ = m̄22·u + c̄2 + ḡ2, Eq. 4.29-4.31 (τd assumed 0).
    [N m]"""
    m11, m12, m22 = mass_terms(P, x[1])
    n1, n2 = bias_forces(P, x)
    ratio = m12 / m11
    return (m22 - m12 * ratio) * u + n2 - ratio * n1


# ----- limit laws, plant.limits ------------------------------------------------------------
@kernel
def limit_accelerations(P, lm, x, tau, tau_d, at_b, at_p):
    """(θ̈b, θ̈p) [rad/s²] with the links at_b, at_p (−1/0/+1) held on their limits, limit model ``lm``.

    thesis: a held link's acceleration is grounded, the other keeps the free dynamics, actuator torque into
    the pendulum's limit is blocked (Fig. 3.5). contact: the stop's reaction is solved for, so that the
    resting link's acceleration is exactly zero (plant.limits).
    """
    if lm == THESIS:
        if at_p * tau > 0.0:
            tau = 0.0
        ab, ap = accelerations(P, x, tau, tau_d)
        return (0.0 if at_b else ab), (0.0 if at_p else ap)
    if at_b and at_p:
        return 0.0, 0.0
    m11, _, m22 = mass_terms(P, x[1])
    n1, n2 = bias_forces(P, x)
    if at_b:
        return 0.0, (tau - n2) / m22
    if at_p:
        return (tau_d - n1) / m11, 0.0
    return accelerations(P, x, tau, tau_d)


@kernel
def release(P, lm, x, tau, tau_d, at_b, at_p):
    """The links still held (at_b, at_p) at the start of a sub-step.

    thesis: a link whose free acceleration, with the torque acting, points away leaves its limit (Sec. 3.6).
    contact: the active set of the two-contact complementarity problem: a stop stays active while its
    reaction pushes, a released link must not accelerate into its stop; the candidates are enumerated, most
    constrained first (M positive definite makes the consistent one unique).
    """
    if lm == THESIS:
        ab, ap = accelerations(P, x, tau, tau_d)
        if at_b and ab * at_b < 0.0:
            at_b = 0
        if at_p and ap * at_p < 0.0:
            at_p = 0
        return at_b, at_p
    if not at_b and not at_p:
        return 0, 0
    m11, m12, m22 = mass_terms(P, x[1])
    n1, n2 = bias_forces(P, x)
    f1, f2 = tau_d - n1, tau - n2
    for k in range(4):
        cb = at_b if k < 2 else 0
        cp = at_p if k % 2 == 0 else 0
        ab, ap = limit_accelerations(P, lm, x, tau, tau_d, cb, cp)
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


@kernel
def _project(m11, m12, m22, wb, wp, lock_b, lock_p):
    if lock_b and lock_p:
        return 0.0, 0.0
    if lock_b:
        return 0.0, wp + (m12 / m22) * wb
    if lock_p:
        return wb + (m12 / m11) * wp, 0.0
    return wb, wp


@kernel
def impact(P, lm, x, hit_b, hit_p, at_b, at_p):
    """The rates (θ̇b, θ̇p) [rad/s] after the links ``hit_b``, ``hit_p`` (−1/0/+1) reach their limits, the links
    at_b, at_p resting on theirs.

    thesis: the link that reaches its limit stops, the other keeps its speed (Fig. 3.5). contact: a plastic
    impact, q̇⁺ = (I − M⁻¹Jᵀ(JM⁻¹Jᵀ)⁻¹J) q̇⁻; a resting stop joins it only if its impulse pushes, and a
    resting link the impact would lift off slower than V_REST stays on its stop.
    """
    if lm == THESIS:
        return (0.0 if (hit_b or at_b) else x[2]), (0.0 if (hit_p or at_p) else x[3])
    m11, m12, m22 = mass_terms(P, x[1])
    wb, wp = x[2], x[3]
    rest_b = 0 if hit_b else at_b
    rest_p = 0 if hit_p else at_p
    for k in range(4):
        use_b = rest_b != 0 if k < 2 else False
        use_p = rest_p != 0 if k % 2 == 0 else False
        lock_b, lock_p = hit_b != 0 or use_b, hit_p != 0 or use_p
        wb_new, wp_new = _project(m11, m12, m22, wb, wp, lock_b, lock_p)
        imp_b = m11 * (wb_new - wb) + m12 * (wp_new - wp)
        imp_p = m12 * (wb_new - wb) + m22 * (wp_new - wp)
        ok = True
        if rest_b and use_b and imp_b * rest_b > 0.0:
            ok = False
        if rest_b and not use_b and (wb_new * rest_b > 0.0 or abs(wb_new) < V_REST):
            ok = False
        if rest_p and use_p and imp_p * rest_p > 0.0:
            ok = False
        if rest_p and not use_p and (wp_new * rest_p > 0.0 or abs(wp_new) < V_REST):
            ok = False
        if ok:
            return wb_new, wp_new
    return _project(m11, m12, m22, wb, wp, True, True)


# ----- integration with located limit crossings (BicyclePlant, plant.simulator) -----------
@kernel
def derivative(P, lm, x, tau, tau_d, at_b, at_p):
    """ẋ = (θ̇b, θ̇p, θ̈b, θ̈p) of Eq. 3.18 with the held links' constraints (a held link does not move)."""
    if lm != NONE and (at_b or at_p):
        ab, ap = limit_accelerations(P, lm, x, tau, tau_d, at_b, at_p)
        return (0.0 if at_b else x[2]), (0.0 if at_p else x[3]), ab, ap
    ab, ap = accelerations(P, x, tau, tau_d)
    return x[2], x[3], ab, ap


@kernel
def rk4(P, lm, x, h, tau, tau_d, at_b, at_p, k1):
    """One classical RK4 step of length h [s] from x with τ, τd held and the held links fixed, k1 = ẋ(x) given."""
    hh = 0.5 * h
    x0, x1, x2, x3 = x
    k2 = derivative(P, lm, (x0 + hh * k1[0], x1 + hh * k1[1], x2 + hh * k1[2], x3 + hh * k1[3]), tau, tau_d,
                    at_b, at_p)
    k3 = derivative(P, lm, (x0 + hh * k2[0], x1 + hh * k2[1], x2 + hh * k2[2], x3 + hh * k2[3]), tau, tau_d,
                    at_b, at_p)
    k4 = derivative(P, lm, (x0 + h * k3[0], x1 + h * k3[1], x2 + h * k3[2], x3 + h * k3[3]), tau, tau_d,
                    at_b, at_p)
    h6 = h / 6.0
    return (x0 + h6 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
            x1 + h6 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
            x2 + h6 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
            x3 + h6 * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]))


@kernel
def _g(a, b, c, d, side, t):
    return side * (((a * t + b) * t + c) * t + d)


@kernel
def hermite_crossing(p0, d0, p1, d1, level, side):
    """Smallest t in [0, 1] at which the cubic Hermite p(t) (p(0)=p0, p'(0)=d0, p(1)=p1, p'(1)=d1)
    reaches ``level`` from inside (side·(p − level) < 0 before), or NaN if it stays inside.

    Between consecutive critical points the cubic is monotonic, so the first sign change of
    g = side·(p − level) on the ordered points {0, critical points, 1} brackets the crossing
    (60 bisections). A path that starts on the level and does not come inside first gives t = 0.
    """
    a = 2.0 * p0 + d0 - 2.0 * p1 + d1
    b = -3.0 * p0 - 2.0 * d0 + 3.0 * p1 - d1
    c = d0
    d = p0 - level
    points, n = _monotonic_pieces(a, b, c)
    values = (_g(a, b, c, d, side, points[0]), _g(a, b, c, d, side, points[1]), _g(a, b, c, d, side, points[2]),
              _g(a, b, c, d, side, points[3]))
    if values[0] > 0.0:
        return 0.0
    inside = -1
    for k in range(n):
        if values[k] < 0.0:
            inside = k
            break
    if inside < 0:
        for k in range(n):
            if values[k] > 0.0:
                return 0.0
        return math.nan
    for k in range(inside):
        if values[k] > 0.0:
            return 0.0
    out = -1
    for k in range(inside + 1, n):
        if values[k] >= 0.0:
            out = k
            break
    if out < 0:
        return math.nan
    return _bisect(a, b, c, d, side, points[out - 1], points[out])


@kernel
def _monotonic_pieces(a, b, c):
    """The ordered points {0, critical points in (0, 1), 1} of the cubic a·t³ + b·t² + c·t + d, between which
    it is monotonic: the real roots of 3a·t² + 2b·t + c (the stable quadratic formula). Returns the points,
    padded with 1.0 to four, and how many there are (2 to 4)."""
    r1 = r2 = math.nan
    if a != 0.0:
        disc = b * b - 3.0 * a * c
        if disc >= 0.0:
            q = -(b + math.copysign(math.sqrt(disc), b))
            if q != 0.0:
                r1, r2 = q / (3.0 * a), c / q
            else:
                r1 = 0.0
    elif b != 0.0:
        r1 = -c / (2.0 * b)
    if not 0.0 < r1 < 1.0:
        r1 = math.nan
    if not 0.0 < r2 < 1.0:
        r2 = math.nan
    if math.isnan(r1):
        r1, r2 = r2, math.nan
    if not math.isnan(r2) and r2 < r1:
        r1, r2 = r2, r1
    if math.isnan(r1):
        return (0.0, 1.0, 1.0, 1.0), 2
    if math.isnan(r2):
        return (0.0, r1, 1.0, 1.0), 3
    return (0.0, r1, r2, 1.0), 4


@kernel
def _bisect(a, b, c, d, side, lo, hi):
    """The crossing of g = side·(p − level) in [lo, hi], where g < 0 at lo and g ≥ 0 at hi: 60 bisections,
    the upper end returned."""
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if _g(a, b, c, d, side, mid) >= 0.0:
            hi = mid
        else:
            lo = mid
    return hi


@kernel
def first_crossing(P, lm, x0, f0, x1, T, tau, tau_d, at_b, at_p):
    """(status, s, link, side) of the earliest crossing in [0, T]; link −1 for none."""
    best_s, best_j, best_side = math.inf, -1, 0
    have_f1 = False
    f1 = f0
    for j in range(2):
        if (at_b if j == 0 else at_p) != 0:
            continue
        lim = P.theta_b_lim if j == 0 else P.theta_p_lim
        p0, p1 = x0[j], x1[j]
        margin = (abs(x0[j + 2]) + abs(x1[j + 2])) * T
        if abs(p1) < lim - margin and abs(p0) < lim - margin:
            continue
        if not math.isfinite(x1[0] + x1[1] + x1[2] + x1[3]):
            return NONFINITE, 0.0, -1, 0
        if not have_f1:
            f1 = derivative(P, lm, x1, tau, tau_d, at_b, at_p)
            have_f1 = True
        for side in (1, -1):
            t = hermite_crossing(p0, f0[j] * T, p1, f1[j] * T, side * lim, side)
            if not math.isnan(t) and (best_j < 0 or t * T < best_s):
                best_s, best_j, best_side = t * T, j, side
    return OK, best_s, best_j, best_side


@kernel
def substep_limited(P, lm, x, at_b, at_p, dt, tau, tau_d):
    """One RK4 sub-step of dt [s] with the limits: releases decided at its start, a free link that reaches its
    limit located on the sub-step's cubic Hermite interpolant, integrated to that instant, put on the limit,
    the impact law applied, and the rest of the sub-step integrated in the new mode (at most
    MAX_EVENTS_PER_SUBSTEP events). Returns (status, x, at_b, at_p)."""
    remaining = dt
    may_release = True
    for _ in range(MAX_EVENTS_PER_SUBSTEP):
        held_b, held_p = at_b, at_p
        if may_release and (held_b or held_p):
            at_b, at_p = release(P, lm, x, tau, tau_d, held_b, held_p)
        x0 = x
        f0 = derivative(P, lm, x0, tau, tau_d, at_b, at_p)
        x1 = rk4(P, lm, x0, remaining, tau, tau_d, at_b, at_p, f0)
        status, s, j, side = first_crossing(P, lm, x0, f0, x1, remaining, tau, tau_d, at_b, at_p)
        if status != OK:
            return status, x, at_b, at_p
        if j < 0:
            return OK, x1, at_b, at_p
        if s == 0.0 and (held_b if j == 0 else held_p) == side:
            at_b, at_p = held_b, held_p
            may_release = False
            continue
        xc = rk4(P, lm, x0, s, tau, tau_d, at_b, at_p, f0) if s > 0.0 else x0
        if j == 0:
            xc = (side * P.theta_b_lim, xc[1], xc[2], xc[3])
            wb, wp = impact(P, lm, xc, side, 0, at_b, at_p)
            x = (xc[0], xc[1], wb, wp)
            at_b = side
            if at_p and x[3] != 0.0:
                at_p = 0
        else:
            xc = (xc[0], side * P.theta_p_lim, xc[2], xc[3])
            wb, wp = impact(P, lm, xc, 0, side, at_b, at_p)
            x = (xc[0], xc[1], wb, wp)
            at_p = side
            if at_b and x[2] != 0.0:
                at_b = 0
        remaining -= s
        if remaining <= dt * 1e-12:
            return OK, x, at_b, at_p
    return EVENTS, x, at_b, at_p


@kernel
def step(P, lm, x, at_b, at_p, n_sub, dt, tau, tau_d):
    """n_sub RK4 sub-steps of dt [s] with τ, τd [N m] held (``BicyclePlant.step``). Returns (status, x, at_b,
    at_p)."""
    for _ in range(n_sub):
        if lm != NONE:
            status, x, at_b, at_p = substep_limited(P, lm, x, at_b, at_p, dt, tau, tau_d)
            if status != OK:
                return status, x, at_b, at_p
        else:
            x = rk4(P, lm, x, dt, tau, tau_d, 0, 0, derivative(P, lm, x, tau, tau_d, 0, 0))
    return OK, x, at_b, at_p
