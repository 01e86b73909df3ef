"""CSV traces: one header row, one row per output instant."""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import signal
from collections.abc import Callable
from pathlib import Path

import numpy as np

try:
    import fcntl
except ImportError:  # Windows: no flock
    fcntl = None

MOTOR_COLUMNS = ("i_a", "v_a")
#: What the controller sees: the sensors' measured angles and estimated rates (a trace of a system with the
#: sensors has them; without sensors they are the plant's state).
SENSOR_COLUMNS = ("theta_b_m_deg", "theta_p_m_deg", "omega_b_m", "omega_p_m")
#: The unit of each column a trace may have (NAME.json's ``units``): SI, angles in degrees, mode and the
#: at-limit flags without a unit ("1").
UNITS = {"time": "s", "theta_b_deg": "deg", "theta_p_deg": "deg", "omega_b": "rad/s", "omega_p": "rad/s",
         "tau": "N m", "tau_ref": "N m", "tau_d": "N m", "mode": "1", "at_limit_b": "1", "at_limit_p": "1",
         "i_a": "A", "v_a": "V", "theta_b_m_deg": "deg", "theta_p_m_deg": "deg", "omega_b_m": "rad/s",
         "omega_p_m": "rad/s"}


def column_units(with_motor: bool, with_sensors: bool = False) -> dict[str, str]:
    """The units of a trace's CSV columns, as NAME.json records them.

    Parameters
    ----------
    with_motor : bool
        Whether the trace has the drive's columns (i_a, v_a).
    with_sensors : bool
        Whether it has the sensors' (``SENSOR_COLUMNS``).

    Returns
    -------
    dict
        Column name → unit.
    """
    return {n: UNITS[n] for n in _kept(UNITS, with_motor, with_sensors)}


def _kept(names, with_motor: bool, with_sensors: bool) -> list[str]:
    return [n for n in names if (with_motor or n not in MOTOR_COLUMNS) and (with_sensors or n not in SENSOR_COLUMNS)]


def columns(rows: np.ndarray, with_motor: bool, with_sensors: bool = False) -> list[str]:
    """The CSV columns of a trace: the record's, without the motor's for the ideal-actuator system and without
    the sensors' for a system without them.

    Parameters
    ----------
    rows : ndarray
        RECORD_DTYPE rows.
    with_motor : bool
        Whether the system has the drive.
    with_sensors : bool
        Whether the system has the sensors.

    Returns
    -------
    list of str
    """
    return _kept(rows.dtype.names, with_motor, with_sensors)


def write_csv(path: Path, rows: np.ndarray, with_motor: bool, with_sensors: bool = False) -> Path:
    """Write recorded rows as CSV (atomically): integers as integers, the rest to 12 significant digits.

    Parameters
    ----------
    path : Path
        The file to write.
    rows : numpy.ndarray
        ``simulate``'s rows.
    with_motor : bool
        Keep the drive's columns (i_a, v_a); false for the ideal-actuator system.
    with_sensors : bool
        Keep what the controller sees (``SENSOR_COLUMNS``: the sensors' measured angles and estimated rates);
        for a system with the sensors.

    Returns
    -------
    Path
        ``path``.
    """
    return write_table(path, rows, columns(rows, with_motor, with_sensors))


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
    The temporary file has a name of its own (two writers never share it) and keeps the suffix, for writers
    that choose the format by it (Pillow, ffmpeg, matplotlib).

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
    with Outputs(path.parent) as outputs:
        outputs.add(path.name, write)
    return path


def _temporary(path: Path) -> Path:
    """A new empty file ``.STEM.RANDOM.partial.SUFFIX`` beside ``path``, created exclusively (so no other
    writer has it) with the permissions the umask gives, as ``path`` would have."""
    while True:
        tmp = path.with_name(f".{path.stem}.{secrets.token_hex(6)}.partial{path.suffix}")
        try:
            os.close(os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
            return tmp
        except FileExistsError:
            continue


@contextlib.contextmanager
def folder_lock(folder: Path):
    """Hold an exclusive ``flock`` on ``folder`` itself (its directory file) while the block runs.

    Every publication into a folder (``Outputs.publish``) renames its files under this lock, so the
    renames of two processes never interleave; a reader that takes it sees each set whole. Where there
    is no ``fcntl`` (Windows) the block runs unlocked.

    Parameters
    ----------
    folder : Path
        An existing folder.
    """
    if fcntl is None:
        yield
        return
    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)   # releases the lock


class Outputs:
    """The files of one run, written under temporary names of their own in ``folder`` and renamed into place
    together, under ``folder_lock``, when the ``with`` block ends without an exception.

    Whatever runs beside it, each published file is whole, and the set published together (a trace, its
    sidecar .json and plot, say) comes from one run: another run's set replaces all of it or none of it.
    An exception in the block (Ctrl-C among them) removes the temporary files and publishes nothing.

    Parameters
    ----------
    folder : Path
        Where the files go; created if missing.
    """

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self._pending: list[tuple[Path, Path]] = []

    def add(self, name: str, write: Callable[[Path], object]) -> Path:
        """``write(tmp)`` the file ``name`` to its temporary name now; returns the path it will have.

        Parameters
        ----------
        name : str
            The file's name in the folder.
        write : callable
            Writes the whole content to the (temporary) path it is given, whose suffix is ``name``'s.

        Returns
        -------
        Path
            ``folder / name``.
        """
        path = self.folder / name
        self.folder.mkdir(parents=True, exist_ok=True)
        tmp = _temporary(path)
        self._pending.append((tmp, path))
        write(tmp)
        return path

    def publish(self) -> None:
        """Rename every written file into place, under the folder's lock, with SIGINT held back meanwhile."""
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT}) if hasattr(signal, "pthread_sigmask") \
            else None
        try:
            with folder_lock(self.folder):
                for tmp, path in self._pending:
                    os.replace(tmp, path)
            self._pending.clear()
        finally:
            if mask is not None:
                signal.pthread_sigmask(signal.SIG_SETMASK, mask)

    def discard(self) -> None:
        """Remove the temporary files not published."""
        for tmp, _ in self._pending:
            tmp.unlink(missing_ok=True)
        self._pending.clear()

    def __enter__(self) -> "Outputs":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            if exc_type is None:
                self.publish()
        finally:
            self.discard()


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
