"""The converter, DC motor and current controller as numba-compiled functions, for the batch engine.

``DCMotorDrive``'s sampling, current limit and exact converter-armature step, operation for
operation, for a drive stepped at a fixed h = m·T_s or T_s/m (the direct simulation's case).
A drive is a float vector (``constants``); its state the tuple (phase, v, i, x, v_cmd, i_ref,
omega_m): phase counts the steps since the last current-loop sample when h = T_s/m.
"""

from __future__ import annotations

import numpy as np

from plant.batch import inline, jit

from .drive import DCMotorDrive

(R, R_A, PHI_M, K, K_P, K_I, I_MAX, V_BATT, CURRENT_MODE, FF, BAND_GAIN, A_VV, B_V, A_IV, A_II, B_I, C_I,
 SAMPLES, PHASES) = range(19)
N_CONSTANTS = 19


def constants(drive: DCMotorDrive, h: float) -> np.ndarray:
    """The constants vector of a drive stepped at h (ValueError if h is neither m·T_s nor T_s/m)."""
    samples, phases = drive.step_ratio(h)
    return np.array([drive._R, drive._R_a, drive._phi_m, drive._k, drive._K_p, drive._K_i, drive._I_max,
                     drive._V_batt, float(drive._current_mode), drive._ff, drive._band_gain,
                     *drive._transition(1, phases), float(samples), float(phases)])


def initial_state(drive: DCMotorDrive) -> tuple:
    """The drive's state as the tuple the compiled ``step`` takes and returns."""
    return (0, drive._v, drive._i, drive._x, drive._v_cmd, drive._i_ref, drive._omega_m)


@inline
def torque(D, state):
    """R·(φm·i_a − k·ω_m), Eq. 2.3 and 2.6. [N m]"""
    return D[R] * (D[PHI_M] * state[2] - D[K] * state[6])


@jit
def step(D, state, tau_ref, omega_p):
    """DCMotorDrive.step over h with τ_ref and ω_p held. Returns the new state."""
    phase, v, i, x, v_cmd, _, _ = state
    w_m = D[R] * omega_p
    i_ref = tau_ref / (D[R] * D[PHI_M])
    i_ref = min(max(i_ref, -D[I_MAX]), D[I_MAX])
    e = D[PHI_M] * w_m
    phases = int(D[PHASES])
    for _ in range(int(D[SAMPLES])):
        if phase == 0:
            ff = D[FF] * e
            if D[CURRENT_MODE]:
                err = i_ref - i
                u = D[K_P] * err + x + ff
            else:
                u = D[R_A] * i_ref + ff
            hi = e + D[R_A] * D[I_MAX]
            lo = e - D[R_A] * D[I_MAX]
            u_sat = min(max(u, lo + (lo - v) * D[BAND_GAIN]), hi + (hi - v) * D[BAND_GAIN])
            u_sat = min(max(u_sat, -D[V_BATT]), D[V_BATT])
            if D[CURRENT_MODE]:
                x += D[K_I] * err + (u_sat - u)
            v_cmd = u_sat
        v, i = D[A_VV] * v + D[B_V] * v_cmd, D[A_IV] * v + D[A_II] * i + D[B_I] * v_cmd + D[C_I] * e
        phase += 1
        if phase == phases:
            phase = 0
    return phase, v, i, x, v_cmd, i_ref, w_m
