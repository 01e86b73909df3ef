"""The balance criterion of a run, once: the batch engine applies it as it runs, ``sweeps.evaluate`` to a trace.

A run counts as *balanced* when, over its last ``BALANCE_WINDOW`` seconds, both angles stay within
``BALANCE_ANGLE_DEG`` of upright and both rates within ``BALANCE_RATE``; ``time_to_balance`` is the
first output instant from which that holds to the end of the run, NaN for a run that is not balanced
(one that settles less than ``BALANCE_WINDOW`` before its end included). ``observe`` takes the output rows
one by one, ``verdict`` gives the run's numbers; both are kernels (plant.kernel).
"""

from __future__ import annotations

import math

import numpy as np

from plant.kernel import kernel
from plant.tolerances import TIME_TOL

BALANCE_WINDOW = 0.5  # s
BALANCE_ANGLE_DEG = 0.05  # deg
BALANCE_RATE = 0.01  # rad/s
#: the criterion as the kernels take it
CRITERION = np.array([BALANCE_ANGLE_DEG, BALANCE_RATE, BALANCE_WINDOW])
#: what ``verdict`` writes, in order
FIELDS = ("balanced", "time_to_balance", "peak_tau", "peak_i_a", "final_theta_b_deg", "final_theta_p_deg",
          "late_theta_b_deg", "late_theta_p_deg")


@kernel
def wrap_deg(angle_deg):
    """An angle in degrees mapped to (−180°, 180°]."""
    w = np.remainder(angle_deg + 180.0, 360.0) - 180.0
    return 180.0 if w == -180.0 else w


@kernel
def peak(largest, value):
    """max(largest, |value|), NaN once either is NaN (numpy's max over the rows)."""
    return math.nan if math.isnan(value) or math.isnan(largest) else max(largest, abs(value))


@kernel
def start():
    """The evaluation before the first row: (time to balance, peak |τ|, peak |i_a|, final θb, final θp [deg],
    late peaks |θb|, |θp| [deg], the last row's time)."""
    return math.nan, 0.0, 0.0, math.nan, math.nan, 0.0, 0.0, 0.0


@kernel
def observe(ev, t, theta_b_deg, theta_p_deg, omega_b, omega_p, tau, i_a, late_from, criterion):
    """The evaluation after the row at t [s] (angles [deg], rates [rad/s], τ [N m], i_a [A]); rows at or after
    ``late_from`` [s] are the last window's."""
    ttb, peak_tau, peak_i, _, _, late_b, late_p, _ = ev
    final_b, final_p = wrap_deg(theta_b_deg), wrap_deg(theta_p_deg)
    angle_tol, rate_tol = criterion[0], criterion[1]
    if abs(final_b) <= angle_tol and abs(final_p) <= angle_tol and abs(omega_b) <= rate_tol \
            and abs(omega_p) <= rate_tol:
        if math.isnan(ttb):
            ttb = t
    else:
        ttb = math.nan
    if t >= late_from:
        late_b, late_p = peak(late_b, final_b), peak(late_p, final_p)
    return ttb, peak(peak_tau, tau), peak(peak_i, i_a), final_b, final_p, late_b, late_p, t


@kernel
def verdict(ev, criterion, result):
    """Write the run's numbers (``FIELDS``) into ``result``."""
    ttb, peak_tau, peak_i, final_b, final_p, late_b, late_p, t_last = ev
    result[0] = 1.0 if not math.isnan(ttb) and ttb <= t_last - criterion[2] + TIME_TOL else 0.0
    result[1] = ttb if result[0] == 1.0 else math.nan
    result[2], result[3], result[4], result[5] = peak_tau, peak_i, final_b, final_p
    result[6], result[7] = late_b, late_p


@kernel
def late_from(last_time, criterion):
    """The first instant of the last window of a run whose last row is at ``last_time`` [s]."""
    return last_time - criterion[2] - TIME_TOL
