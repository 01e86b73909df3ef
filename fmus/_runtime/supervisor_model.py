"""Supervisor.fmu: controller.Supervisor behind the slave interface."""

from __future__ import annotations

from .controller import PLANT_MODEL_FIELDS, STRATEGIES, U0_MODES, ControllerParams, Supervisor
from .plant import PlantParams
from .slave import option

#: ControllerParams fields the FMU replaces (options as Integers, K and K_pfl as K_1..K_4 and K_pfl_1..K_pfl_4)
#: or leaves out (LQR design weights: the gains are parameters, designed at build time).
REPLACED = ("strategy", "u0_mode", "K", "K_pfl")
DESIGN_ONLY = ("lqr_q", "lqr_r", "pfl_lqr_q", "pfl_lqr_r")
_FIELDS = [f[0] for f in ControllerParams.field_info() if f[0] not in REPLACED + DESIGN_ONLY]
_STRATEGY_NAMES = {code: name for name, code in STRATEGIES.items()}
_U0_NAMES = {code: name for name, code in U0_MODES.items()}


class Model:
    """Samples (theta_b, theta_p, omega_b, omega_p) at n*sample_period and holds tau_ref."""

    def __init__(self, v):
        strategy = option(v, "strategy", _STRATEGY_NAMES)
        u0_mode = option(v, "u0_mode", _U0_NAMES)
        params = ControllerParams(strategy=strategy, u0_mode=u0_mode, K=tuple(v[f"K_{i}"] for i in range(1, 5)),
                                  K_pfl=tuple(v[f"K_pfl_{i}"] for i in range(1, 5)),
                                  **{name: v[name] for name in _FIELDS})
        model = PlantParams().with_(**{name: v[name] for name in PLANT_MODEL_FIELDS})
        self.sup = Supervisor(params, model)

    def step(self, t, h, v):
        self.sup.do_step(t, h, (v["theta_b"], v["theta_p"], v["omega_b"], v["omega_p"]))

    def output(self, name):
        return self.sup.tau_ref if name == "tau_ref" else self.sup.mode

    def get_state(self):
        return self.sup.get_state()

    def set_state(self, state):
        self.sup.set_state(state)
