"""What the commands write: each run's files its own and whole, whatever runs beside it, into one folder."""

from __future__ import annotations

import json
import multiprocessing
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from orchestrator.output.recording import Outputs, folder_lock, write_atomically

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
    name, _, value = assignment.partition("=")
    assert name == "plant.theta_b0_deg" and float(value) in angles, assignment
    assert table["theta_b_deg"][0] == pytest.approx(float(value), abs=1e-9), (assignment, table["theta_b_deg"][0])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["default.csv", "default.json"]


def _bar_count(text: str) -> int:
    """The runs done in the last tqdm update of a stderr text (``N/M [``), 0 before the first."""
    counts = re.findall(r"(\d+)/\d+ \[", text)
    return int(counts[-1]) if counts else 0


@pytest.mark.slow
def test_ctrl_c_in_a_sweep_writes_the_finished_runs_and_says_so_in_one_line(tmp_path):
    """SIGINT to the whole process group (as a terminal's Ctrl-C) once the first 100 runs are done: exit code 130,
    one line and no traceback, and roa.csv with every start: the finished ones (error 0 or 1), the rest error 2."""
    process = subprocess.Popen(
        [str(ACROBIKE), "roa", "default", "--set", "disturbance.magnitude=0", "--theta-b-deg=-1:1:20",
         "--theta-p-deg=-2:2:20", "--stop-time", "1", "--workers", "1", "--progress", "--out", str(tmp_path)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    err = b""
    deadline = time.monotonic() + 240
    while _bar_count(err.decode()) < 100 and time.monotonic() < deadline and process.poll() is None:
        err += os.read(process.stderr.fileno(), 4096)
    assert _bar_count(err.decode()) >= 100, err.decode()
    os.killpg(process.pid, signal.SIGINT)
    out, rest = process.communicate(timeout=60)
    text = (err + rest).decode()
    assert process.returncode == 130, text
    assert "Traceback" not in text and "distributed" not in text, text
    lines = [line for line in re.split(r"[\r\n]+", text) if line.strip() and not re.search(r"\d+/\d+ \[", line)]
    assert len(lines) == 1 and lines[0].startswith("acrobike: interrupted (Ctrl-C) after "), lines
    done = int(re.search(r"after (\d+) of 400 runs", lines[0]).group(1))
    table = np.genfromtxt(tmp_path / "roa.csv", delimiter=",", names=True)
    assert len(table) == 400 and 100 <= done < 400
    assert np.sum(table["error"] != 2) == done and np.all(np.isnan(table["peak_tau"][table["error"] == 2]))
    assert np.all(np.isfinite(table["peak_tau"][table["error"] == 0]))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["roa.csv"], "no plot after Ctrl-C"


class _Stop(Exception):
    """Raised by a stand-in for the workers' start: the order of calls up to it is what a test checks."""


def _record_prepare(monkeypatch, calls):
    from orchestrator.engines import batch

    def prepare(announce=print):
        calls.append("prepare")
        announce("compiling the batch engine, once: about a minute")

    monkeypatch.setattr(batch, "prepare", prepare)


@pytest.mark.parametrize("argv, module, workers", [
    (["roa", "default", "--theta-b-deg", "0:1:2", "--theta-p-deg", "0", "--stop-time", "0.5"], "distributed",
     "LocalCluster"),
    (["sweep", "default", "--vary", "controller.kp=500:700:2", "--stop-time", "0.5"], "distributed", "LocalCluster"),
    (["report", "--no-halving"], "distributed", "LocalCluster"),
], ids=["roa", "sweep", "report"])
def test_the_engine_is_compiled_in_the_parent_and_said_so_before_the_workers_start(argv, module, workers,
                                                                                  monkeypatch, capsys, tmp_path):
    """roa, sweep and report (their local Dask cluster): batch.prepare first, its line on stderr, then the
    workers."""
    import importlib

    from orchestrator.cli import main

    calls = []
    _record_prepare(monkeypatch, calls)

    def start(*args, **kwargs):
        calls.append("workers")
        raise _Stop

    monkeypatch.setattr(importlib.import_module(module), workers, start)
    out = tmp_path / "report.md" if argv[0] == "report" else tmp_path
    with pytest.raises(_Stop):
        main([*argv, "--out", str(out)])
    assert calls == ["prepare", "workers"]
    assert capsys.readouterr().err == "compiling the batch engine, once: about a minute\n"
    assert list(tmp_path.iterdir()) == []


def test_prepare_says_it_compiles_only_when_the_build_is_not_cached(monkeypatch):
    from orchestrator.engines import batch, jit

    monkeypatch.setattr(jit, "available", lambda: True)
    monkeypatch.setattr(batch, "simulate_batch", lambda *args, **kwargs: None)
    lines = []
    for cached in (False, True):
        monkeypatch.setattr(batch, "_ready", False)
        monkeypatch.setattr(jit, "cached", lambda function, cached=cached: cached)
        batch.prepare(announce=lines.append)
    assert lines == ["compiling the batch engine, once: about a minute"]


def test_the_report_of_an_installed_package_is_refused_before_any_run(monkeypatch, capsys, tmp_path):
    """Installed, the package has no docs/ beside it: `acrobike report` says so in one line, exit code 2, and
    neither runs anything nor writes into the package's folder."""
    from orchestrator.cli import main
    from orchestrator.studies import report

    site = tmp_path / "site-packages"
    monkeypatch.setattr(report, "TEMPLATE", site / "docs" / "reproduction.in.md")
    monkeypatch.setattr(report, "REPORT", site / "docs" / "reproduction.md")
    monkeypatch.setattr(report, "_run_all", lambda *args, **kwargs: pytest.fail("ran before checking its inputs"))
    assert main(["report"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "reproduction.in.md in docs/ of a source checkout" in err, err
    assert not site.exists()


def test_a_report_into_a_folder_that_cannot_be_written_is_refused_before_any_run(monkeypatch, capsys, tmp_path):
    from orchestrator.cli import main
    from orchestrator.studies import report

    monkeypatch.setattr(report, "_run_all", lambda *args, **kwargs: pytest.fail("ran before checking its inputs"))
    (tmp_path / "file").write_text("")
    assert main(["report", "--out", str(tmp_path / "file" / "report.md")]) == 2
    assert "is not a writable folder" in capsys.readouterr().err


def _fake_table(names, count):
    from orchestrator.studies import sweeps

    inputs = [tuple(float(i) for _ in names) for i in range(count)]
    results = [sweeps.failed() | {"error": 0, "balanced": i % 2, "peak_tau": 1.0 + i} for i in range(count)]
    return sweeps._table(names, inputs, results)


def test_roa_and_sweep_tags_keep_their_files_apart(monkeypatch, capsys, tmp_path):
    from orchestrator.cli import main
    from orchestrator.studies import sweeps

    monkeypatch.setattr(sweeps, "roa_map", lambda *a, **k: _fake_table([n for n, _ in sweeps.ROA_AXES], 3))
    monkeypatch.setattr(sweeps, "sweep", lambda *a, **k: _fake_table(["controller.kp"], 2))
    roa = ["roa", "default", "--theta-b-deg", "0:1:3", "--theta-p-deg", "0", "--out", str(tmp_path)]
    sweep = ["sweep", "default", "--vary", "controller.kp=500:700:2", "--out", str(tmp_path)]
    assert main([*roa, "--tag", "a"]) == 0 and main(roa) == 0 and main([*sweep, "--tag", "b"]) == 0
    assert f"map: {tmp_path / 'roa-a.csv'}, {tmp_path / 'roa-a.png'}" in capsys.readouterr().out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["roa-a.csv", "roa-a.json", "roa-a.png", "roa.csv",
                                                          "roa.json", "roa.png", "sweep-b.csv", "sweep-b.json",
                                                          "sweep-b.png"]
    assert len((tmp_path / "roa-a.csv").read_text().splitlines()) == 4
    assert (tmp_path / "sweep-b.csv").read_text().startswith("controller_kp,balanced,")
    monkeypatch.setattr(sweeps, "roa_map", lambda *a, **k: pytest.fail("ran before checking --tag"))
    assert main([*roa, "--tag", "a/b"]) == 2
    assert "--tag takes letters" in capsys.readouterr().err


@pytest.mark.slow
def test_concurrent_roa_maps_into_one_folder_leave_one_whole_map(tmp_path):
    """Three `acrobike roa` of 1, 2 and 3 starts at once into one folder: roa.csv is one of them, whole."""
    from distributed import LocalCluster
    from PIL import Image

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        runs = {n: _acrobike("roa", "default", f"--theta-b-deg=0:0.2:{n}", "--theta-p-deg", "0", "--stop-time", "0.5",
                             "--scheduler", cluster.scheduler_address, "--out", str(tmp_path)) for n in (1, 2, 3)}
        for run in runs.values():
            out, err = run.communicate(timeout=300)
            assert run.returncode == 0 and "Traceback" not in err, err
    table = np.atleast_1d(np.genfromtxt(tmp_path / "roa.csv", delimiter=",", names=True, invalid_raise=True))
    assert len(table) in runs
    np.testing.assert_allclose(table["theta_b_deg"], np.linspace(0.0, 0.2, len(table)), rtol=0, atol=1e-12)
    assert np.all(table["error"] == 0) and np.all(np.isfinite(table["peak_tau"]))
    with Image.open(tmp_path / "roa.png") as png:
        png.verify()
    assert json.loads((tmp_path / "roa.json").read_text())["options"]["theta_b_deg"] == f"0:0.2:{len(table)}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["roa.csv", "roa.json", "roa.png"]
