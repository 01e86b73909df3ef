"""Fixed-step simulation of the limited Acrobot with located limit crossings."""

from __future__ import annotations

import math

from . import compiler, kernels
from .dynamics import Acrobot
from .limits import LIMIT_MODELS
from .params import PlantParams
from .tolerances import RATIO_TOL

#: Bounds of ``max_substep`` [s] and the most RK4 sub-steps one ``step`` may take: no call runs unbounded.
MAX_SUBSTEP_BOUNDS = (1e-7, 0.1)
MAX_SUBSTEPS_PER_STEP = 100_000


class BicyclePlant:
    """The bicycle Acrobot with its angular limits, advanced in fixed steps.

    ``step(h, tau, tau_d)`` holds both torques over the step and advances the state with
    classical RK4 in ``ceil(h / max_substep)`` equal sub-steps. Inside a sub-step a free link
    that reaches its limit is located on the sub-step's cubic Hermite interpolant, the
    state is integrated to that instant, the angle is put exactly on the limit and the
    limit model's impact law is applied; integration then resumes in the new mode. No
    angle ever passes its limit. Whether a resting link leaves its limit is decided at the
    start of each sub-step (see plant.limits).

    Parameters
    ----------
    params : PlantParams, optional
        Physical parameters (default: the thesis's Table 2.1 values).
    limit_model : {"thesis", "contact", "none"}
        How the angular limits act (plant.limits).
    max_substep : float
        Longest internal RK4 step, s, within ``MAX_SUBSTEP_BOUNDS``. A step that would need more
        than ``MAX_SUBSTEPS_PER_STEP`` sub-steps is refused (ValueError).
    compiled : bool
        Step with numba's build of ``plant.kernels.step`` (plant.compiler: the same numbers to the bit,
        about ten times faster; the first use in a process loads it from the user's cache, or builds it in
        about 7 s). Without numba the plant steps as Python, and ``compiled`` reads False.
    """

    def __init__(self, params: PlantParams | None = None, limit_model: str = "thesis", max_substep: float = 1e-4,
                 compiled: bool = False):
        if limit_model not in LIMIT_MODELS:
            raise ValueError(f"unknown limit_model {limit_model!r}; choose one of {', '.join(LIMIT_MODELS)}")
        lo, hi = MAX_SUBSTEP_BOUNDS
        if not lo <= max_substep <= hi:
            raise ValueError(f"plant parameter max_substep = {max_substep!r} s is outside its bounds [{lo!r}, {hi!r}]")
        self.params = params if params is not None else PlantParams()
        self.model = Acrobot(self.params)
        self.limit_model = limit_model
        #: the limit model's code, as the kernels take it
        self.limit_code = LIMIT_MODELS[limit_model]
        self.max_substep = max_substep
        #: the kernels' constants of this plant
        self.constants = kernels.PlantConstants(*self.model.constants, self.params.theta_b_lim,
                                                self.params.theta_p_lim)
        self._lims = (self.params.theta_b_lim, self.params.theta_p_lim)
        #: whether the steps run numba's build of the step kernel
        self.compiled = bool(compiled) and compiler.available()
        self._step = compiler.compiled_step() if self.compiled else kernels.step
        self.reset()

    # ----- state --------------------------------------------------------------------
    def reset(self, theta_b0: float = 0.0, theta_p0: float = 0.0, omega_b0: float = 0.0, omega_p0: float = 0.0) -> None:
        """Start from (θb, θp, ωb, ωp) [rad, rad/s]. A link placed on its limit starts resting there.

        Parameters
        ----------
        theta_b0, theta_p0 : float
            Angles [rad], within the limits (ValueError otherwise).
        omega_b0, omega_p0 : float
            Rates [rad/s].
        """
        x = (float(theta_b0), float(theta_p0), float(omega_b0), float(omega_p0))
        for name, value in zip(("theta_b0", "theta_p0", "omega_b0", "omega_p0"), x, strict=True):
            if not math.isfinite(value):
                raise ValueError(f"initial state {name} must be finite, got {value!r}")
        self._at = [0, 0]
        self._hyst = [0, 0]
        if self.limit_code != kernels.NONE:
            names = ("theta_b0", "theta_p0")
            x = list(x)
            for j in (0, 1):
                lim = self._lims[j]
                if abs(x[j]) > lim * (1.0 + 1e-12):
                    raise ValueError(
                        f"initial state {names[j]} = {x[j]!r} rad lies beyond its limit ±{lim!r} rad"
                    )
                if abs(x[j]) >= lim * (1.0 - 1e-12):
                    x[j] = math.copysign(lim, x[j])
                    self._at[j] = 1 if x[j] > 0 else -1
            x = tuple(x)
            if self._at[0] or self._at[1]:
                wb, wp = kernels.impact(self.constants, self.limit_code, x, self._at[0], self._at[1], 0, 0)
                x = (x[0], x[1], wb, wp)
        self._x = x
        self._update_hysteresis()

    @property
    def x(self) -> tuple[float, float, float, float]:
        """State (θb, θp, ωb, ωp) [rad, rad, rad/s, rad/s]."""
        return self._x

    @property
    def at_limit_b(self) -> int:
        """−1/0/+1: the bicycle rests on its lower/no/upper limit."""
        return self._at[0]

    @property
    def at_limit_p(self) -> int:
        """−1/0/+1: the pendulum rests on its lower/no/upper limit."""
        return self._at[1]

    @property
    def limit_detect(self) -> tuple[int, int]:
        """Sec. 3.6's hysteresis detectors (UL +1 / LL −1 / 0) of the bicycle and the pendulum."""
        return self._hyst[0], self._hyst[1]

    @property
    def energy(self) -> float:
        """Total mechanical energy E = T + U, Eq. 4.1. [J]"""
        return self.model.energy(self._x)

    def get_state(self) -> tuple:
        """The whole internal state as a tuple of plain numbers (for FMU state save/restore)."""
        return (*self._x, *self._at, *self._hyst)

    def set_state(self, state: tuple) -> None:
        """Restore ``get_state``'s numbers: the state, the held flags and the limit detection's hysteresis."""
        self._x = tuple(float(v) for v in state[0:4])
        self._at = [int(state[4]), int(state[5])]
        self._hyst = [int(state[6]), int(state[7])]

    # ----- stepping -----------------------------------------------------------------
    def step(self, h: float, tau: float, tau_d: float = 0.0) -> tuple[float, float, float, float]:
        """Advance by h seconds with τ (pendulum joint) and τd (bicycle joint) held. Returns x.

        Parameters
        ----------
        h : float
            Step [s], > 0; split into ceil(h/max_substep) RK4 sub-steps.
        tau : float
            Actuator torque on the pendulum joint [N m].
        tau_d : float
            Disturbance torque on the bicycle joint [N m].

        Returns
        -------
        tuple of float
            The state after the step (θb, θp, θ̇b, θ̇p) [rad, rad/s].
        """
        if not (math.isfinite(h) and h > 0.0):
            raise ValueError(f"step size h must be > 0 s, got {h!r}")
        if not math.isfinite(tau):
            raise ValueError(f"input tau must be finite, got {tau!r}")
        if not math.isfinite(tau_d):
            raise ValueError(f"input tau_d must be finite, got {tau_d!r}")
        n, dt = self.substeps(h)
        status, x, at_b, at_p = self._step(self.constants, self.limit_code, self._x, self._at[0], self._at[1], n,
                                             dt, float(tau), float(tau_d))
        if status == kernels.EVENTS:
            raise RuntimeError(f"more than {kernels.MAX_EVENTS_PER_SUBSTEP} limit events in one sub-step of "
                               f"{dt!r} s")
        if status == kernels.NONFINITE:
            raise ValueError(f"the state became non-finite within a sub-step of {dt!r} s from {x!r}")
        self._x, self._at = x, [at_b, at_p]
        self._update_hysteresis()
        return self._x

    def substeps(self, h: float) -> tuple[int, float]:
        """(n, h/n): the equal RK4 sub-steps of a step h, n = ceil(h/max_substep); ValueError above the bound."""
        n = max(1, math.ceil(h / self.max_substep - RATIO_TOL))
        if n > MAX_SUBSTEPS_PER_STEP:
            raise ValueError(f"a step of {h!r} s would need {n} RK4 sub-steps of at most max_substep = "
                             f"{self.max_substep!r} s; at most {MAX_SUBSTEPS_PER_STEP} are allowed per step")
        return n, h / n

    def _update_hysteresis(self) -> None:
        p = self.params
        for j in (0, 1):
            lim, theta = self._lims[j], self._x[j]
            if theta >= lim - p.hyst_on:
                self._hyst[j] = 1
            elif theta <= -lim + p.hyst_on:
                self._hyst[j] = -1
            elif abs(theta) < lim - p.hyst_off:
                self._hyst[j] = 0

