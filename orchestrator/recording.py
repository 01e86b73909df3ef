"""CSV traces: one header row, one row per output instant."""

from __future__ import annotations

import os
import re
from collections.abc import Callable
from pathlib import Path

import numpy as np

MOTOR_COLUMNS = ("i_a", "v_a")
#: The unit of each column a trace may have (NAME.json's ``units``): SI, angles in degrees, mode and the
#: at-limit flags without a unit ("1").
UNITS = {"time": "s", "theta_b_deg": "deg", "theta_p_deg": "deg", "omega_b": "rad/s", "omega_p": "rad/s",
         "tau": "N m", "tau_ref": "N m", "tau_d": "N m", "mode": "1", "at_limit_b": "1", "at_limit_p": "1",
         "i_a": "A", "v_a": "V"}


def column_units(with_motor: bool) -> dict[str, str]:
    """The units of a trace's CSV columns, as NAME.json records them.

    Parameters
    ----------
    with_motor : bool
        Whether the trace has the drive's columns (i_a, v_a).

    Returns
    -------
    dict
        Column name → unit.
    """
    return {n: u for n, u in UNITS.items() if with_motor or n not in MOTOR_COLUMNS}


def columns(rows: np.ndarray, with_motor: bool) -> list[str]:
    """The CSV columns of a trace: the record's, without the motor's for the ideal-actuator system.

    Parameters
    ----------
    rows : ndarray
        RECORD_DTYPE rows.
    with_motor : bool
        Whether the system has the drive.

    Returns
    -------
    list of str
    """
    names = list(rows.dtype.names)
    return names if with_motor else [n for n in names if n not in MOTOR_COLUMNS]


def write_csv(path: Path, rows: np.ndarray, with_motor: bool) -> Path:
    """Write recorded rows as CSV (atomically): integers as integers, the rest to 12 significant digits.

    Parameters
    ----------
    path : Path
        The file to write.
    rows : numpy.ndarray
        ``simulate``'s rows.
    with_motor : bool
        Keep the drive's columns (i_a, v_a); false for the ideal-actuator system.

    Returns
    -------
    Path
        ``path``.
    """
    return write_table(path, rows, columns(rows, with_motor))


def write_table(path: Path, table: np.ndarray, names: list[str], digits: int = 12) -> Path:
    """A CSV of the named columns of a structured array: one header row, integer columns as integers.

    Written to a temporary file beside ``path`` and renamed: ``path`` is either the old file or
    the complete new one, never a part.

    Parameters
    ----------
    path : Path
    table : ndarray
        A structured array.
    names : list of str
        The columns to write, in order.
    digits : int
        Significant digits of the real columns.

    Returns
    -------
    Path
        ``path``.
    """
    fmt = ["%d" if table.dtype[n].kind == "i" else f"%.{digits}g" for n in names]
    data = np.column_stack([table[n] for n in names]) if len(table) else np.zeros((0, len(names)))
    return write_atomically(path, lambda tmp: np.savetxt(tmp, data, fmt=fmt, delimiter=",", header=",".join(names),
                                                         comments=""))


def write_atomically(path: Path, write: Callable[[Path], object]) -> Path:
    """``write`` a temporary file beside ``path``, then rename it: ``path`` is the old file or the whole new one.
    The temporary file keeps the suffix, for writers that choose the format by it (Pillow, ffmpeg).

    Parameters
    ----------
    path : Path
        The file to (re)write.
    write : callable
        ``write(tmp)`` writes the whole content to the path it is given.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.partial{path.suffix}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def read_result(path: Path) -> np.ndarray:
    """Read a trace back: one of ours, or a result CSV of another FMI tool.

    Parameters
    ----------
    path : Path
        ``acrobike run``'s CSV, or fmpy's ``write_csv`` / libcosim output with the FMUs' variable names
        (quoted names and ``name [unit]`` headers are fine).

    Returns
    -------
    numpy.ndarray
        A structured array with the file's columns. Angles given in radians (theta_b, theta_p) also
        get their ``*_deg`` columns.

    Raises
    ------
    ValueError
        No such file, no time column, or no bicycle and pendulum angles.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"no such file: {path}")
    with open(path, encoding="ascii", errors="replace") as f:
        header = f.readline()
    names = [re.sub(r"\s*\[.*\]$", "", n.strip().strip('"').strip()) for n in header.split(",")]
    names = ["time" if n.lower() == "time" else n for n in names]
    if "time" not in names or len(set(names)) != len(names):
        raise ValueError(f"{path}: not a result CSV (no 'time' column, or a repeated name)")
    try:
        data = np.genfromtxt(path, delimiter=",", skip_header=1, names=names, dtype=float, encoding="ascii")
    except (ValueError, OSError) as exc:
        raise ValueError(f"{path}: not a result CSV ({exc})") from None
    data = np.atleast_1d(data)
    out_names = list(data.dtype.names)
    added = [f"{n}_deg" for n in ("theta_b", "theta_p") if n in out_names and f"{n}_deg" not in out_names]
    if len(added) + sum(n in out_names for n in ("theta_b_deg", "theta_p_deg")) < 2:
        raise ValueError(f"{path}: no bicycle and pendulum angles (theta_b/theta_p in rad, or *_deg)")
    out = np.zeros(len(data), dtype=[(n, "f8") for n in out_names + added])
    for n in out_names:
        out[n] = data[n]
    for n in added:
        out[n] = np.degrees(data[n[: -len("_deg")]])
    return out
