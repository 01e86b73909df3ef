"""A controller FMU as a user writes one with pythonfmu, knowing nothing of acrobike: full-state feedback
tau_ref = -K x at its own communication step, which fails, hangs or gives NaN from a time on where FAULTS says
(for the tests of what the loop does then)."""

import math
import time

from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real

#: The feedback gain [N m/rad, N m s/rad]: the tests write the one they compare against into their copy.
GAIN = (0.0, 0.0, 0.0, 0.0)
#: From when on a step fails, hangs or gives NaN [s] (never when negative): the tests write their own.
FAULTS = {"fail_at": -1.0, "hang_at": -1.0, "nan_at": -1.0}


class LqrController(Fmi2Slave):
    author = "a user"
    description = "tau_ref = -K x"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=5.0, step_size=0.001)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.theta_b = self.theta_p = self.omega_b = self.omega_p = 0.0
        self.tau_ref = 0.0
        self.mode = 1
        self.k_theta_b, self.k_theta_p, self.k_omega_b, self.k_omega_p = GAIN
        self.fail_at, self.hang_at, self.nan_at = FAULTS["fail_at"], FAULTS["hang_at"], FAULTS["nan_at"]
        for name in ("theta_b", "theta_p", "omega_b", "omega_p"):
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        self.register_variable(Real("tau_ref", causality=Fmi2Causality.output))
        self.register_variable(Integer("mode", causality=Fmi2Causality.output, variability=Fmi2Variability.discrete))
        for name in ("k_theta_b", "k_theta_p", "k_omega_b", "k_omega_p", "fail_at", "hang_at", "nan_at"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))

    def do_step(self, current_time, step_size):
        if 0.0 <= self.fail_at <= current_time:
            return False
        if 0.0 <= self.hang_at <= current_time:
            time.sleep(3600.0)
        self.tau_ref = -(self.k_theta_b * self.theta_b + self.k_theta_p * self.theta_p
                         + self.k_omega_b * self.omega_b + self.k_omega_p * self.omega_p)
        if 0.0 <= self.nan_at <= current_time:
            self.tau_ref = math.nan
        return True
