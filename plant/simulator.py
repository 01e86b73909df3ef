"""Fixed-step simulation of the limited Acrobot with located limit crossings."""

from __future__ import annotations

import math

from .dynamics import Acrobot
from .limits import LIMIT_LAWS, LIMIT_MODELS
from .params import PlantParams
from .tolerances import RATIO_TOL

_MAX_EVENTS_PER_SUBSTEP = 8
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
    """

    def __init__(self, params: PlantParams | None = None, limit_model: str = "thesis", max_substep: float = 1e-4):
        if limit_model not in LIMIT_MODELS:
            raise ValueError(f"unknown limit_model {limit_model!r}; choose one of {', '.join(LIMIT_MODELS)}")
        lo, hi = MAX_SUBSTEP_BOUNDS
        if not lo <= max_substep <= hi:
            raise ValueError(f"plant parameter max_substep = {max_substep!r} s is outside its bounds [{lo!r}, {hi!r}]")
        self.params = params if params is not None else PlantParams()
        self.model = Acrobot(self.params)
        self.limit_model = limit_model
        self.max_substep = max_substep
        self._limited = limit_model != "none"
        if self._limited:
            self._acc_law, self._release_law, self._impact_law = LIMIT_LAWS[limit_model]
        self._lims = (self.params.theta_b_lim, self.params.theta_p_lim)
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
        if self._limited:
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
                wb, wp = self._impact_law(self.model, x, self._at[0], self._at[1], 0, 0)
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
        tau, tau_d = float(tau), float(tau_d)
        for _ in range(n):
            if self._limited:
                self._substep_limited(dt, tau, tau_d)
            else:
                self._x = self._rk4(self._x, dt, tau, tau_d, None)
        self._update_hysteresis()
        return self._x

    def substeps(self, h: float) -> tuple[int, float]:
        """(n, h/n): the equal RK4 sub-steps of a step h, n = ceil(h/max_substep); ValueError above the bound."""
        n = max(1, math.ceil(h / self.max_substep - RATIO_TOL))
        if n > MAX_SUBSTEPS_PER_STEP:
            raise ValueError(f"a step of {h!r} s would need {n} RK4 sub-steps of at most max_substep = "
                             f"{self.max_substep!r} s; at most {MAX_SUBSTEPS_PER_STEP} are allowed per step")
        return n, h / n

    def _deriv(self, x, tau, tau_d):
        at_b, at_p = self._at
        if at_b or at_p:
            ab, ap = self._acc_law(self.model, x, tau, tau_d, at_b, at_p)
            return (0.0 if at_b else x[2]), (0.0 if at_p else x[3]), ab, ap
        wb, wp = x[2], x[3]
        ab, ap = self.model.accelerations(x, tau, tau_d)
        return wb, wp, ab, ap

    def _rk4(self, x, h, tau, tau_d, k1):
        f = self._deriv if self._limited else self.model.derivative
        if k1 is None:
            k1 = f(x, tau, tau_d)
        hh = 0.5 * h
        x0, x1, x2, x3 = x
        k2 = f((x0 + hh * k1[0], x1 + hh * k1[1], x2 + hh * k1[2], x3 + hh * k1[3]), tau, tau_d)
        k3 = f((x0 + hh * k2[0], x1 + hh * k2[1], x2 + hh * k2[2], x3 + hh * k2[3]), tau, tau_d)
        k4 = f((x0 + h * k3[0], x1 + h * k3[1], x2 + h * k3[2], x3 + h * k3[3]), tau, tau_d)
        h6 = h / 6.0
        return (
            x0 + h6 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
            x1 + h6 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
            x2 + h6 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
            x3 + h6 * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]),
        )

    def _substep_limited(self, dt: float, tau: float, tau_d: float) -> None:
        remaining = dt
        may_release = True
        for _ in range(_MAX_EVENTS_PER_SUBSTEP):
            held = tuple(self._at)
            if may_release and (held[0] or held[1]):
                self._at = list(self._release_law(self.model, self._x, tau, tau_d, held[0], held[1]))
            x0 = self._x
            f0 = self._deriv(x0, tau, tau_d)
            x1 = self._rk4(x0, remaining, tau, tau_d, f0)
            hit = self._first_crossing(x0, f0, x1, remaining, tau, tau_d)
            if hit is None:
                self._x = x1
                return
            s, j, side = hit
            if s == 0.0 and held[j] == side:
                # released, but its path turns back into the stop at once: it stays for this sub-step
                self._at = list(held)
                may_release = False
                continue
            xc = list(self._rk4(x0, s, tau, tau_d, f0)) if s > 0.0 else list(x0)
            xc[j] = side * self._lims[j]
            hit_b, hit_p = (side, 0) if j == 0 else (0, side)
            wb, wp = self._impact_law(self.model, xc, hit_b, hit_p, self._at[0], self._at[1])
            self._x = (xc[0], xc[1], wb, wp)
            self._at[j] = side
            other = 1 - j
            if self._at[other] and self._x[2 + other] != 0.0:
                self._at[other] = 0  # the impact's impulse lifted the other link off its stop
            remaining -= s
            if remaining <= dt * 1e-12:
                return
        raise RuntimeError(f"more than {_MAX_EVENTS_PER_SUBSTEP} limit events in one sub-step of {dt!r} s")

    def _first_crossing(self, x0, f0, x1, T, tau, tau_d):
        """Earliest (s, link, side) at which a free link reaches its limit within [0, T], else None."""
        best = None
        f1 = None
        for j in (0, 1):
            if self._at[j]:
                continue
            lim = self._lims[j]
            p0, p1 = x0[j], x1[j]
            margin = (abs(x0[j + 2]) + abs(x1[j + 2])) * T
            if abs(p1) < lim - margin and abs(p0) < lim - margin:
                continue
            if not math.isfinite(x1[0] + x1[1] + x1[2] + x1[3]):  # NaN or inf never pass the test above
                raise ValueError(f"the state became non-finite within a sub-step of {T!r} s: {x1!r}")
            if f1 is None:
                f1 = self._deriv(x1, tau, tau_d)
            for side in (1, -1):
                t = _hermite_crossing(p0, f0[j] * T, p1, f1[j] * T, side * lim, side)
                if t is not None and (best is None or t * T < best[0]):
                    best = (t * T, j, side)
        return best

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


def _derivative_roots(a: float, b: float, c: float) -> tuple[float, ...]:
    """Real roots of the cubic's derivative 3a·t² + 2b·t + c (the stable quadratic formula)."""
    if a != 0.0:
        disc = b * b - 3.0 * a * c
        if disc < 0.0:
            return ()
        q = -(b + math.copysign(math.sqrt(disc), b))
        return (q / (3.0 * a), c / q) if q != 0.0 else (0.0,)
    if b != 0.0:
        return (-c / (2.0 * b),)
    return ()


def _hermite_crossing(p0: float, d0: float, p1: float, d1: float, level: float, side: int) -> float | None:
    """Smallest t in [0, 1] at which the cubic Hermite p(t) (p(0)=p0, p'(0)=d0, p(1)=p1, p'(1)=d1)
    reaches ``level`` from inside (side·(p − level) < 0 before), or None if it stays inside.

    Between consecutive critical points the cubic is monotonic, so the first sign change of
    g = side·(p − level) on the ordered points {0, critical points, 1} brackets the crossing.
    A path that starts on the level and does not come inside first gives t = 0.
    """
    a = 2.0 * p0 + d0 - 2.0 * p1 + d1
    b = -3.0 * p0 - 2.0 * d0 + 3.0 * p1 - d1
    c = d0
    d = p0 - level

    def g(t: float) -> float:
        return side * (((a * t + b) * t + c) * t + d)

    points = [0.0] + [t for t in _derivative_roots(a, b, c) if 0.0 < t < 1.0]
    points = sorted(points) + [1.0]
    values = [g(t) for t in points]
    if values[0] > 0.0:
        return 0.0
    inside = next((k for k, v in enumerate(values) if v < 0.0), None)
    if inside is None:
        return 0.0 if any(v > 0.0 for v in values) else None
    if inside > 0 and any(v > 0.0 for v in values[:inside]):
        return 0.0
    out = next((k for k in range(inside + 1, len(points)) if values[k] >= 0.0), None)
    if out is None:
        return None
    lo, hi = points[out - 1], points[out]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if g(mid) >= 0.0:
            hi = mid
        else:
            lo = mid
    return hi
