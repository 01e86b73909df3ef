"""A Python controller as a user writes one: full-state feedback tau_ref = -K x."""

#: The feedback gain [N m/rad, N m s/rad]: the tests write the one they compare against into their copy.
GAIN = (0.0, 0.0, 0.0, 0.0)


class PythonLqr:
    mode = 1

    def reset(self, params):
        self.params = params
        self.gain = GAIN

    def step(self, t, measurements):
        x = (measurements["theta_b"], measurements["theta_p"], measurements["omega_b"], measurements["omega_p"])
        return -sum(k * v for k, v in zip(self.gain, x, strict=True))
