"""The arithmetic of the converter, DC motor and current controller, once (thesis Sec. 2.5).

``DCMotorDrive`` (motor.drive) calls these kernels over any sequence of steps; the batch engine compiles
them (plant.kernel) and steps a drive at a fixed h = m·T_s or T_s/m with ``step``. A drive is a named
tuple of constants (``DriveConstants``, or a record with its fields); its state in ``step`` the tuple
(phase, v, i, x, v_cmd, i_ref, omega_m), phase counting the steps since the last current-loop sample
when h = T_s/m.
"""

from __future__ import annotations

from typing import NamedTuple

from plant.kernel import kernel


class DriveConstants(NamedTuple):
    """The drive's numbers as the kernels read them (motor.params.MotorParams)."""

    R: float
    """gear ratio [1]"""
    R_a: float
    """armature resistance [Ω]"""
    phi_m: float
    """flux constant [V s/rad = N m/A]"""
    k: float
    """viscous friction [N m s/rad]"""
    K_p: float
    """PI gain [V/A]"""
    K_i: float
    """PI integral gain per sample, K_p·T_s/T_i [V/A]"""
    I_max: float
    """current limit [A]"""
    V_batt: float
    """battery voltage [V]"""
    current_mode: float
    """1: current control (the PI), 0: voltage control (Eq. 2.19)"""
    ff: float
    """1: the feed-forward φm·ωm, 0: none"""
    band_gain: float
    """e^(−T_s/T_σ)/(1 − e^(−T_s/T_σ)), the current limit's band"""
    a_vv: float = 0.0
    """the batch engine's step: the transition over its h (motor.discretize), or 0"""
    b_v: float = 0.0
    a_iv: float = 0.0
    a_ii: float = 0.0
    b_i: float = 0.0
    c_i: float = 0.0
    samples: float = 0.0
    """the batch engine's step: current-loop samples in its h (m for h = m·T_s, 1 for h = T_s/m)"""
    phases: float = 0.0
    """the batch engine's step: steps in one sample period (1 for h = m·T_s, m for h = T_s/m)"""


@kernel
def torque(D, i_a, omega_m):
    """R·(φm·i_a − k·ω_m), the torque at the pendulum joint, Eq. 2.3 and 2.6. [N m]"""
    return D.R * (D.phi_m * i_a - D.k * omega_m)


@kernel
def current_reference(D, tau_ref):
    """i_ref = τ_ref/(R·φm) (Eq. 2.18 with Eq. 2.6), clipped to ±I_max. [A]"""
    i_ref = tau_ref / (D.R * D.phi_m)
    return min(max(i_ref, -D.I_max), D.I_max)


@kernel
def command(D, i_ref, i, x, v, e):
    """The controller's sample at n·T_s: (the held voltage command [V], the PI's integrator x).

    ``current``: PI on i_ref − i plus the feed-forward e = φm·ωm, anti-windup by back-calculation with
    tracking time T_s; ``voltage``: R_a·i_ref + e, Eq. 2.19. The command keeps the converter voltage v inside
    e ± R_a·I_max at the next sample (the current limit), then within ±V_batt.
    """
    ff = D.ff * e
    if D.current_mode:
        err = i_ref - i
        u = D.K_p * err + x + ff
    else:
        err = 0.0
        u = D.R_a * i_ref + ff
    hi = e + D.R_a * D.I_max
    lo = e - D.R_a * D.I_max
    u_sat = min(max(u, lo + (lo - v) * D.band_gain), hi + (hi - v) * D.band_gain)
    u_sat = min(max(u_sat, -D.V_batt), D.V_batt)
    if D.current_mode:
        x += D.K_i * err + (u_sat - u)
    return u_sat, x


@kernel
def advance(a_vv, b_v, a_iv, a_ii, b_i, c_i, v, i, v_cmd, e):
    """(v, i) after an interval with v_cmd and e held: the exact converter-armature transition (motor.discretize)."""
    return a_vv * v + b_v * v_cmd, a_iv * v + a_ii * i + b_i * v_cmd + c_i * e


@kernel
def step(D, state, tau_ref, omega_p):
    """One step of the batch engine's fixed h with τ_ref and ω_p held. Returns the new state."""
    phase, v, i, x, v_cmd, _, _ = state
    w_m = D.R * omega_p
    i_ref = current_reference(D, tau_ref)
    e = D.phi_m * w_m
    phases = int(D.phases)
    for _ in range(int(D.samples)):
        if phase == 0:
            v_cmd, x = command(D, i_ref, i, x, v, e)
        v, i = advance(D.a_vv, D.b_v, D.a_iv, D.a_ii, D.b_i, D.c_i, v, i, v_cmd, e)
        phase += 1
        if phase == phases:
            phase = 0
    return phase, v, i, x, v_cmd, i_ref, w_m
