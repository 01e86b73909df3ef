"""Controller parameters (thesis ch. 4): strategy, gains, supervisor limits, sampling."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from plant.parameterset import ParameterSet
from plant.parameterset import parameter as _p

STRATEGIES = {"lqr": 1, "lai": 2, "kobayashi": 3, "pfl_pd": 4, "pfl_lqr": 5, "learned_throw": 6,
              "optimal_tracking": 7}
#: The plant parameters the control laws use: the controller's model of the plant.
PLANT_MODEL_FIELDS = ("m_b", "m_p", "r_b", "r_p", "l", "I_b", "I_p", "g", "J_rotor", "gear_ratio")
U0_MODES = {"zero": 0, "sat": 1, "atan": 2, "tanh": 3}
#: The J_tot of the PFL torque (Eq. 3.21/4.33): Eq. 3.19's, or the listings' ``mb*rb^2+mp*l*sin(x(2))^2``.
PFL_INERTIAS = {"eq3_19": 1, "listing": 2}
#: The true/false parameters (FMI Booleans).
BOOLEAN_FIELDS = ("balance", "limit_torque", "lqr_discrete", "id_torque_equation")


@dataclass(frozen=True)
class ControllerParams(ParameterSet):
    """Parameters of the supervisor and its control laws.

    Defaults are the thesis's final design, listing ``FeedbackLinearization_StateSpace``
    (Sec. 4.3.4): PFL PD swing-up with kp = 700, kd = 0.4598·2√kp, u0 = 0, LQR balance of
    Eq. 4.37 inside the region of attraction (0.6°, 1.2°) and the workspace β1 = π/6,
    β2 = 100π/180, no torque limit (``limit_torque`` off). Lai's constants are those of Sec. 4.1.5
    ([11]); Kobayashi's of Sec. 4.2.6.
    The LQR gains are computed from the controller's plant model, never pasted.
    """

    strategy: str = _p("pfl_pd", "", "control law: lqr, lai, kobayashi, pfl_pd, pfl_lqr, learned_throw "
                       "(controller.throw) or optimal_tracking (controller.tracking)",
                       "ch. 4; docs/swingup.md; docs/optimal_swingup.md")
    sample_period: float = _p(1e-3, "s", "controller sample period", "issue: 1 kHz control", (1e-7, 1.0))
    limit_torque: bool = _p(False, "", "clip the output torque to ±tau_max", "thesis: no limit")
    tau_max: float = _p(100.0, "N.m", "torque limit on the output, used with limit_torque", "our choice", (1e-3, 1e6))
    balance: bool = _p(True, "", "hand over to LQR in the region of attraction; false: the swing-up law acts "
                       "throughout", "listing 'hysteresis', Sec. 4.1.7")
    # supervisor, listing 'hysteresis' (Sec. 4.1.7)
    roa_b: float = _p(math.radians(0.6), "rad", "LQR region of attraction, |θb|", "Eq. 4.18", (1e-4, math.pi / 2))
    roa_p: float = _p(math.radians(1.2), "rad", "LQR region of attraction, |θp|", "Eq. 4.18", (1e-4, math.pi))
    beta_1: float = _p(math.pi / 6, "rad", "LQR workspace, |θb|", "Eq. 4.47, listing Sec. 4.3.4", (1e-4, math.pi))
    beta_2: float = _p(100 * math.pi / 180, "rad", "LQR workspace, |θp|", "Eq. 4.47, listing Sec. 4.3.4",
                       (1e-4, math.pi))
    # LQR designs
    lqr_q: float = _p(0.1, "", "LQR state weight Q = q·I on Eq. 3.28", "Eq. 4.14a", (1e-9, 1e9))
    lqr_r: float = _p(1.0, "", "LQR input weight R", "Eq. 4.14b", (1e-9, 1e9))
    pfl_lqr_q: float = _p(1000.0, "", "PFL-LQR state weight Q = q·I on Eq. 3.32", "Eq. 4.39a", (1e-9, 1e9))
    pfl_lqr_r: float = _p(1.0, "", "PFL-LQR input weight R", "Eq. 4.39b", (1e-9, 1e9))
    lqr_discrete: bool = _p(False, "", "design K and K_pfl for the sampled loop: LQR on the zero-order-hold "
                            "discretisation of Eq. 3.28 / 3.32 at sample_period (discrete Riccati equation); false: "
                            "the continuous design of the thesis", "Eq. 4.14, 4.39 on the ZOH model")
    K: tuple | None = _p(None, "N.m/rad, N.m.s/rad", "LQR gain on (θb, θp, ωb, ωp); None = designed", "Eq. 4.16",
                         (-1e9, 1e9))
    K_pfl: tuple | None = _p(None, "1/s2, 1/s", "PFL-LQR gain on (θb, θp, ωb, ωp); None = designed", "Eq. 4.40",
                             (-1e9, 1e9))
    # PFL PD swing-up, Eq. 4.35 / 4.45
    kp: float = _p(700.0, "1/s2", "PD proportional gain ω0²", "Eq. 4.45a", (0.0, 1e6))
    kd: float = _p(0.4598 * 2 * math.sqrt(700.0), "1/s", "PD derivative gain 2ζω0", "Eq. 4.45b", (0.0, 1e4))
    u0_mode: str = _p("zero", "", "reference input u0: zero, sat (Eq. 4.48), atan (Eq. 4.50) or tanh (a smooth "
                      "reading of Eq. 4.48's sat2)", "Sec. 4.3.2")
    u0_gain: float = _p(97.0, "rad/s2", "magnitude of the sat reference input", "Eq. 4.48", (0.0, 1e4))
    u0_limit: float = _p(1.0, "", "level L of Eq. 4.48's sat2: sat gives u0_gain*clip(E_z*omega_b, -L, L), tanh "
                         "u0_gain*L*tanh(E_z*omega_b/L); 1 = the unit saturation of Sec. 4.1.2",
                         "Eq. 4.48, docs/errata.md", (1e-6, 1e9))
    alpha: float = _p(105 * math.pi / 180, "rad", "amplitude of the atan reference input", "Eq. 4.50", (0.0, math.pi))
    pfl_inertia: str = _p("eq3_19", "", "J_tot of the PFL torque (PFL PD and PFL-LQR): eq3_19 (Eq. 3.19) or listing "
                          "(the listings' m_b r_b^2 + m_p l sin^2(theta_p), docs/errata.md item 5)", "Eq. 3.19, 3.21")
    # Lai et al. (Eq. 4.8-4.10, 4.19), constants of Sec. 4.1.5
    lambda_1: float = _p(38.0, "", "Lai law 1 gain λ1", "Sec. 4.1.5", (0.0, 1e4))
    phi_1: float = _p(10.0, "rad/s", "Lai law 1 saturation width φ1", "Sec. 4.1.5", (1e-6, 1e4))
    k_p1: float = _p(1.0, "", "Lai law 1 gain k_p1", "Sec. 4.1.5", (0.0, 1e4))
    k_d1: float = _p(1.0, "", "Lai law 1 gain k_d1", "Sec. 4.1.5", (1e-9, 1e4))
    k_e1: float = _p(0.2, "", "Lai law 1 energy gain k_e1", "Sec. 4.1.5", (1e-9, 1e4))
    zeta: float = _p(-2.0, "", "Lai switching threshold ζ < 0", "Eq. 4.19, Sec. 4.1.5", (-1e4, -1e-9))
    k_p2: float = _p(1.0, "", "Lai law 2 gain k_p2", "Sec. 4.1.5", (0.0, 1e4))
    k_d2: float = _p(1.0, "", "Lai law 2 gain k_d2", "Sec. 4.1.5", (1e-9, 1e4))
    phi_2: float = _p(5.0, "rad/s", "Lai law 2 saturation width φ2", "Sec. 4.1.5", (1e-6, 1e4))
    lambda_a: float = _p(0.5, "", "Lai law 2 gain λa (λ2 = λa(1+r))", "Eq. 4.9", (0.0, 1e4))
    r: float = _p(0.5, "", "Lai law 2 factor r, -1 < r < 1 (no fuzzy part)", "Eq. 4.9", (-0.999, 0.999))
    # Kobayashi et al. (Eq. 4.24), listing Sec. 4.2.6
    mu: float = _p(100.0, "1/s", "Kobayashi energy rate μ > 0", "Eq. 4.23, listing Sec. 4.2.6", (1e-9, 1e6))
    epsilon: float = _p(0.001, "rad/s", "Kobayashi regulariser ε << 1", "Eq. 4.24, listing Sec. 4.2.6", (1e-9, 1.0))

    # learned throw (controller.throw, docs/swingup.md)
    throw_rate: float = _p(6.68, "1/s", "learned throw: rate r = 1/duration of the first throw; later throws learn it "
                           "(6.68: Table 2.1's plant balances at 1 kHz from 6.65 to 6.71)", "docs/swingup.md",
                           (0.1, 100.0))
    throw_slope: float = _p(3.5e-3, "s2", "learned throw: slope of the energy error y (units of E_top) over r^2, "
                            "for the first correction", "docs/swingup.md, measured on Table 2.1's plant", (1e-6, 1.0))
    throw_start: float = _p(math.radians(108.0), "rad", "learned throw: pendulum angle |θp| the throw starts from",
                            "docs/swingup.md: 2° inside the 110° stop", (0.1, math.pi))
    catch_theta_b: float = _p(math.radians(8.0), "rad", "learned throw: the LQR takes over within this |θb|, on the "
                              "approach curve", "docs/swingup.md", (1e-4, math.pi / 2))
    catch_band: float = _p(0.05, "rad/s", "learned throw: the largest |θ̇b − approach curve| at the catch",
                           "docs/swingup.md: the LQR's band at 8°", (1e-6, 10.0))
    flight_kp: float = _p(400.0, "1/s2", "learned throw: PD holding the pendulum at 0 in flight, ω0²", "our choice",
                          (0.0, 1e6))
    flight_kd: float = _p(40.0, "1/s", "learned throw: PD holding the pendulum at 0 in flight, 2ζω0", "our choice",
                          (0.0, 1e4))
    id_torque_equation: bool = _p(True, "", "learned throw: identify with the pendulum's equation too, which needs "
                                  "the torque applied to be the one commanded; false with a drive that saturates: "
                                  "the bicycle's equation alone (no torque in it), the scale from the prior",
                                  "docs/swingup.md")
    id_prior: float = _p(0.15, "", "learned throw: relative standard deviation of the model's constants, the "
                         "prior of the identification", "our choice: the ±10 % spread", (1e-6, 10.0))
    # optimal tracking, controller.tracking
    track_q: float = _p(100.0, "", "optimal tracking: weight of the angle errors in the time-varying LQR's Q",
                        "docs/optimal_swingup.md", (1e-9, 1e9))
    track_q_rate: float = _p(1.0, "", "optimal tracking: weight of the rate errors in Q", "docs/optimal_swingup.md",
                             (1e-9, 1e9))
    track_r: float = _p(0.01, "", "optimal tracking: weight of the torque in the time-varying LQR",
                        "docs/optimal_swingup.md", (1e-9, 1e9))

    KIND = "controller"

    def __post_init__(self) -> None:
        for name in ("K", "K_pfl"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, tuple(float(k) for k in getattr(self, name)))
        self.validate()

    def validate(self) -> None:
        """Raise ValueError naming the first parameter outside its bounds or choices."""
        if self.strategy not in STRATEGIES:
            raise ValueError(f"controller strategy must be one of {', '.join(STRATEGIES)}, got {self.strategy!r}")
        if self.u0_mode not in U0_MODES:
            raise ValueError(f"controller u0_mode must be one of {', '.join(U0_MODES)}, got {self.u0_mode!r}")
        if self.pfl_inertia not in PFL_INERTIAS:
            raise ValueError(f"controller pfl_inertia must be one of {', '.join(PFL_INERTIAS)}, "
                             f"got {self.pfl_inertia!r}")
        for name in BOOLEAN_FIELDS:
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"controller parameter {name} must be true or false, got {getattr(self, name)!r}")
        for f in fields(self):
            value = getattr(self, f.name)
            if "min" not in f.metadata or value is None:
                continue
            lo, hi = f.metadata["min"], f.metadata["max"]
            values = value if isinstance(value, tuple) else (value,)
            if f.name in ("K", "K_pfl") and len(values) != 4:
                raise ValueError(f"controller parameter {f.name} must be 4 gains, got {value!r}")
            for v in values:
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= v <= hi:
                    raise ValueError(f"controller parameter {f.name} = {value!r} {f.metadata['unit']} is outside "
                                     f"its bounds [{lo!r}, {hi!r}]")
