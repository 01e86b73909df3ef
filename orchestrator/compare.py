"""Compare a trace with its reference within a scenario's stated tolerances."""

from __future__ import annotations

import numpy as np

from controller import MODE_BALANCE

ANGLES = ("theta_b_deg", "theta_p_deg")


def trace_deviations(rows: np.ndarray, reference: np.ndarray, tolerance_deg: float | None) -> list[str]:
    """Messages for each angle that leaves the band: variable, time, deviation; [] if within.

    A tolerance of None skips the comparison (scenarios whose path is not reproducible).
    """
    if tolerance_deg is None:
        return []
    if len(rows) != len(reference) or not np.allclose(rows["time"], reference["time"], rtol=0, atol=1e-9):
        return [f"time grids differ: {len(rows)} rows vs {len(reference)} in the reference"]
    problems = []
    for name in ANGLES:
        err = np.abs(rows[name] - reference[name])
        i = int(np.argmax(err))
        if err[i] > tolerance_deg:
            problems.append(f"{name} deviates by {err[i]:.4g} deg at t = {rows['time'][i]:.3f} s "
                            f"(tolerance {tolerance_deg} deg; {rows[name][i]:.4f} vs reference {reference[name][i]:.4f})")
    return problems


def outcome_problems(rows: np.ndarray, regression: dict) -> list[str]:
    """Checks of the outcome: final bicycle angle (±0.5°) and whether LQR engaged."""
    problems = []
    if "final_theta_b_deg" in regression:
        final = rows["theta_b_deg"][-1]
        if abs(final - regression["final_theta_b_deg"]) > 0.5:
            problems.append(f"final theta_b {final:.3f} deg, expected {regression['final_theta_b_deg']} ± 0.5 deg")
    if "lqr_engaged" in regression:
        engaged = bool(np.any(rows["mode"] == MODE_BALANCE))
        if engaged != regression["lqr_engaged"]:
            problems.append(f"LQR engaged: {engaged}, expected {regression['lqr_engaged']}")
    return problems
