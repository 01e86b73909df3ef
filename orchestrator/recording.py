"""CSV traces: one header row, one row per output instant."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

MOTOR_COLUMNS = ("i_a", "v_a")


def columns(rows: np.ndarray, with_motor: bool) -> list[str]:
    names = list(rows.dtype.names)
    return names if with_motor else [n for n in names if n not in MOTOR_COLUMNS]


def write_csv(path: Path, rows: np.ndarray, with_motor: bool) -> Path:
    """Write the recorded rows; integer columns as integers, the rest with 12 significant digits."""
    return write_table(path, rows, columns(rows, with_motor))


def write_table(path: Path, table: np.ndarray, names: list[str], digits: int = 12) -> Path:
    """A CSV of the named columns of a structured array: one header row, integer columns as integers.

    Written to a temporary file beside ``path`` and renamed: ``path`` is either the old file or
    the complete new one, never a part.
    """
    fmt = ["%d" if table.dtype[n].kind == "i" else f"%.{digits}g" for n in names]
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = np.column_stack([table[n] for n in names]) if len(table) else np.zeros((0, len(names)))
    tmp = path.with_name(f".{path.name}.partial")
    try:
        np.savetxt(tmp, data, fmt=fmt, delimiter=",", header=",".join(names), comments="")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def read_csv(path: Path) -> np.ndarray:
    """A trace written by write_csv, as a structured array; a malformed file raises ValueError."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"no such file: {path}")
    try:
        data = np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="ascii")
    except Exception as exc:
        raise ValueError(f"{path}: not a trace CSV ({exc})") from None
    if data.dtype.names is None or "time" not in data.dtype.names:
        raise ValueError(f"{path}: not a trace CSV (no 'time' column)")
    return np.atleast_1d(data)
