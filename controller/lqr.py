"""LQR balance controllers designed with python-control (thesis Sec. 4.1.3 and 4.3.1)."""

from __future__ import annotations

import numpy as np

from plant import Acrobot, linearize_pfl, linearize_upright


def design_lqr(A: np.ndarray, B: np.ndarray, q: float, r: float) -> tuple[np.ndarray, np.ndarray]:
    """Gain K (1×4) and closed-loop poles of u = −Kx for Q = q·I, R = r: K = R⁻¹BᵀP (Eq. 4.12-4.15)."""
    import control  # only where gains are designed: the FMUs get theirs as parameters
    K, _, poles = control.lqr(A, B, q * np.eye(A.shape[0]), r * np.eye(B.shape[1]))
    return np.asarray(K), np.asarray(poles)


def upright_lqr(model: Acrobot, q: float = 0.1, r: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """LQR on the torque-input linearisation Eq. 3.28 (Eq. 4.14-4.17). Returns (K, poles)."""
    A, B = linearize_upright(model)
    return design_lqr(A, B, q, r)


def pfl_lqr(model: Acrobot, q: float = 1000.0, r: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """LQR on the PFL linearisation Eq. 3.32, input u = θ̈p (Eq. 4.39-4.42). Returns (K, poles)."""
    A, B = linearize_pfl(model)
    return design_lqr(A, B, q, r)
