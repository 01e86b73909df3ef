"""Exact discretisation of converter lag and armature circuit (thesis Eq. 2.4)."""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm


def converter_armature_transition(
    R_a: float, L_a: float, T_sigma: float, dt: float
) -> tuple[float, float, float, float, float, float]:
    """Coefficients of the exact step of the converter-armature system.

    The state (v, i) obeys, with command v_cmd and induced voltage e = phi_m*omega
    held constant,

        dv/dt = (v_cmd - v)/T_sigma                      (converter lag)
        L_a di/dt = v - R_a*i - e                        (Eq. 2.4)

    so that after dt, v(dt) = a_vv*v + b_v*v_cmd and
    i(dt) = a_iv*v + a_ii*i + b_i*v_cmd + c_i*e. The coefficients are the top
    rows of expm of the augmented matrix [[A, B], [0, 0]]*dt.

    Parameters
    ----------
    R_a : float
        Armature resistance [Ohm].
    L_a : float
        Armature inductance [H].
    T_sigma : float
        Converter lag [s].
    dt : float
        Interval length [s].

    Returns
    -------
    tuple of float
        (a_vv, b_v, a_iv, a_ii, b_i, c_i).
    """
    M = np.array(
        [
            [-1.0 / T_sigma, 0.0, 1.0 / T_sigma, 0.0],
            [1.0 / L_a, -R_a / L_a, 0.0, -1.0 / L_a],
            [0.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.0],
        ]
    )
    Phi = expm(M * dt)
    return (
        float(Phi[0, 0]),
        float(Phi[0, 2]),
        float(Phi[1, 0]),
        float(Phi[1, 1]),
        float(Phi[1, 2]),
        float(Phi[1, 3]),
    )
