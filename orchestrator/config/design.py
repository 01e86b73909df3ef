"""The LQR designs a scenario's controller balances with: gains and closed-loop poles (``acrobike show``,
the run's NAME.json)."""

from __future__ import annotations

from typing import Any

import numpy as np

from controller.lqr import design_lqr
from plant import Acrobot, linearize_pfl, linearize_upright

from .scenario import Scenario

#: design -> (linearisation, gain field, Q weight field, R weight field): Eq. 4.14-4.17 and Eq. 4.39-4.42
DESIGNS = {"lqr": (linearize_upright, "K", "lqr_q", "lqr_r"),
           "pfl_lqr": (linearize_pfl, "K_pfl", "pfl_lqr_q", "pfl_lqr_r")}


def closed_loop_poles(A: np.ndarray, B: np.ndarray, K: np.ndarray, sample_period: float | None) -> np.ndarray:
    """Eigenvalues of the loop u = −Kx on ẋ = Ax + Bu: in s, or in z on its zero-order hold at ``sample_period``.

    Parameters
    ----------
    A, B : ndarray
        The linearisation.
    K : ndarray, shape (1, 4)
        The gain.
    sample_period : float or None
        The sampled loop's period [s]; None: continuous.

    Returns
    -------
    ndarray
    """
    if sample_period is None:
        return np.linalg.eigvals(A - B @ K)
    from scipy.signal import cont2discrete

    Ad, Bd, *_ = cont2discrete((A, B, np.eye(A.shape[0]), np.zeros_like(B)), sample_period, method="zoh")
    return np.linalg.eigvals(Ad - Bd @ K)


def lqr_designs(scenario: Scenario) -> dict[str, dict[str, Any]]:
    """The LQR and PFL-LQR gains of the scenario's controller (designed on its model of the plant, or
    given) and their closed-loop poles.

    Parameters
    ----------
    scenario : Scenario
        Its controller's parameters and model of the plant give the designs.

    Returns
    -------
    dict
        ``lqr`` and ``pfl_lqr``: ``K`` (θb, θp, θ̇b, θ̇p), ``designed`` (false: the scenario gives it),
        ``poles`` as [real, imaginary] pairs sorted by real part, ``domain`` ``s`` (continuous design) or
        ``z`` (``lqr_discrete``: the loop sampled at ``sample_period``).
    """
    setup = scenario.to_setup()
    c = setup.controller
    model = Acrobot(setup.controller_model if setup.controller_model is not None else setup.plant)
    period = c.sample_period if c.lqr_discrete else None
    out = {}
    for name, (linearize, gain, q, r) in DESIGNS.items():
        A, B = linearize(model)
        given = getattr(c, gain)
        if given is None:
            K, poles = design_lqr(A, B, getattr(c, q), getattr(c, r), period)
        else:
            K = np.array([given], dtype=float)
            poles = closed_loop_poles(A, B, K, period)
        poles = sorted(poles, key=lambda p: (p.real, p.imag))
        out[name] = {"K": [float(k) for k in np.ravel(K)], "designed": given is None,
                     "poles": [[float(p.real), float(p.imag)] for p in poles], "domain": "s" if period is None else "z"}
    return out


def pole_text(pole: list[float]) -> str:
    """``-3.12`` or ``-3.12+4.5j``: one pole [real, imaginary] as text."""
    real, imag = pole
    return f"{real:.6g}" if imag == 0 else f"{real:.6g}{imag:+.6g}j"
