"""Controller parameters (thesis ch. 4): strategy, gains, supervisor limits, sampling."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any, Mapping

STRATEGIES = {"lqr": 1, "lai": 2, "kobayashi": 3, "pfl_pd": 4, "pfl_lqr": 5}
#: The plant parameters the control laws use: the controller's model of the plant.
PLANT_MODEL_FIELDS = ("m_b", "m_p", "r_b", "r_p", "l", "I_b", "I_p", "g", "J_rotor", "gear_ratio")
U0_MODES = {"zero": 0, "sat": 1, "atan": 2}


def _p(default: Any, unit: str, description: str, source: str = "") -> Any:
    return field(default=default, metadata={"unit": unit, "description": description, "source": source})


@dataclass(frozen=True)
class ControllerParams:
    """Parameters of the supervisor and its control laws.

    Defaults are the thesis's final design, listing ``FeedbackLinearization_StateSpace``
    (Sec. 4.3.4): PFL PD swing-up with kp = 700, kd = 0.4598·2√kp, u0 = 0, LQR balance of
    Eq. 4.37 inside the region of attraction (0.6°, 1.2°) and the workspace β1 = π/6,
    β2 = 100π/180. Lai's constants are those of Sec. 4.1.5 ([11]); Kobayashi's of Sec. 4.2.6.
    The LQR gains are computed from the controller's plant model, never pasted.
    """

    strategy: str = _p("pfl_pd", "", "control law: lqr, lai, kobayashi, pfl_pd or pfl_lqr", "ch. 4")
    sample_period: float = _p(1e-3, "s", "controller sample period", "issue: 1 kHz control")
    tau_max: float = _p(0.0, "N.m", "torque limit on the output, 0 = none", "thesis uses none")
    # supervisor, listing 'hysteresis' (Sec. 4.1.7)
    roa_b: float = _p(math.radians(0.6), "rad", "LQR region of attraction, |θb|", "Eq. 4.18")
    roa_p: float = _p(math.radians(1.2), "rad", "LQR region of attraction, |θp|", "Eq. 4.18")
    beta_1: float = _p(math.pi / 6, "rad", "LQR workspace, |θb|", "Eq. 4.47, listing Sec. 4.3.4")
    beta_2: float = _p(100 * math.pi / 180, "rad", "LQR workspace, |θp|", "Eq. 4.47, listing Sec. 4.3.4")
    # LQR designs
    lqr_q: float = _p(0.1, "", "LQR state weight Q = q·I on Eq. 3.28", "Eq. 4.14a")
    lqr_r: float = _p(1.0, "", "LQR input weight R", "Eq. 4.14b")
    pfl_lqr_q: float = _p(1000.0, "", "PFL-LQR state weight Q = q·I on Eq. 3.32", "Eq. 4.39a")
    pfl_lqr_r: float = _p(1.0, "", "PFL-LQR input weight R", "Eq. 4.39b")
    K: tuple | None = _p(None, "N.m/rad, N.m.s/rad", "LQR gain on (θb, θp, ωb, ωp); None = designed", "Eq. 4.16")
    K_pfl: tuple | None = _p(None, "1/s2, 1/s", "PFL-LQR gain on (θb, θp, ωb, ωp); None = designed", "Eq. 4.40")
    # PFL PD swing-up, Eq. 4.35 / 4.45
    kp: float = _p(700.0, "1/s2", "PD proportional gain ω0²", "Eq. 4.45a")
    kd: float = _p(0.4598 * 2 * math.sqrt(700.0), "1/s", "PD derivative gain 2ζω0", "Eq. 4.45b")
    u0_mode: str = _p("zero", "", "reference input u0: zero, sat (Eq. 4.48) or atan (Eq. 4.50)", "Sec. 4.3.2")
    u0_gain: float = _p(97.0, "rad/s2", "magnitude of the sat reference input", "Eq. 4.48")
    alpha: float = _p(105 * math.pi / 180, "rad", "amplitude of the atan reference input", "Eq. 4.50")
    # Lai et al. (Eq. 4.8-4.10, 4.19), constants of Sec. 4.1.5
    lambda_1: float = _p(38.0, "", "Lai law 1 gain λ1", "Sec. 4.1.5")
    phi_1: float = _p(10.0, "rad/s", "Lai law 1 saturation width φ1", "Sec. 4.1.5")
    k_p1: float = _p(1.0, "", "Lai law 1 gain k_p1", "Sec. 4.1.5")
    k_d1: float = _p(1.0, "", "Lai law 1 gain k_d1", "Sec. 4.1.5")
    k_e1: float = _p(0.2, "", "Lai law 1 energy gain k_e1", "Sec. 4.1.5")
    zeta: float = _p(-2.0, "", "Lai switching threshold ζ < 0", "Eq. 4.19, Sec. 4.1.5")
    k_p2: float = _p(1.0, "", "Lai law 2 gain k_p2", "Sec. 4.1.5")
    k_d2: float = _p(1.0, "", "Lai law 2 gain k_d2", "Sec. 4.1.5")
    phi_2: float = _p(5.0, "rad/s", "Lai law 2 saturation width φ2", "Sec. 4.1.5")
    lambda_a: float = _p(0.5, "", "Lai law 2 gain λa (λ2 = λa(1+r))", "Eq. 4.9")
    r: float = _p(0.5, "", "Lai law 2 factor r, -1 < r < 1 (no fuzzy part)", "Eq. 4.9")
    # Kobayashi et al. (Eq. 4.24), listing Sec. 4.2.6
    mu: float = _p(100.0, "1/s", "Kobayashi energy rate μ > 0", "Eq. 4.23, listing Sec. 4.2.6")
    epsilon: float = _p(0.001, "rad/s", "Kobayashi regulariser ε << 1", "Eq. 4.24, listing Sec. 4.2.6")

    def __post_init__(self) -> None:
        for name in ("K", "K_pfl"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, tuple(float(k) for k in getattr(self, name)))
        self.validate()

    def validate(self) -> None:
        """Raise ValueError naming the first meaningless parameter."""
        if self.strategy not in STRATEGIES:
            raise ValueError(f"controller strategy must be one of {', '.join(STRATEGIES)}, got {self.strategy!r}")
        if self.u0_mode not in U0_MODES:
            raise ValueError(f"controller u0_mode must be one of {', '.join(U0_MODES)}, got {self.u0_mode!r}")
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float) and not math.isfinite(v):
                raise ValueError(f"controller parameter {f.name} must be finite, got {v!r}")
        positive = ("sample_period", "roa_b", "roa_p", "beta_1", "beta_2", "lqr_q", "lqr_r", "pfl_lqr_q",
                    "pfl_lqr_r", "phi_1", "phi_2", "mu", "epsilon", "k_d1", "k_e1", "k_d2")
        for name in positive:
            if getattr(self, name) <= 0.0:
                raise ValueError(f"controller parameter {name} must be > 0, got {getattr(self, name)!r}")
        for name in ("tau_max", "kp", "kd", "lambda_1", "k_p1", "k_p2", "lambda_a"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"controller parameter {name} must be >= 0, got {getattr(self, name)!r}")
        if self.zeta >= 0.0:
            raise ValueError(f"controller parameter zeta must be < 0 (Eq. 4.19), got {self.zeta!r}")
        if not -1.0 < self.r < 1.0:
            raise ValueError(f"controller parameter r must lie in (-1, 1) (Eq. 4.9), got {self.r!r}")
        for name in ("K", "K_pfl"):
            gains = getattr(self, name)
            if gains is not None and (len(gains) != 4 or not all(math.isfinite(k) for k in gains)):
                raise ValueError(f"controller parameter {name} must be 4 finite gains, got {gains!r}")

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> "ControllerParams":
        """Build from a mapping; an unknown key raises ValueError naming it."""
        return cls().with_(**values)

    def with_(self, **changes: Any) -> "ControllerParams":
        known = {f.name for f in fields(self)}
        for name in changes:
            if name not in known:
                raise ValueError(f"unknown controller parameter {name!r}; known: {', '.join(sorted(known))}")
        return replace(self, **changes)

    def as_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @staticmethod
    def field_info() -> list[tuple[str, Any, str, str, str]]:
        """(name, default, unit, description, source) for every field."""
        return [
            (f.name, f.default, f.metadata["unit"], f.metadata["description"], f.metadata["source"])
            for f in fields(ControllerParams)
        ]
