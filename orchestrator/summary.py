"""One-paragraph summary of a recorded run."""

from __future__ import annotations

import numpy as np

from controller import MODE_BALANCE


def summarize(rows: np.ndarray) -> str:
    """Final angles, peak |τ|, peak current, first LQR engagement and limit contacts of a run."""
    last = rows[-1]
    balance = np.flatnonzero(rows["mode"] == MODE_BALANCE)
    lqr = f"LQR first engaged at t = {rows['time'][balance[0]]:.3f} s" if balance.size else "LQR never engaged"
    contacts = []
    for link, name in (("at_limit_b", "bicycle"), ("at_limit_p", "pendulum")):
        flags = rows[link]
        starts = np.count_nonzero((flags[1:] != 0) & (flags[1:] != flags[:-1])) + int(flags[0] != 0)
        contacts.append(f"{name} {starts}")
    text = (
        f"t = {last['time']:.3f} s: theta_b = {last['theta_b_deg']:.3f} deg, theta_p = {last['theta_p_deg']:.3f} deg; "
        f"peak |tau| = {np.abs(rows['tau']).max():.2f} Nm, peak |i_a| = {np.abs(rows['i_a']).max():.2f} A; "
        f"{lqr}; limit contacts: {', '.join(contacts)}."
    )
    return text
