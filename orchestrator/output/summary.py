"""One-paragraph summary of a recorded run."""

from __future__ import annotations

import math

import numpy as np

from ..evaluation.numbers import contacts, lqr_time


def summarize(rows: np.ndarray, with_motor: bool = True) -> str:
    """Final angles, peak |τ|, peak current (with the motor in the system), first LQR engagement and
    limit contacts of a run.

    Parameters
    ----------
    rows : ndarray
        RECORD_DTYPE rows.
    with_motor : bool
        Whether the system has the drive (peak current shown).

    Returns
    -------
    str
        One line.
    """
    last = rows[-1]
    engaged = lqr_time(rows)
    lqr = "LQR never engaged" if math.isnan(engaged) else f"LQR first engaged at t = {engaged:.3f} s"
    counts = ", ".join(f"{name} {contacts(rows, link)}" for link, name in (("at_limit_b", "bicycle"),
                                                                          ("at_limit_p", "pendulum")))
    text = (
        f"t = {last['time']:.3f} s: theta_b = {last['theta_b_deg']:.3f} deg, theta_p = {last['theta_p_deg']:.3f} deg; "
        f"peak |tau| = {np.abs(rows['tau']).max():.2f} Nm"
        + (f", peak |i_a| = {np.abs(rows['i_a']).max():.2f} A" if with_motor else "") + "; "
        f"{lqr}; limit contacts: {counts}."
    )
    return text
