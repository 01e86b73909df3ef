"""Supervisor.fmu: controller.Supervisor behind the slave interface."""

from __future__ import annotations

from .controller import PFL_INERTIAS, PLANT_MODEL_FIELDS, STRATEGIES, U0_MODES, ControllerParams, Supervisor
from .plant import PlantParams
from .slave import StepError, option

#: ControllerParams fields the FMU gives otherwise: options as Integers, K and K_pfl as
#: design_K with K_1..K_4 and design_K_pfl with K_pfl_1..K_pfl_4.
REPLACED = ("strategy", "u0_mode", "pfl_inertia", "K", "K_pfl")
_FIELDS = [f[0] for f in ControllerParams.field_info() if f[0] not in REPLACED]
_ACTIVE = {f"{prefix}_active_{i}": (prefix, i - 1) for prefix in ("K", "K_pfl") for i in range(1, 5)}


def _gains(v, prefix):
    """None (design them from the model) or the four given gains; a given gain that would be
    ignored raises StepError. The start values of K_i and K_pfl_i are the design for the
    default plant (controller.supervisor caches designs)."""
    given = tuple(v[f"{prefix}_{i}"] for i in range(1, 5))
    if not v[f"design_{prefix}"]:
        return given
    nominal = getattr(Supervisor(ControllerParams(), PlantParams()), prefix)
    for i, (k, start) in enumerate(zip(given, nominal, strict=True), 1):
        if k != start:
            raise StepError(f"{prefix}_{i} = {k!r} is set but design_{prefix} is true, so it would be ignored; "
                            f"set design_{prefix} false to use {prefix}_1..{prefix}_4")
    return None


class Model:
    """Samples (theta_b, theta_p, omega_b, omega_p) at n*sample_period and holds tau_ref.

    The LQR gains are designed here, at exitInitializationMode, from the FMU's plant-model
    parameters (scipy's Riccati solver), unless design_K / design_K_pfl are false.
    """

    OUTPUTS = ("tau_ref", "mode")

    def __init__(self, v):
        strategy = option(v, "strategy", STRATEGIES)
        u0_mode = option(v, "u0_mode", U0_MODES)
        pfl_inertia = option(v, "pfl_inertia", PFL_INERTIAS)
        params = ControllerParams(strategy=strategy, u0_mode=u0_mode, pfl_inertia=pfl_inertia, K=_gains(v, "K"),
                                  K_pfl=_gains(v, "K_pfl"), **{name: v[name] for name in _FIELDS})
        model = PlantParams().with_(**{name: v[name] for name in PLANT_MODEL_FIELDS})
        self.sup = Supervisor(params, model)

    def step(self, t, h, v):
        self.sup.do_step(t, h, (v["theta_b"], v["theta_p"], v["omega_b"], v["omega_p"]))

    def output(self, name):
        if name in _ACTIVE:
            prefix, i = _ACTIVE[name]
            return getattr(self.sup, prefix)[i]
        return self.sup.tau_ref if name == "tau_ref" else self.sup.mode

    def outputs(self):
        """The values of OUTPUTS."""
        return self.sup.tau_ref, self.sup.mode

    def get_state(self):
        return self.sup.get_state()

    def set_state(self, state):
        self.sup.set_state(state)
