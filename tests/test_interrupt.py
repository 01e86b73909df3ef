"""Ctrl-C: in `acrobike run` (through the FMUs) and in a plain fmpy host stepping an FMU."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HOSTS = Path(__file__).parent / "hosts"


def _interrupt(args, delays, ready, cwd=ROOT):
    """Start one child per delay and send each SIGINT ``delay`` s after it is ready: a line on
    stdout for the host scripts (``ready="stdout"``), the CLI's progress bar on stderr
    otherwise; returns (rc, out, err) of each."""
    children = []
    for delay in delays:
        p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=cwd)
        children.append((p, delay))
    results = []
    early = {}
    for p, delay in children:
        if ready == "stdout":
            early[p] = ("", "")
            p.stdout.readline()
        else:  # the CLI: its progress bar (--progress), drawn once the co-simulation has run for 1 s
            seen = ""
            while not seen.endswith("[") and p.poll() is None:
                seen += p.stderr.read(1)
            early[p] = ("", seen)
        time.sleep(delay)
        p.send_signal(signal.SIGINT)
    for p, _ in children:
        try:
            out, err = p.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            p.kill()
            out, err = p.communicate()
            err += "\n(timed out: the interrupt was lost)"
        results.append((p.returncode, early[p][0] + out, early[p][1] + err))
    return results


def test_ctrl_c_during_acrobike_run_frees_the_fmus_and_exits_130(fmu_dir, tmp_path):
    out = tmp_path / "results"
    args = [sys.executable, "-m", "orchestrator", "--fmu-dir", str(fmu_dir), "run", "fig4_24_1khz", "--stop-time", "60",
            "--out", str(out), "--progress"]
    for rc, stdout, stderr in _interrupt(args, [0.0, 1.0], ready="stderr"):
        lines = [line for line in stderr.replace("\r", "\n").splitlines() if line.strip() and "%|" not in line]
        assert rc == 130, (rc, stderr[-1000:])
        assert len(lines) == 1 and lines[0].startswith("acrobike: interrupted at t = "), stderr[-1000:]
        assert "Traceback" not in stderr and stdout == ""
    assert not out.exists() or list(out.iterdir()) == []  # no trace, complete or partial


def test_ctrl_c_in_a_plain_fmpy_host_reaches_the_host(fmu_dir):
    """The KeyboardInterrupt is raised in the host's code, the FMU keeps working, exit is clean."""
    args = [sys.executable, str(HOSTS / "interrupt.py"), str(fmu_dir)]
    for rc, stdout, stderr in _interrupt(args, [0.3, 0.9], ready="stdout"):
        assert rc == 0, (rc, stderr[-1000:])
        assert "it still steps" in stdout, (stdout, stderr[-500:])
