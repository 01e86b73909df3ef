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

from plant.parameterset import ParameterSet
from plant.parameterset import parameter as _p

from .sampling import check_step, sample_instants

#: The rate estimators and their Integer codes in Sensors.fmu.
RATE_ESTIMATORS = {"true": 0, "difference": 1, "gyro": 2, "gyro_filtered": 3}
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


def _splitmix64(z: int) -> int:
    z = (z + 0x9E3779B97F4A7C15) & _MASK
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
    return z ^ (z >> 31)


def gaussian(seed: int, n: int, channel: int) -> float:
    """The standard normal draw of ``channel`` at sample ``n`` for ``seed`` (splitmix64, Box–Muller).

    Parameters
    ----------
    seed : int
        The seed, 0 … 2³¹ − 1.
    n : int
        The sample index, ≥ 0.
    channel : int
        POT, IMU, DRIFT or GYRO.

    Returns
    -------
    float
        A draw of N(0, 1); the same arguments give the same number.
    """
    key = _splitmix64(_splitmix64(seed) ^ ((n << 2) | channel))
    u1 = ((key >> 11) + 1) / 2.0**53          # (0, 1]
    u2 = (_splitmix64(key) >> 11) / 2.0**53   # [0, 1)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


class Sensors:
    """The measured angles and the estimated rates of the plant's state, sampled at n·T and held."""

    def __init__(self, params: SensorParams | None = None):
        self.params = params if params is not None else SensorParams()
        T, tf = self.params.sample_period, self.params.filter_time
        #: a = e^(−T/T_f): Eq. 3.37's low-pass over one held sample (0 without a filter)
        self.filter_coefficient = math.exp(-T / tf) if tf > 0.0 else 0.0
        self._passes_through = self.params.passes_through
        self.reset()

    def reset(self) -> None:
        """Back to before the first sample: no measurement yet, the drift at the bias."""
        self.outputs = (0.0, 0.0, 0.0, 0.0)   # theta_b_m, theta_p_m, omega_b_m, omega_p_m
        self._n_next = 0
        self._bias = self.params.imu_bias
        self._last = (math.nan, math.nan)      # the measured angles of the sample before
        self._filtered = (0.0, 0.0)
        self._queue: list[tuple[float, float, float, float]] = []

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
        """Measure the state x at sample n (t = n·T).

        Parameters
        ----------
        n : int
            The sample index.
        x : sequence of float
            The plant's (θb, θp, θ̇b, θ̇p) [rad, rad/s].

        Returns
        -------
        tuple of float
            The outputs after this sample (the delayed measurement).
        """
        p = self.params
        if self._passes_through:
            self.outputs = (x[0], x[1], x[2], x[3])
            return self.outputs
        theta_p = x[1] if p.pot_noise == 0.0 else x[1] + p.pot_noise * gaussian(p.seed, n, POT)
        if p.pot_resolution > 0.0:
            theta_p = p.pot_resolution * round(theta_p / p.pot_resolution)
        if n > 0 and p.imu_drift > 0.0:
            self._bias += p.imu_drift * math.sqrt(p.sample_period) * gaussian(p.seed, n, DRIFT)
        theta_b = x[0] + self._bias
        if p.imu_noise > 0.0:
            theta_b += p.imu_noise * gaussian(p.seed, n, IMU)
        rates = (x[2], x[3]) if p.rate_estimator == "true" else self._estimate(n, x, theta_b, theta_p)
        self._last = (theta_b, theta_p)
        measured = (theta_b, theta_p, *rates)
        if p.delay == 0:
            self.outputs = measured
        else:
            if not self._queue:
                self._queue = [measured] * p.delay
            self._queue.append(measured)
            self.outputs = self._queue.pop(0)
        return self.outputs

    def _estimate(self, n, x, theta_b, theta_p):
        """Eq. 3.36-3.37 on the measured angles; the gyro's θ̇b for ``gyro``, filtered for ``gyro_filtered``."""
        p = self.params
        prev_b, prev_p = self._last if n > 0 and math.isfinite(self._last[0]) else (theta_b, theta_p)
        raw = ((theta_b - prev_b) / p.sample_period, (theta_p - prev_p) / p.sample_period)
        if p.rate_estimator in ("gyro", "gyro_filtered"):
            gyro = x[2] + (p.gyro_noise * gaussian(p.seed, n, GYRO) if p.gyro_noise > 0.0 else 0.0)
            if p.rate_estimator == "gyro_filtered":
                raw = (gyro, raw[1])
        a = self.filter_coefficient
        self._filtered = (a * self._filtered[0] + (1.0 - a) * raw[0], a * self._filtered[1] + (1.0 - a) * raw[1])
        if p.rate_estimator == "gyro":
            return gyro, self._filtered[1]
        return self._filtered

    # ----- state ----------------------------------------------------------------------
    def get_state(self) -> tuple:
        """The numbers that, with the parameters, make the future: outputs, next sample, bias, last
        angles, filter states and the delay queue."""
        queue = tuple(v for m in self._queue for v in m)
        return (*self.outputs, self._n_next, self._bias, *self._last, *self._filtered, len(self._queue), *queue)

    def set_state(self, state) -> None:
        """Restore ``get_state``'s numbers; ValueError if they do not fit."""
        state = tuple(float(v) for v in state)
        if len(state) < 11 or len(state) != 11 + 4 * int(state[10]):
            raise ValueError(f"not a sensor state: {len(state)} numbers")
        self.outputs = state[0:4]
        self._n_next = int(state[4])
        self._bias = state[5]
        self._last = state[6:8]
        self._filtered = state[8:10]
        self._queue = [state[11 + 4 * i: 15 + 4 * i] for i in range(int(state[10]))]
