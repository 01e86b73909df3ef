"""The supervisor: swing-up law or LQR balance, sampled with a fixed period (thesis Sec. 4.1.4, 4.1.7)."""

from __future__ import annotations

import functools
import math

import numpy as np

from plant import Acrobot, PlantParams
from plant.kernel import kernel

from . import laws, throw, tracking
from .laws import MODE_BALANCE, MODE_SWING_UP_1, MODE_SWING_UP_2, controller_constants
from .lqr import pfl_lqr, upright_lqr
from .params import ControllerParams
from .sampling import check_step, sample_instants
from .throw import LearnedThrow, redesign
from .tracking import OptimalTracking

__all__ = ["MODE_BALANCE", "MODE_SWING_UP_1", "MODE_SWING_UP_2", "Supervisor"]


@functools.lru_cache(maxsize=256)
def _designed(model_params: PlantParams, design: str, q: float, r: float,
              sample_period: float | None) -> tuple[float, float, float, float]:
    """The LQR gain of ``design`` (upright or pfl) for a plant model, continuous (``sample_period``
    None) or for the sampled loop, designed once per process."""
    K = (upright_lqr if design == "upright" else pfl_lqr)(Acrobot(model_params), q, r, sample_period)[0]
    return tuple(float(k) for k in K.ravel())


#: the memory and the plan ``strategy_law`` takes for the strategies that have none
NO_MEMORY = np.zeros(0)
NO_PLAN = np.zeros((0, tracking.PLAN_COLUMNS))


@kernel
def strategy_law(C, memory, plan, t, x, engaged):
    """(τ [N m], mode, LQR engaged) at the sample instant t [s], state x, of every strategy: the learned throw
    (its memory, controller.throw), the optimal tracker (its memory and plan, controller.tracking) and those of
    controller.laws.law."""
    if C.strategy == laws.LEARNED_THROW:
        balancing, tau = throw.sample(C, memory, t, x)
        return tau, (MODE_BALANCE if balancing else MODE_SWING_UP_1), balancing
    if C.strategy == laws.OPTIMAL_TRACKING:
        balancing, tau = tracking.track(C, memory, plan, t, x)
        return tau, (MODE_BALANCE if balancing else MODE_SWING_UP_1), balancing
    return laws.law(C, x, engaged)


class Supervisor:
    """Discrete-time controller: samples the state at t = n·T, holds τ_ref in between.

    Balance/swing-up switching follows the listing ``hysteresis``: LQR engages when
    |θb| ≤ roa_b and |θp| ≤ roa_p, and stays engaged while |θb| ≤ β1 and |θp| ≤ β2
    (angles wrapped to (−π, π]); with ``balance`` off it never engages. Strategy ``lqr`` and
    ``pfl_lqr`` balance all the time. Strategy ``learned_throw`` is ``controller.throw.LearnedThrow``,
    which catches with its own LQR on the approach curve and identifies the plant as it goes. Strategy
    ``optimal_tracking`` is ``controller.tracking.OptimalTracking``: the shipped optimal swing-up flown by a
    time-varying LQR, then this LQR.

    The LQR gains are designed from the model (scipy's Riccati solvers, designs cached per
    process), continuous or, with ``lqr_discrete``, for the loop sampled at ``sample_period``,
    unless the parameters give them.

    Parameters
    ----------
    params : ControllerParams
    model_params : PlantParams
        The controller's model of the plant (gains, energy, PFL torque are computed from it).
    trajectory : controller.tracking.Trajectory, optional
        The plan ``optimal_tracking`` flies; the shipped one by default.
    """

    def __init__(self, params: ControllerParams | None = None, model_params: PlantParams | None = None,
                 trajectory=None) -> None:
        self.params = params if params is not None else ControllerParams()
        self.model = Acrobot(model_params if model_params is not None else PlantParams())
        c = self.params
        p = self.model.params
        period = c.sample_period if c.lqr_discrete else None
        self.K = c.K if c.K is not None else _designed(p, "upright", c.lqr_q, c.lqr_r, period)
        self.K_pfl = c.K_pfl if c.K_pfl is not None else _designed(p, "pfl", c.pfl_lqr_q, c.pfl_lqr_r, period)
        K_throw = (math.nan,) * 4
        if c.strategy == "learned_throw":
            ok, *K_throw = redesign(self.model.constants, c.lqr_q, c.lqr_r, c.sample_period)
            if not ok:
                raise ValueError("the learned throw's balance design failed on the controller's model")
        #: the laws' constants (controller.laws)
        self.constants = controller_constants(self.model, c, self.K, self.K_pfl, K_throw)
        self.throw = LearnedThrow(self.constants) if c.strategy == "learned_throw" else None
        self.tracking = (OptimalTracking(c, self.model, self.constants, trajectory)
                         if c.strategy == "optimal_tracking" else None)
        #: the strategy's own stateful law (LearnedThrow or OptimalTracking), None for the others
        self.law = self.throw if self.throw is not None else self.tracking
        #: what ``strategy_law`` reads and writes besides the constants: the law's memory and plan
        self.memory = self.throw.state if self.throw is not None else \
            self.tracking.memory if self.tracking is not None else NO_MEMORY
        self.plan = self.tracking.plan if self.tracking is not None else NO_PLAN
        self.reset()

    def reset(self) -> None:
        """Back to the state before the first sample: mode 0, torque 0, LQR not engaged, the learned throw's
        memory cleared."""
        self.tau_ref = 0.0
        self.mode = 0
        self.lqr_engaged = False
        self.lqr_first_time = math.nan
        self._n_next = 0
        if self.law is not None:
            self.law.reset()

    # ----- sampling -----------------------------------------------------------------
    def do_step(self, t: float, h: float, x) -> float:
        """Advance over [t, t+h) with the inputs x held: sample at every instant n·T in it.

        Any step length works: a step shorter than T samples at most once, a longer one at each
        sample instant it spans, all with the same held x (a host that steps at its output
        interval). The output is the τ_ref of the last sample, held. At most
        ``MAX_SAMPLES_PER_STEP`` samples per step (ValueError). Returns τ_ref. [N m]

        Parameters
        ----------
        t : float
            Start of the step [s].
        h : float
            Its length [s].
        x : sequence of float
            (θb, θp, θ̇b, θ̇p) [rad, rad/s].

        Returns
        -------
        float
        """
        T = self.params.sample_period
        instants = sample_instants(t, h, T, self._n_next, x)
        for n in instants:
            self.sample(n * T, x)
        self._n_next = max(self._n_next, instants.stop)
        return self.tau_ref

    def check_step(self, h: float) -> None:
        """ValueError if the first step of length h, from t = 0, would span more than ``MAX_SAMPLES_PER_STEP``."""
        check_step(h, self.params.sample_period)

    def sample(self, t: float, x) -> float:
        """Compute τ_ref from the state x at sample time t and update the mode. [N m]

        Parameters
        ----------
        t : float
            The sample instant [s].
        x : sequence of float
            (θb, θp, θ̇b, θ̇p) [rad, rad/s].

        Returns
        -------
        float
        """
        s = self.params.strategy
        tau, mode, self.lqr_engaged = strategy_law(self.constants, self.memory, self.plan, t,
                                                   (float(x[0]), float(x[1]), float(x[2]), float(x[3])),
                                                   self.lqr_engaged)
        if mode == MODE_BALANCE and math.isnan(self.lqr_first_time):
            self.lqr_first_time = t
        limited = laws.limited(self.constants, tau)
        if math.isnan(limited):
            raise ValueError(f"control law {s!r} gave a non-finite torque {tau!r} at state {tuple(x)!r}")
        self.mode = mode
        self.tau_ref = limited
        return limited

    # ----- state save/restore -------------------------------------------------------
    def get_state(self) -> tuple:
        """The numbers that, with the parameters, make the future: τ_ref, mode, engaged, first LQR time,
        next sample, then the learned throw's (``LearnedThrow.get_state``) or the tracker's
        (``OptimalTracking.get_state``) for those strategies."""
        own = (self.tau_ref, self.mode, self.lqr_engaged, self.lqr_first_time, self._n_next)
        return own + (self.law.get_state() if self.law is not None else ())

    def set_state(self, state: tuple) -> None:
        """Restore ``get_state``'s numbers; ValueError if their count does not fit the strategy."""
        expected = 5 + (len(self.law.get_state()) if self.law is not None else 0)
        if len(state) != expected:
            raise ValueError(f"a {self.params.strategy} supervisor state has {expected} numbers, got {len(state)}")
        if self.law is not None:
            self.law.set_state(state[5:])
        self.tau_ref, self.mode, self.lqr_engaged, self.lqr_first_time, self._n_next = (
            float(state[0]), int(state[1]), bool(state[2]), float(state[3]), int(state[4]))
