"""What the commands write: each run's files its own and whole, whatever runs beside it, into one folder."""

from __future__ import annotations

import json
import multiprocessing
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from orchestrator.recording import Outputs, folder_lock, write_atomically

ACROBIKE = Path(sys.executable).with_name("acrobike")


def _publish_pairs(folder: str, value: int, times: int) -> None:
    """Publish a (CSV, JSON) pair naming ``value``, ``times`` times: a CSV of ``value`` rows of ``value``."""
    for _ in range(times):
        with Outputs(Path(folder)) as outputs:
            outputs.add("pair.csv", lambda tmp: tmp.write_text("x\n" + f"{value}\n" * value))
            outputs.add("pair.json", lambda tmp: tmp.write_text(json.dumps({"value": value})))


def _read_pair(folder: Path) -> tuple[list[int], int]:
    lines = (folder / "pair.csv").read_text().splitlines()
    return [int(v) for v in lines[1:]], json.loads((folder / "pair.json").read_text())["value"]


def test_concurrent_publications_leave_whole_and_matching_sets(tmp_path):
    """Four processes publish their pairs into one folder at once; a reader that takes the folder's lock
    sees every time one process's CSV whole beside the same process's JSON."""
    values = (200, 300, 400, 500)
    context = multiprocessing.get_context("fork")
    _publish_pairs(str(tmp_path), 100, 1)
    writers = [context.Process(target=_publish_pairs, args=(str(tmp_path), v, 60)) for v in values]
    for w in writers:
        w.start()
    seen = set()
    while any(w.is_alive() for w in writers):
        with folder_lock(tmp_path):
            rows, value = _read_pair(tmp_path)
        assert rows == [value] * value, f"the CSV has {len(rows)} rows, its JSON names {value}"
        seen.add(value)
    for w in writers:
        w.join()
        assert w.exitcode == 0
    rows, value = _read_pair(tmp_path)
    assert value in values and rows == [value] * value
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pair.csv", "pair.json"], "a temporary file was left"
    assert len(seen) >= 2, f"the reader saw only {seen}: the writers did not overlap"


def test_an_exception_publishes_nothing_and_removes_the_temporary_files(tmp_path):
    (tmp_path / "a.csv").write_text("old\n")
    with pytest.raises(KeyboardInterrupt):
        with Outputs(tmp_path) as outputs:
            outputs.add("a.csv", lambda tmp: tmp.write_text("new\n"))
            outputs.add("a.json", lambda tmp: tmp.write_text("{}"))
            raise KeyboardInterrupt
    assert (tmp_path / "a.csv").read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["a.csv"]


def test_a_published_file_has_the_permissions_of_a_new_file(tmp_path):
    previous = os.umask(0o022)
    try:
        path = write_atomically(tmp_path / "t.csv", lambda tmp: tmp.write_text("x\n"))
    finally:
        os.umask(previous)
    assert path.read_text() == "x\n" and (path.stat().st_mode & 0o777) == 0o644


def _acrobike(*args, cwd=None):
    return subprocess.Popen([str(ACROBIKE), *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=cwd)


@pytest.mark.slow
def test_four_concurrent_runs_into_one_folder_leave_one_runs_matching_files(tmp_path):
    """`acrobike run` four times at once with other --set, into one folder: each exits 0, and the CSV left is
    whole (0.5 s at 1 ms: 501 rows) and starts at the angle its NAME.json's --set names."""
    angles = (0.25, 0.5, 0.75, 1.0)
    runs = [_acrobike("run", "default", "--direct", "--stop-time", "0.5", "--quiet", "--out", str(tmp_path),
                      "--set", f"plant.theta_b0_deg={x}") for x in angles]
    for run in runs:
        out, err = run.communicate(timeout=300)
        assert run.returncode == 0 and "Traceback" not in err, err
        assert f"trace: {tmp_path / 'default.csv'}, default.json" in out
    table = np.genfromtxt(tmp_path / "default.csv", delimiter=",", names=True, invalid_raise=True)
    assert len(table) == 501 and table["time"][-1] == pytest.approx(0.5, abs=1e-12)
    (assignment,) = json.loads((tmp_path / "default.json").read_text(encoding="utf-8"))["set"]
    assert assignment == f"plant.theta_b0_deg={table['theta_b_deg'][0]:g}", assignment
    assert sorted(p.name for p in tmp_path.iterdir()) == ["default.csv", "default.json"]
