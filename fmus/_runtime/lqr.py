"""LQR design with scipy only (replaces controller/lqr.py inside Supervisor.fmu, which has no python-control)."""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_continuous_are

from ..plant import Acrobot, linearize_pfl, linearize_upright


def design_lqr(A: np.ndarray, B: np.ndarray, q: float, r: float) -> tuple[np.ndarray, np.ndarray]:
    """Gain K (1×4) and closed-loop poles of u = −Kx for Q = q·I, R = r: K = R⁻¹BᵀP."""
    R = r * np.eye(B.shape[1])
    P = solve_continuous_are(A, B, q * np.eye(A.shape[0]), R)
    K = np.linalg.solve(R, B.T @ P)
    return K, np.linalg.eigvals(A - B @ K)


def upright_lqr(model: Acrobot, q: float = 0.1, r: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    A, B = linearize_upright(model)
    return design_lqr(A, B, q, r)


def pfl_lqr(model: Acrobot, q: float = 1000.0, r: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    A, B = linearize_pfl(model)
    return design_lqr(A, B, q, r)
