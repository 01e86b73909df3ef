"""Linearisations about the upright equilibrium x* = 0, u* = 0 (thesis Sec. 3.9)."""

from __future__ import annotations

import numpy as np

from . import kernels
from .dynamics import Acrobot


def linearize_upright(model: Acrobot) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of ẋ = Ax + Bτ, Eq. 3.26-3.27: A = [[0, I], [−M⁻¹∂G/∂θ, 0]], B = [0; M⁻¹F].

    Eq. 3.28a prints A(4,2) with the wrong sign; this is the derived value (docs/errata.md).
    """
    return linearize_constants(model.constants)


def linearize_constants(P) -> tuple[np.ndarray, np.ndarray]:
    """``linearize_upright`` for the constants P (``AcrobotConstants``), e.g. an identified model's."""
    m11, m12, m22 = kernels.mass_terms(P, 0.0)
    M_inv = np.linalg.inv(np.array([[m11, m12], [m12, m22]]))
    A = np.zeros((4, 4))
    A[0:2, 2:4] = np.eye(2)
    A[2:4, 0:2] = M_inv @ np.array([[P.gb + P.gp, P.gp], [P.gp, P.gp]])   # −M⁻¹∂G/∂θ at θ = 0
    B = np.zeros((4, 1))
    B[2:4, 0] = M_inv @ np.array([0.0, 1.0])
    return A, B


def linearize_pfl(model: Acrobot) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the partially feedback linearised system, ẋ = Ax + Bu with u = θ̈p, Eq. 3.30-3.32.

    Row 3 is the Jacobian of Eq. 3.22c at the origin: ∂f3/∂θ = −m11⁻¹ ∂g1/∂θ, ∂f3/∂u = −m12/m11.
    """
    m11, m12, _ = model.mass_terms(0.0)
    dG = model.gravity_jacobian(0.0, 0.0)
    A = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1.0
    A[2, 0:2] = -dG[0] / m11
    B = np.array([[0.0], [0.0], [-m12 / m11], [1.0]])
    return A, B


def numerical_jacobian(f, x0, u0: float, eps: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """Central-difference (∂f/∂x, ∂f/∂u) of f(x, u) -> 4 derivatives at (x0, u0).

    Parameters
    ----------
    f : callable
        f(x, u) → the four derivatives.
    x0 : sequence of float
        The state to linearise at.
    u0 : float
        The input there.
    eps : float
        The difference step.

    Returns
    -------
    A : ndarray, shape (4, 4)
    B : ndarray, shape (4, 1)
    """
    x0 = np.asarray(x0, dtype=float)
    A = np.zeros((4, 4))
    for j in range(4):
        dx = np.zeros(4)
        dx[j] = eps
        A[:, j] = (np.array(f(x0 + dx, u0)) - np.array(f(x0 - dx, u0))) / (2 * eps)
    B = ((np.array(f(x0, u0 + eps)) - np.array(f(x0, u0 - eps))) / (2 * eps)).reshape(4, 1)
    return A, B
