"""Compare a trace with its reference and its scenario's expected outcome and numbers."""

from __future__ import annotations

import numpy as np

from plant.tolerances import TIME_TOL

from .numbers import measure, outcome

ANGLES = ("theta_b_deg", "theta_p_deg")


def trace_deviations(rows: np.ndarray, reference: np.ndarray, tolerance_deg: float | None) -> list[str]:
    """Messages for each angle that leaves the band around the reference.

    Parameters
    ----------
    rows, reference : ndarray
        A run's rows and its reference (``references.read_reference``), on the same time grid.
    tolerance_deg : float or None
        Half-width of the band [deg]; None skips the comparison (scenarios whose path is not
        reproducible).

    Returns
    -------
    list of str
        For each angle that leaves the band: variable, time, deviation; [] if both stay within,
        one message if the time grids differ.
    """
    if tolerance_deg is None:
        return []
    if len(rows) != len(reference) or not np.allclose(rows["time"], reference["time"], rtol=0, atol=TIME_TOL):
        return [f"time grids differ: {len(rows)} rows vs {len(reference)} in the reference"]
    problems = []
    for name in ANGLES:
        err = np.abs(rows[name] - reference[name])
        i = int(np.argmax(err))
        if err[i] > tolerance_deg:
            problems.append(f"{name} deviates by {err[i]:.4g} deg at t = {rows['time'][i]:.3f} s "
                            f"(tolerance {tolerance_deg} deg; {rows[name][i]:.4f} vs reference "
                            f"{reference[name][i]:.4f})")
    return problems


def outcome_problems(rows: np.ndarray, regression: dict) -> list[str]:
    """Checks of a run against its scenario's ``outcome`` and ``[regression.numbers]``
    (orchestrator.evaluation.numbers).

    Parameters
    ----------
    rows : ndarray
        RECORD_DTYPE rows of a whole run.
    regression : dict
        The scenario's ``[regression]``: ``outcome`` and ``numbers`` (``here`` or ``thesis``, ``tolerance``,
        optional ``after``/``before`` window).

    Returns
    -------
    list of str
        One message per failed check; [] if all hold.
    """
    problems = []
    if "outcome" in regression and outcome(rows) != regression["outcome"]:
        problems.append(f"the run ends {outcome(rows)!r}, expected {regression['outcome']!r}")
    for name, spec in regression.get("numbers", {}).items():
        value = measure(rows, name, spec.get("after"), spec.get("before"))
        expected = spec.get("here", spec.get("thesis"))
        if not (abs(value - expected) <= spec["tolerance"] or (np.isnan(value) and np.isnan(expected))):
            problems.append(f"{name} = {value:.6g}, expected {expected} ± {spec['tolerance']}")
    return problems
