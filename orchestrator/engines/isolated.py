"""A co-simulation in a child process, watched: for systems with an FMU from outside the project.

A user's FMU may crash its process, hang in a call or never return. ``co_simulate_isolated`` runs
``master.co_simulate`` in a child Python process (``python -m orchestrator.engines.isolated``) and watches it: the
child reports its progress on a pipe of its own; when it reports nothing for ``timeout`` seconds it is killed
and the run ends with CoSimulationError, as it does when the child dies or an FMU call fails, with the
FMU's message. The caller's process and its other runs go on. The child ignores Ctrl-C; the caller's
``stop`` ends it (Interrupted).
"""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ..interrupt import Interrupted
from ..paths import PROJECT_ROOT
from .master import CoSimulationError

#: Seconds without progress (a hundredth of the run) after which the child is taken to hang.
HANG_TIMEOUT = 60.0


def co_simulate_isolated(ssp_path: Path, stop_time: float, output_interval: float = 1e-3, progress=None,
                         stop=None, timeout: float | None = None) -> np.ndarray:
    """``master.co_simulate`` of the .ssp in a child process; the same arguments and rows.

    Parameters
    ----------
    ssp_path : Path
    stop_time, output_interval : float
        [s], as in ``co_simulate``.
    progress, stop : callable, optional
        As in ``co_simulate``; ``stop`` is asked every 0.1 s.
    timeout : float, optional
        Seconds without progress after which the run is taken to hang [s]; default ``HANG_TIMEOUT``.

    Returns
    -------
    ndarray
        RECORD_DTYPE rows.

    Raises
    ------
    CoSimulationError
        An FMU call failed or returned a non-finite output (the master's message), the child hung or died.
    ValueError
        Steps that do not fit (the master's message).
    Interrupted
        ``stop`` returned true.
    """
    timeout = HANG_TIMEOUT if timeout is None else timeout
    with tempfile.TemporaryDirectory(prefix="acrobike-isolated-") as tmp:
        out = Path(tmp) / "rows.npy"
        log = open(Path(tmp) / "stderr.txt", "w+b")
        read_fd, write_fd = os.pipe()
        request = {"ssp": str(ssp_path), "stop_time": stop_time, "output_interval": output_interval,
                   "out": str(out), "report_fd": write_fd}
        child = subprocess.Popen([sys.executable, "-m", "orchestrator.engines.isolated", json.dumps(request)],
                                 stdin=subprocess.DEVNULL, stdout=log, stderr=log, pass_fds=(write_fd,),
                                 cwd=tmp, env=_child_env())
        os.close(write_fd)
        try:
            answer = _watch(child, os.fdopen(read_fd, "r"), stop_time, progress, stop, timeout)
        finally:
            if child.poll() is None:
                child.kill()
            child.wait()
            log.seek(0)
            tail = log.read().decode(errors="replace").strip().splitlines()[-3:]
            log.close()
        kind, _, text = answer.partition(" ")
        if kind == "done":
            return np.load(out)
        if kind == "value-error":
            raise ValueError(text)
        if kind == "error":
            raise CoSimulationError(text)
        detail = f" ({' / '.join(tail)})" if tail else ""
        raise CoSimulationError(f"{text}{detail}" if text else f"the co-simulation's process ended{detail}")


def _child_env() -> dict:
    """The environment of the child: this one, with the project importable as it is here."""
    env = dict(os.environ)
    root = str(PROJECT_ROOT)
    env["PYTHONPATH"] = os.pathsep.join([root, *([env["PYTHONPATH"]] if env.get("PYTHONPATH") else [])])
    return env


def _watch(child, reports, stop_time, progress, stop, timeout) -> str:
    """Follow the child's reports to its last line: ``done``, ``error TEXT``, ``value-error TEXT``, or a line of
    our own when it hangs (``hang TEXT``) or dies (``died TEXT``)."""
    last = time.monotonic()
    t = 0.0
    buffer = ""
    while True:
        if stop is not None and stop():
            raise Interrupted(t)
        ready, _, _ = select.select([reports], [], [], 0.1)
        if ready:
            chunk = os.read(reports.fileno(), 65536).decode()
            if not chunk:   # the child closed its end: it ended
                child.wait()
                return f"died the co-simulation's process ended with exit code {child.returncode} at t = {t:g} s"
            buffer += chunk
            while "\n" in buffer:
                line, buffer = buffer.split("\n", 1)
                if line.startswith("progress "):
                    fraction = float(line.split()[1])
                    t = fraction * stop_time
                    last = time.monotonic()
                    if progress is not None:
                        progress(fraction)
                else:
                    return line
        elif time.monotonic() - last > timeout:
            return (f"hang no progress for {timeout:g} s after t = {t:g} s: an FMU does not return from a call; "
                    "the run was ended")


def _child(request: dict) -> int:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    reports = os.fdopen(request["report_fd"], "w", buffering=1)
    from .master import co_simulate

    def told(fraction):
        reports.write(f"progress {fraction!r}\n")

    try:
        rows = co_simulate(Path(request["ssp"]), request["stop_time"], request["output_interval"], progress=told)
    except CoSimulationError as exc:
        reports.write(f"error {' '.join(str(exc).split())}\n")
        return 1
    except ValueError as exc:
        reports.write(f"value-error {' '.join(str(exc).split())}\n")
        return 1
    np.save(request["out"], rows)
    reports.write("done\n")
    return 0


if __name__ == "__main__":
    sys.exit(_child(json.loads(sys.argv[1])))
