"""Parameters of the pendulum DC motor drive (thesis Sec. 2.4-2.5, Table 2.2)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from plant.parameterset import ParameterSet
from plant.parameterset import parameter as _p

#: The drive's control modes and their Integer codes in DCMotorDrive.fmu.
CONTROL_MODES = {"current": 1, "voltage": 2}


@dataclass(frozen=True)
class MotorParams(ParameterSet):
    """Dunkermotoren GR 63x55 (24 V), gear, converter and current loop.

    ===================== ========= ===================================================
    field                 unit      source
    ===================== ========= ===================================================
    V_an                  V         Table 2.2, nominal voltage
    N_n                   1/min     Table 2.2, nominal speed
    tau_n                 N m       Table 2.2, nominal torque (27 Ncm)
    I_an                  A         Table 2.2, nominal current
    I_demag               A         Table 2.2, demagnetisation current
    N_0                   1/min     Table 2.2, no-load speed
    I_0                   A         Table 2.2, no-load current
    J_rotor               kg m^2    Table 2.2, rotor inertia (750 g cm^2)
    L_a                   H         Sec. 2.5.1, assumed 0.4 mH
    R                     -         Sec. 2.4, gear ratio (lossless, Eq. 2.5-2.6)
    V_batt                V         Sec. 2.5.3, battery (DC-link) voltage
    f_pwm                 Hz        modelling choice, see below
    T_s                   s         modelling choice, current-loop sample period
    I_max                 A         Sec. 2.5.3, current limit, default 3*I_an
    control_mode          -         Sec. 2.5.3, "current" (PI) or "voltage" (Eq. 2.19)
    feed_forward          -         Sec. 2.5.3, feed-forward of omega*phi_m
    reflect_rotor_inertia -         flag for the caller, see ``reflected_inertia``
    ===================== ========= ===================================================

    The thesis gives no converter data. The converter is modelled by its
    average output voltage behind a first-order lag T_sigma = 1/(2 f_pwm);
    f_pwm = 2 kHz (T_sigma = 0.25 ms) is our choice, picked so that the current
    loop reaches its reference in about 1 ms, as Fig. 2.8 shows.

    ``I_max=None`` stands for 3*I_an and is resolved at construction.
    Construction validates (see ``validate``); use ``from_dict`` and ``with_``
    to build instances from data, both reject unknown keys.
    """

    V_an: float = _p(24.0, "V", "nominal armature voltage", "Table 2.2", (1.0, 1e3))
    N_n: float = _p(3350.0, "1/min", "nominal speed", "Table 2.2", (1.0, 1e5))
    tau_n: float = _p(0.27, "N m", "nominal motor torque (27 Ncm)", "Table 2.2", (1e-4, 100.0))
    I_an: float = _p(4.9, "A", "nominal armature current", "Table 2.2", (1e-3, 1e3))
    I_demag: float = _p(33.0, "A", "demagnetisation current", "Table 2.2", (1e-3, 1e4))
    N_0: float = _p(3650.0, "1/min", "no-load speed", "Table 2.2", (1.0, 1e5))
    I_0: float = _p(0.4, "A", "no-load current", "Table 2.2", (1e-6, 100.0))
    J_rotor: float = _p(7.5e-5, "kg m^2", "rotor moment of inertia (750 g cm^2)", "Table 2.2", (1e-9, 1.0))
    L_a: float = _p(0.4e-3, "H", "armature inductance (assumed)", "Sec. 2.5.1", (1e-6, 1.0))
    R: float = _p(72.0, "-", "gear ratio omega_m/Omega_p, lossless gear", "Sec. 2.4, Eq. 2.5-2.6", (1e-3, 1e4))
    V_batt: float = _p(24.0, "V", "battery (DC-link) voltage", "Sec. 2.5.3", (1.0, 1e3))
    f_pwm: float = _p(2000.0, "Hz", "converter PWM frequency, sets T_sigma = 1/(2 f_pwm)", "modelling choice",
                      (10.0, 1e6))
    T_s: float = _p(1e-4, "s", "current-loop sample period", "modelling choice", (1e-6, 1e-2))
    I_max: float | None = _p(None, "A", "armature current limit, None means 3*I_an", "Sec. 2.5.3 (2-3 x I_an)",
                             (1e-3, 1e4))
    control_mode: str = _p("current", "-", "'current': PI current loop; 'voltage': open loop Eq. 2.19", "Sec. 2.5.3")
    feed_forward: bool = _p(True, "-", "feed-forward of the induced voltage omega*phi_m", "Sec. 2.5.3")
    reflect_rotor_inertia: bool = _p(False, "-", "tell the caller to add reflected_inertia to the plant",
                                     "Table 2.2, Eq. 2.6")

    KIND = "motor"

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if "min" in f.metadata and value is not None:  # the numbers
                try:
                    number = float(value)
                except (TypeError, ValueError):
                    raise ValueError(f"MotorParams.{f.name} must be a number, got {value!r}") from None
                if isinstance(value, bool):
                    raise ValueError(f"MotorParams.{f.name} must be a number, got {value!r}")
                object.__setattr__(self, f.name, number)
        if self.I_max is None:
            object.__setattr__(self, "I_max", 3.0 * self.I_an)
        self.validate()

    def validate(self) -> None:
        """Raise ValueError naming the first value outside its bounds or physically meaningless."""
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if "min" in f.metadata and not f.metadata["min"] <= value <= f.metadata["max"]:
                raise ValueError(f"MotorParams.{f.name} = {value!r} {f.metadata['unit']} is outside its bounds "
                                 f"[{f.metadata['min']!r}, {f.metadata['max']!r}]")
        if self.N_0 <= self.N_n:
            raise ValueError(f"MotorParams.N_0 = {self.N_0!r} must exceed N_n = {self.N_n!r}")
        if self.I_an <= self.I_0:
            raise ValueError(f"MotorParams.I_an = {self.I_an!r} must exceed I_0 = {self.I_0!r}")
        if self.I_max > self.I_demag:
            raise ValueError(
                f"MotorParams.I_max = {self.I_max!r} exceeds I_demag = {self.I_demag!r}"
            )
        if self.control_mode not in CONTROL_MODES:
            raise ValueError(
                f"MotorParams.control_mode = {self.control_mode!r}, expected one of {', '.join(CONTROL_MODES)}"
            )
        for name in ("feed_forward", "reflect_rotor_inertia"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"MotorParams.{name} must be a bool, got {getattr(self, name)!r}")
        R_a, phi_m = self._solve_Ra_phi()
        if not R_a > 0.0:
            raise ValueError(f"Table 2.2 data give a non-positive R_a = {R_a!r} Ohm (Eq. 2.13)")
        if not phi_m > 0.0:
            raise ValueError(f"Table 2.2 data give a non-positive phi_m = {phi_m!r} Vs (Eq. 2.13)")
        if self.k < 0.0:
            raise ValueError(f"Table 2.2 data give a negative loss coefficient k = {self.k!r} (Eq. 2.17)")

    # ------------------------------------------------------------------ derived values
    @property
    def omega_0(self) -> float:
        """No-load speed pi/30*N_0, Eq. 2.10. [rad/s]"""
        return math.pi / 30.0 * self.N_0

    @property
    def omega_n(self) -> float:
        """Nominal speed pi/30*N_n (below Eq. 2.13). [rad/s]"""
        return math.pi / 30.0 * self.N_n

    def _solve_Ra_phi(self) -> tuple[float, float]:
        """Solve Eq. 2.12a/b for (R_a, phi_m), Eq. 2.13."""
        A = np.array([[self.I_0, self.omega_0], [self.I_an, self.omega_n]])
        b = np.array([self.V_an, self.V_an])
        R_a, phi_m = np.linalg.solve(A, b)
        return float(R_a), float(phi_m)

    @property
    def R_a(self) -> float:
        """Armature resistance from Eq. 2.13. [Ohm]"""
        return self._solve_Ra_phi()[0]

    @property
    def phi_m(self) -> float:
        """Magnet flux from Eq. 2.13. [V s]"""
        return self._solve_Ra_phi()[1]

    @property
    def P_r(self) -> float:
        """Copper loss at nominal operation R_a*I_an^2, Eq. 2.14. [W]"""
        return self.R_a * self.I_an**2

    @property
    def P_total_loss(self) -> float:
        """Total loss at nominal operation V_an*I_an - tau_n*omega_n, Eq. 2.15. [W]"""
        return self.V_an * self.I_an - self.tau_n * self.omega_n

    @property
    def P_loss(self) -> float:
        """Iron, winding and friction loss P_total_loss - P_r, Eq. 2.16. [W]"""
        return self.P_total_loss - self.P_r

    @property
    def k(self) -> float:
        """Speed-proportional loss coefficient P_loss/omega_n^2, Eq. 2.17. [N m s]"""
        return self.P_loss / self.omega_n**2

    @property
    def T_a(self) -> float:
        """Armature time constant L_a/R_a, Sec. 2.5.1. [s]"""
        return self.L_a / self.R_a

    @property
    def T_sigma(self) -> float:
        """Converter lag 1/(2 f_pwm) (modelling choice). [s]"""
        return 1.0 / (2.0 * self.f_pwm)

    @property
    def T_i(self) -> float:
        """PI integral time by modulus optimum, T_i = T_a, Sec. 2.5.3. [s]"""
        return self.T_a

    @property
    def T_small(self) -> float:
        """Sum of the loop's small time constants: converter lag plus half a sample (ZOH). [s]"""
        return self.T_sigma + 0.5 * self.T_s

    @property
    def K_p(self) -> float:
        """PI gain by modulus optimum R_a*T_a/(2*T_small) (damping 1/sqrt 2), Sec. 2.5.3. [V/A]"""
        return self.R_a * self.T_a / (2.0 * self.T_small)

    @property
    def tau_pn(self) -> float:
        """Nominal pendulum torque R*tau_n, Eq. 2.7. [N m]"""
        return self.R * self.tau_n

    @property
    def I_a_max_uncontrolled(self) -> float:
        """Worst-case uncontrolled current (V_an + V_an)/R_a, Eq. 2.21. [A]"""
        return (self.V_an + self.V_an) / self.R_a

    @property
    def omega_m_full_current(self) -> float:
        """Motor speed above which I_max cannot be driven at V_batt, (V_batt - R_a*I_max)/phi_m,
        from Eq. 2.20. [rad/s]"""
        return (self.V_batt - self.R_a * self.I_max) / self.phi_m

    @property
    def omega_p_full_current(self) -> float:
        """``omega_m_full_current`` at the pendulum, divided by R (Eq. 2.6). [rad/s]"""
        return self.omega_m_full_current / self.R

    @property
    def reflected_inertia(self) -> float:
        """Rotor inertia seen at the pendulum J_rotor*R^2; the drive does not model it,
        the caller adds it to the plant when ``reflect_rotor_inertia`` is set. [kg m^2]"""
        return self.J_rotor * self.R**2
