"""Stepping model of converter, DC motor and current controller (thesis Sec. 2.5)."""

from __future__ import annotations

import math
from typing import NamedTuple

from plant.tolerances import RATIO_TOL

from . import kernels
from .discretize import converter_armature_transition
from .kernels import DriveConstants
from .params import MotorParams

_STATE_LEN = 9
#: The most current-loop samples one ``step`` may span: no call runs unbounded.
MAX_SAMPLES_PER_STEP = 100_000


class DriveOutputs(NamedTuple):
    """Outputs at the end of a step."""

    tau: float
    """Torque at the pendulum joint R*(phi_m*i_a - k*omega_m), Eq. 2.3/2.6. [N m]"""
    i_a: float
    """Armature current. [A]"""
    v_a: float
    """Converter output (armature) voltage. [V]"""


class DCMotorDrive:
    """Converter, DC motor (Eq. 2.3-2.4) and current controller behind a lossless gear.

    Inputs, held constant over a step: ``tau_ref``, the torque wanted at the
    pendulum [N m], and ``omega_p``, the pendulum's relative speed [rad/s]; the
    motor turns at omega_m = R*omega_p. The rotor's inertia torque is not
    modelled here (see ``MotorParams.reflected_inertia``).

    Control, sampled at the instants n*T_s of the drive's own time (0 at reset)
    and held between samples:

    * reference i_ref = tau_ref/(R*phi_m) (Eq. 2.18 with Eq. 2.6), clipped to ±I_max;
    * ``"current"``: discrete PI, K_p and T_i by modulus optimum, plus the
      feed-forward phi_m*omega_m; anti-windup by back-calculation with tracking
      time T_s (the integrator absorbs the clipped part of the command);
    * ``"voltage"``: v_cmd = R_a*i_ref + phi_m*omega_m, Eq. 2.19 with the model values;
    * the feed-forward term is dropped in both modes when ``feed_forward`` is off.

    Current limit: the command is clamped so that the converter voltage v stays
    inside [phi_m*omega_m - R_a*I_max, phi_m*omega_m + R_a*I_max] until the next
    sample (v moves monotonically towards the held command, so only its value
    at the next sample has to be bounded). With v in that band,
    L_a di/dt <= R_a*(I_max - i) by Eq. 2.4, so |i_a| <= I_max at every instant
    while omega_m is constant. Speed changes move the band; the current can then
    exceed I_max by about phi_m*|d omega_m|*T_sigma/L_a before v catches up. The
    command is finally clipped to ±V_batt (battery DC link: braking allowed,
    Sec. 2.5.4); above ``omega_m_full_current`` the current falls short of I_max.

    Converter lag and armature are integrated exactly between samples.
    """

    def __init__(self, params: MotorParams):
        self.params = params
        p = params
        decay = math.exp(-p.T_s / p.T_sigma)
        #: the kernels' constants of this drive (motor.kernels)
        self.constants = DriveConstants(
            R=p.R, R_a=p.R_a, phi_m=p.phi_m, k=p.k, K_p=p.K_p, K_i=p.K_p * p.T_s / p.T_i, I_max=p.I_max,
            V_batt=p.V_batt, current_mode=1.0 if p.control_mode == "current" else 0.0,
            ff=1.0 if p.feed_forward else 0.0, band_gain=decay / (1.0 - decay))
        self._T_s = p.T_s
        self._transitions: dict[tuple[int, int], tuple[float, ...]] = {}
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self, omega_p: float = 0.0) -> None:
        """Time 0, zero current, converter at the induced voltage of omega_p (clipped to ±V_batt)."""
        self._n = 0  # completed sample intervals
        self._p, self._q = 0, 1  # phase within the interval, p/q of T_s
        D = self.constants
        self._omega_m = D.R * omega_p
        e = D.phi_m * self._omega_m
        self._v = min(max(e, -D.V_batt), D.V_batt)
        self._i = 0.0
        self._x = self._v - D.ff * e if D.current_mode else 0.0
        self._v_cmd = self._v
        self._i_ref = 0.0

    def get_state(self) -> tuple[float, ...]:
        """The whole internal state as a tuple of floats (for ``set_state``)."""
        return (
            float(self._n), float(self._p), float(self._q),
            self._v, self._i, self._x, self._v_cmd, self._i_ref, self._omega_m,
        )

    def set_state(self, s: tuple[float, ...]) -> None:
        """Restore a state returned by ``get_state``."""
        if len(s) != _STATE_LEN:
            raise ValueError(f"state must have {_STATE_LEN} entries, got {len(s)}")
        n, p, q = (int(x) for x in s[:3])
        if (n, p, q) != tuple(s[:3]) or n < 0 or q < 1 or not 0 <= p < q:
            raise ValueError(f"invalid time entries in state: {tuple(s[:3])}")
        self._n, self._p, self._q = n, p, q
        self._v, self._i, self._x, self._v_cmd, self._i_ref, self._omega_m = (
            float(x) for x in s[3:]
        )

    # ------------------------------------------------------------------ outputs
    @property
    def time(self) -> float:
        """Drive time since reset, (n + phase)*T_s. [s]"""
        return (self._n + self._p / self._q) * self._T_s

    @property
    def tau(self) -> float:
        """Pendulum torque R*(phi_m*i_a - k*omega_m), Eq. 2.3 and 2.6. [N m]"""
        return kernels.torque(self.constants, self._i, self._omega_m)

    @property
    def i_a(self) -> float:
        """Armature current. [A]"""
        return self._i

    @property
    def v_a(self) -> float:
        """Converter output voltage. [V]"""
        return self._v

    @property
    def omega_m(self) -> float:
        """Motor speed R*omega_p of the last step. [rad/s]"""
        return self._omega_m

    @property
    def i_ref(self) -> float:
        """Current reference after the ±I_max limit. [A]"""
        return self._i_ref

    @property
    def v_cmd(self) -> float:
        """Voltage command held since the last sample. [V]"""
        return self._v_cmd

    # ------------------------------------------------------------------ stepping
    def step(self, h: float, tau_ref: float, omega_p: float) -> DriveOutputs:
        """Advance by h with inputs held; h must be m*T_s or T_s/m (m integer, m*T_s at most
        ``MAX_SAMPLES_PER_STEP`` samples).

        Parameters
        ----------
        h : float
            Step length [s].
        tau_ref : float
            Torque reference at the pendulum [N m].
        omega_p : float
            Pendulum relative speed [rad/s].

        Returns
        -------
        DriveOutputs
            tau [N m], i_a [A] and v_a [V] at the end of the step.
        """
        num, den = self.step_ratio(h)
        D = self.constants
        self._omega_m = w_m = D.R * omega_p
        self._i_ref = kernels.current_reference(D, tau_ref)
        e = D.phi_m * w_m

        q = self._q if den == 1 else math.lcm(self._q, den)
        p = self._p * (q // self._q)
        remaining = num * (q // den)
        while remaining:
            if p == 0:
                self._v_cmd, self._x = kernels.command(D, self._i_ref, self._i, self._x, self._v, e)
            seg = min(remaining, q - p)
            self._v, self._i = kernels.advance(*self._transition(seg, q), self._v, self._i, self._v_cmd, e)
            p += seg
            remaining -= seg
            if p == q:
                p = 0
                self._n += 1
        g = math.gcd(p, q)
        self._p, self._q = p // g, q // g
        return DriveOutputs(self.tau, self._i, self._v)

    def step_ratio(self, h: float) -> tuple[int, int]:
        """h/T_s as (m, 1) or (1, m), m·T_s at most ``MAX_SAMPLES_PER_STEP`` samples; ValueError otherwise."""
        r = h / self._T_s
        if not (math.isfinite(r) and r > 0.0):
            raise ValueError(f"step h = {h!r} s must be finite and > 0")
        if r >= 1.0:
            m = round(r)
            if abs(r - m) <= RATIO_TOL * m:
                if m > MAX_SAMPLES_PER_STEP:
                    raise ValueError(f"a step of {h!r} s spans {m} current-loop samples of T_s = {self._T_s!r} s; "
                                     f"at most {MAX_SAMPLES_PER_STEP} are allowed per step")
                return m, 1
        else:
            m = round(1.0 / r)
            if abs(1.0 / r - m) <= RATIO_TOL * m:
                return 1, m
        raise ValueError(
            f"step h = {h!r} s is neither an integer multiple nor an integer fraction "
            f"of T_s = {self._T_s!r} s"
        )

    def step_constants(self, h: float) -> DriveConstants:
        """The constants of ``motor.kernels.step`` for steps of h: the transition over h or T_s and the
        step's samples and phases (ValueError if h is neither m·T_s nor T_s/m)."""
        samples, phases = self.step_ratio(h)
        a_vv, b_v, a_iv, a_ii, b_i, c_i = self._transition(1, phases)
        return self.constants._replace(a_vv=a_vv, b_v=b_v, a_iv=a_iv, a_ii=a_ii, b_i=b_i, c_i=c_i,
                                       samples=float(samples), phases=float(phases))

    def step_state(self) -> tuple:
        """The state as ``motor.kernels.step`` takes it, at a sample instant."""
        return (0, self._v, self._i, self._x, self._v_cmd, self._i_ref, self._omega_m)

    def _transition(self, seg: int, q: int) -> tuple[float, ...]:
        """Cached exact transition over seg/q of T_s."""
        g = math.gcd(seg, q)
        key = (seg // g, q // g)
        coeffs = self._transitions.get(key)
        if coeffs is None:
            p = self.params
            dt = key[0] * self._T_s / key[1]
            coeffs = converter_armature_transition(p.R_a, p.L_a, p.T_sigma, dt)
            self._transitions[key] = coeffs
        return coeffs
