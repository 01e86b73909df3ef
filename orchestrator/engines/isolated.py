"""A co-simulation in a child process, watched: for systems with an FMU from outside the project.

A user's FMU may crash its process, hang in a call or never return. ``co_simulate_isolated`` runs
``master.co_simulate`` in a child Python process (``python -m orchestrator.engines.isolated``) and watches it: the
child reports its progress on a pipe of its own; when it reports nothing for ``timeout`` seconds it is killed
and the run ends with CoSimulationError, as it does when the child dies or an FMU call fails, with the
FMU's message. The caller's process and its other runs go on. The child ignores Ctrl-C; the caller's
``stop`` ends it (Interrupted).

A child stays for the next runs of the same FMUs (in a sweep, a Dask worker's runs of one controller), one after
another, each watched as above: it starts, imports and unzips the FMUs once. A run that hangs or kills the child
ends that run and that child; the next run starts a new one. A run that fails with an FMU's error leaves the
child to the next run (the master has freed the FMUs).
"""

from __future__ import annotations

import atexit
import hashlib
import json
import os
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import zipfile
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

    The child stays for the next runs of the same FMUs (``_Child``): it unzips and loads them once. A run that
    hangs, kills its child or is stopped ends that child; the next run starts another.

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
    child = _child_for(_fmus_of(ssp_path))
    with tempfile.TemporaryDirectory(prefix="acrobike-isolated-") as tmp:
        out = Path(tmp) / "rows.npy"
        request = {"ssp": str(ssp_path), "stop_time": stop_time, "output_interval": output_interval, "out": str(out)}
        try:
            answer, tail = child.run(request, stop_time, progress, stop, timeout)
        except BaseException:   # stopped: the child is in the middle of the run
            _end_child()
            raise
        kind, _, text = answer.partition(" ")
        if kind not in ("done", "error", "value-error"):   # it hung or died
            _end_child()
        if kind == "done":
            return np.load(out)
        if kind == "value-error":
            raise ValueError(text)
        if kind == "error":
            raise CoSimulationError(text)
        detail = f" ({' / '.join(tail)})" if tail else ""
        raise CoSimulationError(f"{text}{detail}" if text else f"the co-simulation's process ended{detail}")


def _fmus_of(ssp_path: Path) -> tuple:
    """What tells the .ssp's FMUs apart: each one's name, size and CRC-32 in the archive."""
    with zipfile.ZipFile(ssp_path) as zf:
        return tuple(sorted((i.filename, i.file_size, i.CRC) for i in zf.infolist() if i.filename.endswith(".fmu")))


#: This thread's child and the FMUs it has loaded (a new set of FMUs, e.g. another controller: a new child, since a
#: child's Python keeps the modules of the FMUs it has loaded).
_CHILDREN = threading.local()


def _child_for(fmus: tuple) -> _Child:
    """This thread's child for ``fmus``: the running one if it has run these FMUs, else a new one."""
    child = getattr(_CHILDREN, "child", None)
    if child is not None and (child.fmus != fmus or not child.alive()):
        _end_child()
        child = None
    if child is None:
        child = _CHILDREN.child = _Child(fmus)
    return child


def _end_child() -> None:
    """End this thread's child, if it has one."""
    child = getattr(_CHILDREN, "child", None)
    _CHILDREN.child = None
    if child is not None:
        child.close()


class _Child:
    """A child process (``python -m orchestrator.engines.isolated``) that runs co-simulations one after another,
    each a JSON line on its stdin, and reports each one's progress and end on a pipe of its own; its FMUs are
    unzipped once, into its folder (``_Unpacked``)."""

    def __init__(self, fmus: tuple):
        self.fmus = fmus
        self.folder = tempfile.TemporaryDirectory(prefix="acrobike-isolated-")
        self.log_path = Path(self.folder.name) / "stderr.txt"
        log = open(self.log_path, "wb")
        read_fd, write_fd = os.pipe()
        self.process = subprocess.Popen([sys.executable, "-m", "orchestrator.engines.isolated", str(write_fd)],
                                        stdin=subprocess.PIPE, stdout=log, stderr=log, pass_fds=(write_fd,),
                                        cwd=self.folder.name, env=_child_env())
        log.close()
        os.close(write_fd)
        self.reports = os.fdopen(read_fd, "r")
        self.busy = False
        _RUNNING.add(self)

    def alive(self) -> bool:
        return self.process.poll() is None

    def run(self, request: dict, stop_time, progress, stop, timeout) -> tuple[str, list[str]]:
        """One run: its last report (as ``_watch`` returns it; the child killed if it hung) and the last lines the
        child wrote to stderr meanwhile."""
        start = self.log_path.stat().st_size
        self.busy = True
        try:
            self.process.stdin.write((json.dumps(request) + "\n").encode())
            self.process.stdin.flush()
        except BrokenPipeError:
            pass   # it has ended: _watch finds its end of the pipe closed
        answer = _watch(self.process, self.reports, stop_time, progress, stop, timeout)
        if answer.startswith(("done", "error ", "value-error ")):
            self.busy = False
        else:
            self.process.kill()
            self.process.wait()
        with open(self.log_path, "rb") as log:
            log.seek(start)
            tail = log.read().decode(errors="replace").strip().splitlines()[-3:]
        return answer, tail

    def close(self) -> None:
        """End the process (killed in a run, else at the end of its stdin) and remove its folder."""
        _RUNNING.discard(self)
        if self.process.poll() is None and not self.busy:
            try:
                self.process.stdin.close()
                self.process.wait(timeout=5)
            except (OSError, subprocess.TimeoutExpired):
                pass
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait()
        self.reports.close()
        self.folder.cleanup()


def _end_all() -> None:
    for child in list(_RUNNING):
        child.close()


#: Every child still running, ended when this process exits.
_RUNNING: set[_Child] = set()
atexit.register(_end_all)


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


def _serve(report_fd: int) -> int:
    """The child: each request on stdin run through the master, reported on ``report_fd``; ends at the end of
    stdin (its caller's end, or its caller's process ended), its unzipped FMUs removed."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    reports = os.fdopen(report_fd, "w", buffering=1)
    unpacked = _Unpacked(Path.cwd() / "fmus")
    try:
        for line in sys.stdin:
            _run_request(json.loads(line), reports, unpacked)
    finally:
        shutil.rmtree(unpacked.root, ignore_errors=True)
    return 0


def _run_request(request: dict, reports, unpacked) -> None:
    from .master import co_simulate

    def told(fraction):
        reports.write(f"progress {fraction!r}\n")

    try:
        rows = co_simulate(Path(request["ssp"]), request["stop_time"], request["output_interval"], progress=told,
                           unpacked=unpacked)
    except CoSimulationError as exc:
        reports.write(f"error {' '.join(str(exc).split())}\n")
        return
    except ValueError as exc:
        reports.write(f"value-error {' '.join(str(exc).split())}\n")
        return
    np.save(request["out"], rows)
    reports.write("done\n")


class _Unpacked:
    """An FMU file's unzipped folder, by its content: each FMU unzipped once (and its library loaded once)."""

    def __init__(self, root: Path):
        self.root = root
        self.folders: dict[str, Path] = {}

    def __call__(self, fmu: Path) -> Path:
        key = hashlib.sha256(fmu.read_bytes()).hexdigest()
        if key not in self.folders:
            folder = self.root / f"{fmu.stem}-{key[:16]}"
            with zipfile.ZipFile(fmu) as zf:
                zf.extractall(folder)
            self.folders[key] = folder
        return self.folders[key]


if __name__ == "__main__":
    sys.exit(_serve(int(sys.argv[1])))
