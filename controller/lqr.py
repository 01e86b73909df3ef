"""LQR balance controllers (thesis Sec. 4.1.3 and 4.3.1), designed with scipy's Riccati solver.

scipy rather than python-control, so that the Supervisor FMU designs its gains at
initialisation in any host that has numpy and scipy; the tests check that python-control's
``lqr`` gives the same K.
"""

from __future__ import annotations

import numpy as np

from plant import Acrobot, linearize_pfl, linearize_upright


def design_lqr(A: np.ndarray, B: np.ndarray, q: float, r: float) -> tuple[np.ndarray, np.ndarray]:
    """Gain K (1×4) and closed-loop poles of u = −Kx for Q = q·I, R = r: K = R⁻¹BᵀP with P the
    solution of the algebraic Riccati equation (Eq. 4.12-4.15)."""
    from scipy.linalg import solve_continuous_are

    R = r * np.eye(B.shape[1])
    P = solve_continuous_are(A, B, q * np.eye(A.shape[0]), R)
    K = np.linalg.solve(R, B.T @ P)
    return K, np.linalg.eigvals(A - B @ K)


def upright_lqr(model: Acrobot, q: float = 0.1, r: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """LQR on the torque-input linearisation Eq. 3.28 (Eq. 4.14-4.17). Returns (K, poles)."""
    A, B = linearize_upright(model)
    return design_lqr(A, B, q, r)


def pfl_lqr(model: Acrobot, q: float = 1000.0, r: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """LQR on the PFL linearisation Eq. 3.32, input u = θ̈p (Eq. 4.39-4.42). Returns (K, poles)."""
    A, B = linearize_pfl(model)
    return design_lqr(A, B, q, r)
