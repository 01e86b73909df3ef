"""LQR balance controllers (thesis Sec. 4.1.3 and 4.3.1), designed with scipy's Riccati solvers.

scipy rather than python-control, so that the Supervisor FMU designs its gains at
initialisation in any host that has numpy and scipy; the tests check that python-control's
``lqr`` and ``dlqr`` (on ``c2d``) give the same K.
"""

from __future__ import annotations

import numpy as np

from plant import Acrobot, linearize_pfl, linearize_upright


def design_lqr(A: np.ndarray, B: np.ndarray, q: float, r: float,
               sample_period: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Gain K (1×4) and closed-loop poles of u = −Kx for Q = q·I, R = r.

    Continuous (``sample_period`` None): K = R⁻¹BᵀP, P the solution of the algebraic Riccati
    equation (Eq. 4.12-4.15); poles in s. Sampled: the same weights on the zero-order-hold model
    x[n+1] = A_d x[n] + B_d u[n] at ``sample_period``, K = (R + B_dᵀPB_d)⁻¹B_dᵀPA_d with P the
    solution of the discrete Riccati equation (scipy's ``cont2discrete`` and ``solve_discrete_are``; the
    tests hold both designs to python-control's ``lqr`` and ``dlqr``); poles in z.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        State matrix of ẋ = Ax + Bu.
    B : ndarray, shape (n, m)
        Input matrix.
    q : float
        State weight, Q = q·I.
    r : float
        Input weight, R = r·I.
    sample_period : float, optional
        The controller's sample period [s] for the sampled-loop design; None for the continuous one.

    Returns
    -------
    K : ndarray, shape (m, n)
        The gain of u = −Kx.
    poles : ndarray, shape (n,)
        Eigenvalues of the closed loop: in s (continuous) or z (sampled).
    """
    from scipy.linalg import solve_continuous_are, solve_discrete_are
    from scipy.signal import cont2discrete

    Q, R = q * np.eye(A.shape[0]), r * np.eye(B.shape[1])
    if sample_period is None:
        P = solve_continuous_are(A, B, Q, R)
        K = np.linalg.solve(R, B.T @ P)
        return K, np.linalg.eigvals(A - B @ K)
    Ad, Bd, *_ = cont2discrete((A, B, np.eye(A.shape[0]), np.zeros_like(B)), sample_period, method="zoh")
    P = solve_discrete_are(Ad, Bd, Q, R)
    K = np.linalg.solve(R + Bd.T @ P @ Bd, Bd.T @ P @ Ad)
    return K, np.linalg.eigvals(Ad - Bd @ K)


def upright_lqr(model: Acrobot, q: float = 0.1, r: float = 1.0,
                sample_period: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """LQR on the torque-input linearisation Eq. 3.28 (Eq. 4.14-4.17), continuous or for the sampled loop.

    Parameters
    ----------
    model : plant.Acrobot
        The plant model the gain is designed on.
    q, r : float
        Weights Q = q·I and R = r (Eq. 4.14: q = 0.1, r = 1).
    sample_period : float, optional
        Sample period [s] for the sampled-loop design (``design_lqr``); None: continuous.

    Returns
    -------
    K : ndarray, shape (1, 4)
        τ = −K·(θb, θp, θ̇b, θ̇p) [N m/rad, N m s/rad] (Eq. 4.16).
    poles : ndarray, shape (4,)
        Closed-loop poles (Eq. 4.17).
    """
    A, B = linearize_upright(model)
    return design_lqr(A, B, q, r, sample_period)


def pfl_lqr(model: Acrobot, q: float = 1000.0, r: float = 1.0,
            sample_period: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """LQR on the PFL linearisation Eq. 3.32, input u = θ̈p (Eq. 4.39-4.42), continuous or for the
    sampled loop.

    Parameters
    ----------
    model : plant.Acrobot
        The plant model the gain is designed on.
    q, r : float
        Weights Q = q·I and R = r (Eq. 4.39: q = 1000, r = 1).
    sample_period : float, optional
        Sample period [s] for the sampled-loop design (``design_lqr``); None: continuous.

    Returns
    -------
    K : ndarray, shape (1, 4)
        u = θ̈p = −K·x [1/s², 1/s] (Eq. 4.40, ten times the printed Eq. 4.40b, docs/errata.md).
    poles : ndarray, shape (4,)
        Closed-loop poles (Eq. 4.42).
    """
    A, B = linearize_pfl(model)
    return design_lqr(A, B, q, r, sample_period)
