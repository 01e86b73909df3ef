"""The numbers a thesis figure shows, measured on a recorded trace.

A scenario's ``[regression.numbers]`` table names some of these, each with the thesis's value
(``thesis``, where the figure or its text gives one), the value this repository pins
(``here``, default: the thesis's) and a ``tolerance``; the regression tests hold a run to
``here`` and the report compares it with ``thesis``. Every number takes an optional window
``after`` / ``before`` [s] (default: the whole run). Angles in degrees, torques in N m,
times in s, rates in rad/s.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from controller import MODE_BALANCE
from plant.tolerances import TIME_TOL

#: The thesis's limits (Table 2.1 / Fig. 3.5): the bicycle rests on ±30°.
_LIMIT_B_DEG = 30.0


def wrap_deg(angle_deg):
    """Angle(s) in degrees mapped to (−180°, 180°]."""
    wrapped = np.remainder(np.asarray(angle_deg, dtype=float) + 180.0, 360.0) - 180.0
    return np.where(wrapped == -180.0, 180.0, wrapped)


def _approach_index(rows: np.ndarray) -> int:
    """The instant where both angles are closest to upright: argmin of max(|θb|, |θp|), wrapped."""
    return int(np.argmin(np.maximum(np.abs(wrap_deg(rows["theta_b_deg"])), np.abs(wrap_deg(rows["theta_p_deg"])))))


def _at_approach(rows: np.ndarray, a: str, b: str) -> float:
    """max(|a|, |b|) at the closest approach; angles wrapped."""
    i = _approach_index(rows)
    va, vb = rows[a][i], rows[b][i]
    if a.endswith("_deg"):
        va, vb = wrap_deg(va), wrap_deg(vb)
    return float(max(abs(va), abs(vb)))


def lqr_time(rows: np.ndarray) -> float:
    """The first recorded instant in LQR balance mode; NaN if it never engages."""
    i = np.flatnonzero(rows["mode"] == MODE_BALANCE)
    return float(rows["time"][i[0]]) if i.size else math.nan


def _swings(rows: np.ndarray) -> float:
    """Passes of the bicycle through its hanging position (θb crossing an odd multiple of 180°)."""
    half_turns = np.floor((rows["theta_b_deg"] + 180.0) / 360.0)
    return float(np.count_nonzero(np.diff(half_turns)))


def contacts(rows: np.ndarray, link: str = "at_limit_b") -> int:
    """Arrivals of a link on its limit (``link``, at_limit_b or at_limit_p, becoming non-zero).

    Parameters
    ----------
    rows : ndarray
        RECORD_DTYPE rows.
    link : str
        at_limit_b or at_limit_p.

    Returns
    -------
    int
    """
    flags = rows[link]
    return int(np.count_nonzero((flags[1:] != 0) & (flags[1:] != flags[:-1])) + int(flags[0] != 0))


NUMBERS: dict[str, tuple[str, Callable[[np.ndarray], float]]] = {
    "final_theta_b_deg": ("final θb [deg], wrapped", lambda r: float(wrap_deg(r["theta_b_deg"][-1]))),
    "final_theta_p_deg": ("final θp [deg], wrapped", lambda r: float(wrap_deg(r["theta_p_deg"][-1]))),
    "final_tau": ("final τ [N m]", lambda r: float(r["tau"][-1])),
    "min_theta_b_deg": ("min θb [deg]", lambda r: float(r["theta_b_deg"].min())),
    "max_theta_b_deg": ("max θb [deg]", lambda r: float(r["theta_b_deg"].max())),
    "min_theta_p_deg": ("min θp [deg]", lambda r: float(r["theta_p_deg"].min())),
    "max_theta_p_deg": ("max θp [deg]", lambda r: float(r["theta_p_deg"].max())),
    "min_tau": ("min τ [N m]", lambda r: float(r["tau"].min())),
    "max_tau": ("max τ [N m]", lambda r: float(r["tau"].max())),
    "peak_abs_tau": ("peak |τ| [N m]", lambda r: float(np.abs(r["tau"]).max())),
    "peak_abs_i_a": ("peak |i_a| [A]", lambda r: float(np.abs(r["i_a"]).max())),
    "lqr_time": ("LQR engages at [s]", lqr_time),
    "swings": ("passes through hanging", _swings),
    "contacts_b": ("bicycle limit contacts", lambda r: float(contacts(r))),
    "approach_deg": ("closest approach max(|θb|, |θp|) [deg]", lambda r: _at_approach(r, "theta_b_deg", "theta_p_deg")),
    "approach_time": ("time of closest approach [s]", lambda r: float(r["time"][_approach_index(r)])),
    "approach_rate": ("max(|ωb|, |ωp|) there [rad/s]", lambda r: _at_approach(r, "omega_b", "omega_p")),
}

OUTCOMES = ("balanced", "at +30°", "at −30°", "moving")
#: What the thesis may say of a run where it names no limit: either limit, or anything but balanced.
THESIS_OUTCOMES = OUTCOMES + ("at a limit", "not balanced")


def outcome_matches(thesis_outcome: str, run_outcome: str) -> bool:
    """Whether a run's outcome is the one the thesis describes (THESIS_OUTCOMES).

    Parameters
    ----------
    thesis_outcome : str
        One of THESIS_OUTCOMES.
    run_outcome : str
        ``outcome(rows)``.

    Returns
    -------
    bool
    """
    if thesis_outcome == "at a limit":
        return run_outcome in ("at +30°", "at −30°")
    if thesis_outcome == "not balanced":
        return run_outcome != "balanced"
    return thesis_outcome == run_outcome


def outcome(rows: np.ndarray) -> str:
    """How a run ends: balanced (LQR on, |θb| < 0.5° wrapped), resting at +30° or −30°, or moving."""
    theta_b = float(wrap_deg(rows["theta_b_deg"][-1]))
    if rows["mode"][-1] == MODE_BALANCE and abs(theta_b) < 0.5:
        return "balanced"
    if abs(abs(theta_b) - _LIMIT_B_DEG) < 0.5 and rows["at_limit_b"][-1] != 0:
        return "at +30°" if theta_b > 0 else "at −30°"
    return "moving"


def measure(rows: np.ndarray, name: str, after: float | None = None, before: float | None = None) -> float:
    """One number of a run, on its rows in [after, before].

    Parameters
    ----------
    rows : ndarray
        RECORD_DTYPE rows.
    name : str
        A key of NUMBERS (``peak_abs_tau``, ``lqr_time`` …); ValueError for another.
    after, before : float, optional
        The time window [s]; the whole run by default.

    Returns
    -------
    float
        The number, NaN where it does not exist (``lqr_time`` of a run that never balances).
    """
    if name not in NUMBERS:
        raise ValueError(f"unknown number {name!r}; known: {', '.join(NUMBERS)}")
    keep = np.ones(len(rows), dtype=bool)
    if after is not None:
        keep &= rows["time"] >= after - TIME_TOL
    if before is not None:
        keep &= rows["time"] <= before + TIME_TOL
    if not keep.any():
        raise ValueError(f"no recorded instant in the window [{after}, {before}] s")
    return NUMBERS[name][1](rows[keep])


def label(name: str) -> str:
    """The description of number ``name`` for tables and messages."""
    return NUMBERS[name][0]
