"""Plant parameters: the bicycle as an Acrobot with angular limitation (thesis Table 2.1, Sec. 2.1, 3.6)."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields

from .parameterset import ParameterSet
from .parameterset import parameter as _p


@dataclass(frozen=True)
class PlantParams(ParameterSet):
    """Physical parameters of the limited Acrobot.

    ============  ======  ============================================================
    field         unit    meaning (source)
    ============  ======  ============================================================
    m_b           kg      bicycle mass, 31.118 as in every listing (Table 2.1 prints 31.12)
    m_p           kg      pendulum mass (Table 2.1)
    r_b           m       ground joint to bicycle centre of mass (Table 2.1)
    r_p           m       actuator joint to pendulum centre of mass (Table 2.1)
    l             m       height of the bicycle, ground to actuator joint (Table 2.1)
    I_b           kg m2   bicycle inertia about its centre of mass (Eq. 3.11, 0 in the thesis)
    I_p           kg m2   pendulum inertia about its centre of mass (Eq. 3.11, 0 in the thesis)
    g             m/s2    gravity (listings)
    J_rotor       kg m2   motor rotor inertia; 0 unless the rotor is reflected (Table 2.2)
    gear_ratio    1       gear ratio used with J_rotor (Sec. 2.4)
    theta_b_lim   rad     bicycle tilt limit, symmetric (Sec. 2.1: 30 deg)
    theta_p_lim   rad     pendulum limit relative to the frame, symmetric (Sec. 2.1: 110 deg)
    hyst_on       rad     limit detection switches on this far before the limit (Sec. 3.6)
    hyst_off      rad     ... and off this far under the limit (Sec. 3.6)
    ============  ======  ============================================================

    The rotor of the pendulum motor sits on the frame and turns at θ̇b + R·θ̇p; with
    ``J_rotor > 0`` its kinetic energy ½·J_rotor·(θ̇b + R·θ̇p)² is added to M(θ).
    """

    m_b: float = _p(31.118, "kg", "bicycle mass", "listings Sec. 4.1.7 (Table 2.1: 31.12)", (1e-3, 1e3))
    m_p: float = _p(5.0, "kg", "pendulum mass", "Table 2.1", (1e-3, 1e3))
    r_b: float = _p(0.4, "m", "distance ground joint to bicycle centre of mass", "Table 2.1", (1e-3, 10.0))
    r_p: float = _p(0.2, "m", "distance actuator joint to pendulum centre of mass", "Table 2.1", (1e-3, 10.0))
    l: float = _p(0.72, "m", "height of the bicycle (first link length)", "Table 2.1", (1e-3, 10.0))
    I_b: float = _p(0.0, "kg.m2", "bicycle inertia about its centre of mass", "Eq. 3.11", (0.0, 1e3))
    I_p: float = _p(0.0, "kg.m2", "pendulum inertia about its centre of mass", "Eq. 3.11", (0.0, 1e3))
    g: float = _p(9.81, "m/s2", "gravitational acceleration", "listings Sec. 4.1.7", (1e-3, 100.0))
    J_rotor: float = _p(0.0, "kg.m2", "motor rotor inertia added to M (0: not modelled)", "Table 2.2: 750 g cm2",
                        (0.0, 1.0))
    gear_ratio: float = _p(72.0, "1", "gear ratio between rotor and pendulum (with J_rotor)", "Sec. 2.4", (1e-3, 1e4))
    theta_b_lim: float = _p(math.radians(30.0), "rad", "bicycle tilt limit (symmetric)", "Sec. 2.1", (1e-3, 1.5))
    theta_p_lim: float = _p(math.radians(110.0), "rad", "pendulum limit relative to the frame", "Sec. 2.1", (1e-3, 3.1))
    hyst_on: float = _p(0.01, "rad", "limit detection on, distance before the limit", "Sec. 3.6", (0.0, 0.1))
    hyst_off: float = _p(0.02, "rad", "limit detection off, distance under the limit", "Sec. 3.6", (1e-4, 0.2))

    KIND = "plant"

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, numbers.Real) and not isinstance(value, bool):
                object.__setattr__(self, f.name, float(value))
        self.validate()

    def validate(self) -> None:
        """Raise ValueError naming the first parameter outside its bounds, or an inconsistent pair."""
        for f in fields(self):
            value = getattr(self, f.name)
            lo, hi = f.metadata["min"], f.metadata["max"]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi:
                raise ValueError(f"plant parameter {f.name} = {value!r} {f.metadata['unit']} is outside its "
                                 f"bounds [{lo!r}, {hi!r}]")
        if not self.hyst_on < self.hyst_off:
            raise ValueError(
                f"plant parameters need 0 <= hyst_on < hyst_off, got hyst_on={self.hyst_on!r}, "
                f"hyst_off={self.hyst_off!r}"
            )
