"""Equations of motion of the bicycle Acrobot (thesis ch. 3).

State x = (θb, θp, ωb, ωp): bicycle tilt from upright, pendulum angle relative to the
frame (Sec. 3.2), and their rates. Inputs: actuator torque τ on the pendulum joint and
disturbance torque τd on the bicycle's ground joint (Eq. 4.34). Generalised forces are
[τd, τ], so Eq. 3.7 reads M(θ)θ̈ + C(θ, θ̇)θ̇ + G(θ) = [τd, τ].
"""

from __future__ import annotations

import math

import numpy as np

from . import kernels
from .kernels import AcrobotConstants
from .params import PlantParams

__all__ = ["Acrobot", "AcrobotConstants"]


class Acrobot:
    """The Acrobot model of one parameter set, with its constants computed once.

    The scalar methods (``accelerations``, ``energy``) are the hot path of the integrator;
    the matrix methods serve linearisation, controllers and tests.
    """

    __slots__ = ("params", "constants")

    def __init__(self, params: PlantParams | None = None) -> None:
        p = params if params is not None else PlantParams()
        self.params = p
        J, R = p.J_rotor, p.gear_ratio
        #: the model's constants (Eq. 3.9c, 3.11), as the kernels take them: M(θ) of Eq. 3.11 = constant part
        #: + 2h·cosθp (m11) and h·cosθp (m12), plus the rotor
        self.constants = AcrobotConstants(
            m11_0=p.I_b + p.I_p + p.m_b * p.r_b**2 + p.m_p * p.l**2 + p.m_p * p.r_p**2 + J,
            m12_0=p.I_p + p.m_p * p.r_p**2 + J * R,
            m22=p.I_p + p.m_p * p.r_p**2 + J * R * R,
            h=p.m_p * p.r_p * p.l,
            gb=(p.m_b * p.r_b + p.m_p * p.l) * p.g,
            gp=p.m_p * p.r_p * p.g,
        )

    # ----- matrix form, Eq. 3.8-3.11 -------------------------------------------------
    def mass_matrix(self, theta_p: float) -> np.ndarray:
        """Inertia matrix M(θ), Eq. 3.11 (Eq. 3.9a when I_b = I_p = 0). [kg m²]"""
        m11, m12, m22 = self.mass_terms(theta_p)
        return np.array([[m11, m12], [m12, m22]])

    def mass_terms(self, theta_p: float) -> tuple[float, float, float]:
        """(m11, m12, m22) of Eq. 3.11. [kg m²]"""
        return kernels.mass_terms(self.constants, theta_p)

    def gravity_jacobian(self, theta_b: float, theta_p: float) -> np.ndarray:
        """∂G/∂θ, Eq. 3.27c at θ = 0. [N m/rad]

        Parameters
        ----------
        theta_b, theta_p : float
            Angles [rad].

        Returns
        -------
        ndarray, shape (2, 2)
        """
        gb, gp = self.constants.gb, self.constants.gp
        c_bp = math.cos(theta_b + theta_p)
        return np.array([[-gb * math.cos(theta_b) - gp * c_bp, -gp * c_bp], [-gp * c_bp, -gp * c_bp]])

    def bias_forces(self, x) -> tuple[float, float]:
        """(C(θ,θ̇)θ̇ + G(θ)) as two scalars, Eq. 3.9b-c. [N m]"""
        return kernels.bias_forces(self.constants, x)

    def accelerations(self, x, tau: float, tau_d: float = 0.0) -> tuple[float, float]:
        """Free accelerations (θ̈b, θ̈p) = M⁻¹([τd, τ] − Cθ̇ − G), Eq. 3.10 with Eq. 4.34's τd. [rad/s²]

        Parameters
        ----------
        x : sequence of float
            (θb, θp, θ̇b, θ̇p) [rad, rad/s].
        tau : float
            Actuator torque on the pendulum joint [N m].
        tau_d : float
            Disturbance torque on the bicycle joint [N m].

        Returns
        -------
        tuple of float
            (θ̈b, θ̈p) [rad/s²].
        """
        return kernels.accelerations(self.constants, x, tau, tau_d)

    def derivative(self, x, tau: float, tau_d: float = 0.0) -> tuple[float, float, float, float]:
        """ẋ = f(x, τ), Eq. 3.18.

        Parameters
        ----------
        x : sequence of float
            (θb, θp, θ̇b, θ̇p) [rad, rad/s].
        tau, tau_d : float
            As in ``accelerations`` [N m].

        Returns
        -------
        tuple of float
            (θ̇b, θ̇p, θ̈b, θ̈p).
        """
        ab, ap = self.accelerations(x, tau, tau_d)
        return x[2], x[3], ab, ap

    # ----- energy, Eq. 3.2-3.4 and 4.1 ----------------------------------------------
    def kinetic_energy(self, x) -> float:
        """T = ½ θ̇ᵀ M(θ) θ̇, Eq. 3.4 (Eq. 3.3a when I_b = I_p = 0). [J]"""
        return kernels.kinetic_energy(self.constants, x)

    def potential_energy(self, x) -> float:
        """U, Eq. 3.3b. [J]"""
        return kernels.potential_energy(self.constants, x)

    def energy(self, x) -> float:
        """E = T + U, Eq. 4.1 (with θ̇b squared, see docs/errata.md). [J]"""
        return kernels.energy(self.constants, x)

    @property
    def upright_energy(self) -> float:
        """E0 = U at θ = 0, the energy of the upright equilibrium (Sec. 4.1.2). [J]"""
        return kernels.upright_energy(self.constants)

    # ----- expanded differential equations, Eq. 3.19-3.20 and 4.34 -------------------
    def j_tot(self, theta_p: float) -> float:
        """J_tot = m_b r_b² + m_p l² sin²θp = det M / (m_p r_p²), Eq. 3.19 (I_b = I_p = 0). [kg m²]"""
        p = self.params
        return p.m_b * p.r_b**2 + p.m_p * p.l**2 * math.sin(theta_p) ** 2

    def j_tot_listing(self, theta_p: float) -> float:
        """The listings' J_tot, ``mb*rb^2+mp*l*sin(x(2))^2``: Eq. 3.19 with m_p l in place of m_p l²
        (docs/errata.md item 5); the second term is in kg m, the listing adds it as kg m². [kg m²]"""
        p = self.params
        return p.m_b * p.r_b**2 + p.m_p * p.l * math.sin(theta_p) ** 2

    def torque_terms(self, x, tau: float, tau_d: float = 0.0) -> dict[str, float]:
        """The torque terms of Eq. 4.34 (T_bc … T_pd), from Eq. 3.20a/3.20b. [N m]

        J_tot·θ̈b = T_bc + T_bg + T_bτ + T_bd and J_tot·θ̈p = T_pc + T_pg + T_pτ + T_pd.
        Valid for the point-mass model of the thesis (I_b = I_p = J_rotor = 0).

        Parameters
        ----------
        x : sequence of float
            (θb, θp, θ̇b, θ̇p) [rad, rad/s].
        tau, tau_d : float
            As in ``accelerations`` [N m].

        Returns
        -------
        dict
            T_bc, T_bg, T_bτ, T_bd, T_pc, T_pg, T_pτ, T_pd by name [N m].
        """
        p = self.params
        theta_b, theta_p, wb, wp = x
        s, c = math.sin(theta_p), math.cos(theta_p)
        lr = p.l / p.r_p
        sum2 = (wb + wp) ** 2
        mass_ratio = p.m_b * p.r_b**2 / (p.m_p * p.r_p**2)
        gb_ratio = 1.0 + p.m_b * p.r_b / (p.m_p * p.l)
        s_bp = math.sin(theta_b + theta_p)
        k_bt = 1.0 + lr * c
        return {
            "T_bc": self.constants.h * s * (sum2 + lr * c * wb * wb),
            "T_bg": p.g * p.m_p * p.l * (gb_ratio * math.sin(theta_b) - c * s_bp),
            "T_btau": -k_bt * tau,
            "T_bd": tau_d,
            "T_pc": -self.constants.h * s * (sum2 + (mass_ratio + lr * lr) * wb * wb + lr * c * (wb * wb + sum2)),
            "T_pg": -p.g
            * p.m_p
            * p.l
            * (gb_ratio * k_bt * math.sin(theta_b) - (p.m_b * p.r_b**2 / (p.m_p * p.r_p * p.l) + lr + c) * s_bp),
            "T_ptau": self.k_ptau(theta_p) * tau,
            "T_pd": -k_bt * tau_d,
        }

    def k_ptau(self, theta_p: float) -> float:
        """K_pτ = 1 + m_b r_b²/(m_p r_p²) + (l/r_p)² + 2(l/r_p)cosθp, Eq. 3.20b / 4.34. [1]"""
        p = self.params
        lr = p.l / p.r_p
        return 1.0 + p.m_b * p.r_b**2 / (p.m_p * p.r_p**2) + lr * lr + 2.0 * lr * math.cos(theta_p)

    # ----- partial feedback linearisation, Eq. 3.21-3.22 and 4.27-4.33 ---------------
    def pfl_torque(self, x, u: float) -> float:
        """Torque that makes θ̈p = u: τ = m̄22·u + c̄2 + ḡ2, Eq. 4.29-4.31 (τd assumed 0). [N m]

        Parameters
        ----------
        x : sequence of float
            (θb, θp, θ̇b, θ̇p) [rad, rad/s].
        u : float
            The pendulum acceleration wanted [rad/s²].

        Returns
        -------
        float
        """
        return kernels.pfl_torque(self.constants, x, u)

    def pfl_torque_expanded(self, x, u: float) -> float:
        """The same torque in the thesis's expanded form, Eq. 3.21 / 4.33: (J_tot·u − T_pc − T_pg)/K_pτ.

        Valid for I_b = I_p = J_rotor = 0. [N m]

        Parameters
        ----------
        x : sequence of float
            (θb, θp, θ̇b, θ̇p) [rad, rad/s].
        u : float
            The pendulum acceleration wanted [rad/s²].

        Returns
        -------
        float
        """
        terms = self.torque_terms(x, 0.0)
        return (self.j_tot(x[1]) * u - terms["T_pc"] - terms["T_pg"]) / self.k_ptau(x[1])

    def pfl_torque_listing(self, x, u: float) -> float:
        """Eq. 3.21's torque with the listings' J_tot in place of Eq. 3.19's (T_pc and T_pg as Eq. 3.20b):
        ``pfl_torque`` + (J_listing − J_tot)·u/K_pτ. θ̈p is then not u. [N m]

        Parameters
        ----------
        x : sequence of float
            (θb, θp, θ̇b, θ̇p) [rad, rad/s].
        u : float
            The pendulum acceleration asked for [rad/s²].

        Returns
        -------
        float
        """
        return self.pfl_torque(x, u) + (self.j_tot_listing(x[1]) - self.j_tot(x[1])) * u / self.k_ptau(x[1])

    def pfl_bicycle_acceleration(self, x, u: float) -> float:
        """θ̈b of the PFL system, m11·θ̈b + c1 + g1 = −m12·u, Eq. 3.22c / 4.32a. [rad/s²]

        Parameters
        ----------
        x : sequence of float
            (θb, θp, θ̇b, θ̇p) [rad, rad/s].
        u : float
            The pendulum acceleration [rad/s²].

        Returns
        -------
        float
        """
        m11, m12, _ = self.mass_terms(x[1])
        n1, _ = self.bias_forces(x)
        return (-n1 - m12 * u) / m11

    def pfl_derivative(self, x, u: float) -> tuple[float, float, float, float]:
        """ẋ of the PFL system, Eq. 3.22.

        Parameters
        ----------
        x : sequence of float
            (θb, θp, θ̇b, θ̇p) [rad, rad/s].
        u : float
            The pendulum acceleration, the PFL system's input [rad/s²].

        Returns
        -------
        tuple of float
            (θ̇b, θ̇p, θ̈b, θ̈p).
        """
        return x[2], x[3], self.pfl_bicycle_acceleration(x, u), u
