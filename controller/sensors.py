"""Sensors and state estimation: what the controller sees of the plant (thesis Sec. 2.2, 3.9.4).

The pendulum angle comes from a potentiometer on the frame (relative to the frame, Sec. 2.2):
white noise, then quantised to its resolution. The bicycle tilt is the IMU's roll (Eq. 2.1): white
noise, a constant bias and a bias that drifts as a random walk (the drift of Sec. 2.2.1). The rates
are one of

* ``true``: the plant's rates, untouched;
* ``difference``: the measured angles differenced over one sample, Ω̂ = (θ(k) − θ(k−1))/T
  (Eq. 3.36), through the low-pass 1/(1 + T_f·s) (Eq. 3.37, exact for a held input);
* ``gyro``: the IMU's rate gyro for θ̇b (white noise), the difference estimate for θ̇p;
* ``gyro_filtered``: the gyro's θ̇b through the same low-pass as the difference estimate of θ̇p, so
  that both rates lag by T_f (the balance needs equal lags, docs/sensors.md).

Everything is sampled at the instants n·T and held in between, as the Supervisor samples; a
transport delay of d samples outputs the measurement of d samples earlier (the first measurement
until then). The noise is counter-based: the draw of channel c at sample n is a function of
(seed, n, c) alone (splitmix64, Box–Muller), so a run is reproduced from its seed by any path and
the state is a handful of floats. With every noise, bias and drift at zero, no quantisation, the
``true`` rates and no delay, the outputs are the inputs at the sample instants, bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from plant.kernel import kernel
from plant.parameterset import ParameterSet
from plant.parameterset import parameter as _p

from .sampling import check_step, sample_instants

#: The rate estimators and their Integer codes in Sensors.fmu.
RATE_ESTIMATORS = {"true": 0, "difference": 1, "gyro": 2, "gyro_filtered": 3}
RATES_TRUE, RATES_GYRO, RATES_GYRO_FILTERED = (RATE_ESTIMATORS[k] for k in ("true", "gyro", "gyro_filtered"))
#: Noise channels (the c of a draw).
POT, IMU, DRIFT, GYRO = range(4)
_MASK = (1 << 64) - 1


@dataclass(frozen=True)
class SensorParams(ParameterSet):
    """The sensors on the bicycle and the rate estimator; every noise, bias and delay 0 by default."""

    KIND = "sensor"

    sample_period: float = _p(1e-3, "s", "sample period of the measurements and the estimator",
                              "Sec. 3.9.4 (T_samp of Eq. 3.36)", (1e-6, 1.0))
    pot_resolution: float = _p(0.0, "rad", "potentiometer resolution (quantisation step), 0: none",
                               "Sec. 2.2", (0.0, 0.1))
    pot_noise: float = _p(0.0, "rad", "potentiometer white noise, standard deviation", "Sec. 2.2", (0.0, 0.1))
    imu_noise: float = _p(0.0, "rad", "IMU roll white noise, standard deviation", "Sec. 2.2, Eq. 2.1", (0.0, 0.1))
    imu_bias: float = _p(0.0, "rad", "IMU roll bias at t = 0", "Sec. 2.2.1", (-0.1, 0.1))
    imu_drift: float = _p(0.0, "rad", "IMU bias drift: the random-walk bias's standard deviation after 1 s "
                          "(it grows with √t; numerically the rate in rad/√s)", "Sec. 2.2.1", (0.0, 0.1))
    gyro_noise: float = _p(0.0, "rad/s", "rate gyro white noise, standard deviation (rate_estimator gyro, "
                           "gyro_filtered)",
                           "Sec. 2.2.1", (0.0, 10.0))
    rate_estimator: str = _p("true", "", "rates: true, difference (Eq. 3.36-3.37), gyro (θ̇b from the gyro) or "
                             "gyro_filtered (the gyro through the low-pass too)",
                             "Sec. 3.9.4")
    filter_time: float = _p(0.0, "s", "low-pass time constant T_f of the difference estimate, 0: none",
                            "Eq. 3.37", (0.0, 10.0))
    delay: int = _p(0, "", "transport delay in samples", "our choice", (0, 1000))
    seed: int = _p(0, "", "seed of the noise", "our choice", (0, 2**31 - 1))

    def __post_init__(self) -> None:
        if self.rate_estimator not in RATE_ESTIMATORS:
            raise ValueError(f"sensor rate_estimator must be one of {', '.join(RATE_ESTIMATORS)}, "
                             f"got {self.rate_estimator!r}")
        for name in ("delay", "seed"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) and not float(value).is_integer():
                raise ValueError(f"sensor parameter {name} must be an integer, got {value!r}")
            object.__setattr__(self, name, int(value))
        for name, _, unit, _, _, lo, hi in self.field_info():
            value = getattr(self, name)
            if lo is not None and (isinstance(value, bool) or not lo <= value <= hi):
                raise ValueError(f"sensor parameter {name} = {value!r} {unit} is outside its bounds [{lo!r}, {hi!r}]")

    @property
    def passes_through(self) -> bool:
        """Whether the outputs are the inputs at the sample instants (no noise, bias, quantisation,
        estimation or delay)."""
        return (self.pot_resolution == self.pot_noise == self.imu_noise == self.imu_bias == self.imu_drift == 0.0
                and self.rate_estimator == "true" and self.delay == 0)


class SensorConstants(NamedTuple):
    """The sensors' numbers as the kernels read them (``SensorParams``, the estimator as its code)."""

    sample_period: float
    pot_resolution: float
    pot_noise: float
    imu_noise: float
    imu_bias: float
    imu_drift: float
    gyro_noise: float
    rate_estimator: float
    filter_coefficient: float
    """a = e^(−T/T_f), Eq. 3.37's low-pass over one held sample (0 without a filter)"""
    delay: float
    seed: float
    passes_through: float


@kernel
def splitmix64(z):
    """The splitmix64 mix of a 64-bit unsigned integer (Python ints, wrapped by the masks; the batch engine
    compiles its unsigned 64-bit form, orchestrator.engines.jit)."""
    z = (z + 0x9E3779B97F4A7C15) & _MASK
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
    return z ^ (z >> 31)


@kernel
def gaussian(seed, n, channel):
    """The standard normal draw of ``channel`` at sample ``n`` for ``seed`` (splitmix64, Box–Muller): a
    function of its arguments alone. seed 0 … 2³¹ − 1, n ≥ 0, channel POT, IMU, DRIFT or GYRO."""
    key = splitmix64(splitmix64(seed) ^ ((n << 2) | channel))
    u1 = ((key >> 11) + 1) / 2.0**53          # (0, 1]
    u2 = (splitmix64(key) >> 11) / 2.0**53   # [0, 1)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@kernel
def initial_state(S):
    """The state before the first sample: (outputs, bias, last measured angles, filtered rates, samples taken)."""
    return (0.0, 0.0, 0.0, 0.0), S.imu_bias, (math.nan, math.nan), (0.0, 0.0), 0


@kernel
def measure(S, n, x, state, ring):
    """The sample n (t = n·T) of the plant's state x: the new state, whose outputs are the measurement of
    ``delay`` samples before (the first until then). ``ring`` (delay + 1 rows of 4) holds the delayed
    measurements."""
    outputs, bias, last, filtered, taken = state
    if S.passes_through:
        return (x[0], x[1], x[2], x[3]), bias, last, filtered, taken + 1
    seed = int(S.seed)
    theta_p = x[1] if S.pot_noise == 0.0 else x[1] + S.pot_noise * gaussian(seed, n, POT)
    if S.pot_resolution > 0.0:
        theta_p = S.pot_resolution * round(theta_p / S.pot_resolution)
    if n > 0 and S.imu_drift > 0.0:
        bias += S.imu_drift * math.sqrt(S.sample_period) * gaussian(seed, n, DRIFT)
    theta_b = x[0] + bias
    if S.imu_noise > 0.0:
        theta_b += S.imu_noise * gaussian(seed, n, IMU)
    if S.rate_estimator == RATES_TRUE:
        rate_b, rate_p = x[2], x[3]
    else:     # Eq. 3.36-3.37 on the measured angles; the gyro's θ̇b for gyro, filtered for gyro_filtered
        prev_b, prev_p = last if n > 0 and math.isfinite(last[0]) else (theta_b, theta_p)
        raw_b, raw_p = (theta_b - prev_b) / S.sample_period, (theta_p - prev_p) / S.sample_period
        gyro = 0.0
        if S.rate_estimator == RATES_GYRO or S.rate_estimator == RATES_GYRO_FILTERED:
            gyro = x[2] + (S.gyro_noise * gaussian(seed, n, GYRO) if S.gyro_noise > 0.0 else 0.0)
            if S.rate_estimator == RATES_GYRO_FILTERED:
                raw_b = gyro
        a = S.filter_coefficient
        filtered = (a * filtered[0] + (1.0 - a) * raw_b, a * filtered[1] + (1.0 - a) * raw_p)
        rate_b, rate_p = filtered
        if S.rate_estimator == RATES_GYRO:
            rate_b = gyro
    last = (theta_b, theta_p)
    delay = int(S.delay)
    if delay == 0:
        return (theta_b, theta_p, rate_b, rate_p), bias, last, filtered, taken + 1
    slot = taken % (delay + 1)
    ring[slot, 0], ring[slot, 1], ring[slot, 2], ring[slot, 3] = theta_b, theta_p, rate_b, rate_p
    out = 0 if taken < delay else (taken + 1) % (delay + 1)   # the sample of ``delay`` samples before
    return (ring[out, 0], ring[out, 1], ring[out, 2], ring[out, 3]), bias, last, filtered, taken + 1


class Sensors:
    """The measured angles and the estimated rates of the plant's state, sampled at n·T and held."""

    def __init__(self, params: SensorParams | None = None):
        self.params = params if params is not None else SensorParams()
        p = self.params
        T, tf = p.sample_period, p.filter_time
        #: the kernels' constants (``measure``); a = e^(−T/T_f) is Eq. 3.37's low-pass over one held sample
        #: (0 without a filter)
        self.constants = SensorConstants(
            p.sample_period, p.pot_resolution, p.pot_noise, p.imu_noise, p.imu_bias, p.imu_drift, p.gyro_noise,
            float(RATE_ESTIMATORS[p.rate_estimator]), math.exp(-T / tf) if tf > 0.0 else 0.0, float(p.delay),
            float(p.seed), float(p.passes_through))
        self.reset()

    def reset(self) -> None:
        """Back to before the first sample: no measurement yet, the drift at the bias."""
        self.state = initial_state(self.constants)
        self.ring = np.zeros((self.params.delay + 1, 4))
        self._n_next = 0

    @property
    def outputs(self) -> tuple[float, float, float, float]:
        """(θb, θp, θ̇b, θ̇p) as the controller sees them [rad, rad/s]."""
        return self.state[0]

    # ----- sampling -----------------------------------------------------------------
    def do_step(self, t: float, h: float, x) -> tuple[float, float, float, float]:
        """Measure at every instant n·T in [t, t + h) with the inputs x held, and hold the last.

        Parameters
        ----------
        t : float
            Start of the step [s].
        h : float
            Its length [s].
        x : sequence of float
            The plant's (θb, θp, θ̇b, θ̇p) [rad, rad/s].

        Returns
        -------
        tuple of float
            (θb, θp, θ̇b, θ̇p) as the controller sees them [rad, rad/s].
        """
        instants = sample_instants(t, h, self.params.sample_period, self._n_next, x)
        for n in instants:
            self.sample(n, x)
        self._n_next = max(self._n_next, instants.stop)
        return self.outputs

    def check_step(self, h: float) -> None:
        """ValueError if the first step of length h would span more than ``MAX_SAMPLES_PER_STEP`` samples."""
        check_step(h, self.params.sample_period)

    def sample(self, n: int, x) -> tuple[float, float, float, float]:
        """Measure the state x at sample n (t = n·T) (``measure``). Returns the outputs after it (the delayed
        measurement) [rad, rad/s]."""
        self.state = measure(self.constants, n, (float(x[0]), float(x[1]), float(x[2]), float(x[3])), self.state,
                             self.ring)
        return self.outputs

    # ----- state ----------------------------------------------------------------------
    def get_state(self) -> tuple:
        """The numbers that, with the parameters, make the future: outputs, next sample, bias, last
        angles, filter states, samples taken and the delay's ring."""
        outputs, bias, last, filtered, taken = self.state
        return (*outputs, self._n_next, bias, *last, *filtered, taken, *self.ring.ravel().tolist())

    def set_state(self, state) -> None:
        """Restore ``get_state``'s numbers; ValueError if they do not fit."""
        state = tuple(float(v) for v in state)
        size = self.ring.size
        if len(state) != 11 + size or state[10] < 0 or not state[10].is_integer():
            raise ValueError(f"not a sensor state: {len(state)} numbers, expected {11 + size}")
        self.state = (state[0:4], state[5], state[6:8], state[8:10], int(state[10]))
        self._n_next = int(state[4])
        self.ring = np.array(state[11:]).reshape(self.ring.shape)
