"""`acrobike roa` / `acrobike sweep` and their API (orchestrator.studies.sweeps) on a local and on a started Dask
cluster."""

import math
import shutil
import socket
import subprocess
import sys

import numpy as np
import pytest

from orchestrator.cli import main
from orchestrator.config.scenario import load_scenario
from orchestrator.engines.direct import simulate_direct
from orchestrator.runtypes import RECORD_DTYPE
from orchestrator.studies import sweeps


def _scenario(stop_time=3.0):
    s = load_scenario("fig4_04_1khz")
    s.stop_time = stop_time
    return s


def _rows(theta_b_deg, tail_deg):
    """A synthetic trace: 1 ms records over 2 s, θb as given, θp = tail_deg from t = 1 s, everything else 0."""
    t = np.arange(0.0, 2.0 + 1e-9, 1e-3)
    rows = np.zeros(len(t), dtype=RECORD_DTYPE)
    rows["time"], rows["theta_b_deg"] = t, theta_b_deg
    rows["theta_p_deg"][t >= 1.0] = tail_deg
    return rows


@pytest.fixture
def client(dask_client):
    """The session's in-process cluster: these tests are about the tables; worker processes are
    test_a_started_dask_scheduler_and_worker_give_the_local_result's."""
    return dask_client


def test_balanced_criterion_and_time_to_balance():
    rows = _rows(np.where(np.arange(2001) < 700, 1.0, 0.01), 0.0)
    result = sweeps.evaluate(rows)
    assert result["time_to_balance"] == pytest.approx(0.7) and result["balanced"] == 1
    late = _rows(np.where(np.arange(2001) < 1600, 1.0, 0.0), 0.0)
    assert sweeps.evaluate(late)["balanced"] == 0, "settled only 0.4 s before the end"
    assert math.isnan(sweeps.evaluate(late)["time_to_balance"]), "no time to balance for a run not balanced"
    off = _rows(0.0, 0.06)
    assert math.isnan(sweeps.evaluate(off)["time_to_balance"]) and sweeps.evaluate(off)["balanced"] == 0


@pytest.mark.parametrize("text, values", [("0:1:3", [0.0, 0.5, 1.0]), ("2", [2.0]), ("-1:-1:1", [-1.0])])
def test_ranges(text, values):
    assert sweeps.parse_range(text, "x").tolist() == values


@pytest.mark.parametrize("text", ["0:1", "0:1:0", "a:1:2", "0:1:2.5", "0:inf:2"])
def test_bad_ranges_are_refused(text):
    with pytest.raises(ValueError, match="A:B:N"):
        sweeps.parse_range(text, "--theta-b-deg")


def test_roa_map_on_a_local_cluster_equals_the_direct_runs(client):
    scenario = _scenario()
    table = sweeps.roa_map(scenario, [0.2, 0.9], [0.0, 1.2], client=client)
    assert len(table) == 4
    for row in table:
        s = scenario.with_set([f"plant.theta_b0_deg={row['theta_b_deg']}", f"plant.theta_p0_deg={row['theta_p_deg']}"])
        expected = sweeps.evaluate(simulate_direct(s.to_setup()))
        for key, value in expected.items():
            assert row[key] == pytest.approx(value, nan_ok=True, rel=0, abs=0), key
    assert set(table["balanced"]) == {0, 1}, "the grid spans the region's edge"


def test_both_engines_give_the_same_table_with_the_motor_in_the_loop(client):
    scenario = load_scenario("default").with_set(["disturbance.magnitude=0"])
    scenario.stop_time = 0.6
    batch = sweeps.roa_map(scenario, [0.2, 0.9], [0.0, 1.0], client=client)
    scalar = sweeps.roa_map(scenario, [0.2, 0.9], [0.0, 1.0], client=client, engine="scalar")
    for name in batch.dtype.names:
        np.testing.assert_array_equal(batch[name], scalar[name], err_msg=name)
    assert np.all(batch["peak_i_a"] > 0.0) and np.all(batch["error"] == 0)
    with pytest.raises(ValueError, match="engine must be one of batch, scalar"):
        sweeps.roa_map(scenario, [0.2], [0.0], client=client, engine="numpy")


def test_the_push_is_a_set_name():
    s = _scenario().with_set(["disturbance.magnitude=2.5", "disturbance.start=0.5", "disturbance.duration=0.1"])
    assert (s.disturbance.magnitude, s.disturbance.start, s.disturbance.duration) == (2.5, 0.5, 0.1)
    assert sweeps.scenario_value(s, "disturbance.duration") == 0.1
    with pytest.raises(ValueError, match="unknown disturbance parameter 'length'"):
        s.with_set(["disturbance.length=0.1"])
    with pytest.raises(ValueError, match="start and duration must be >= 0"):
        s.with_set(["disturbance.duration=-0.1"])
    with pytest.raises(ValueError, match="takes a number"):
        s.with_set(["disturbance.magnitude=true"])
    with pytest.raises(ValueError, match=r"plant.disturbance_start is the scenario's push: set disturbance.start"):
        s.with_set(["plant.disturbance_start=0.5"])
    step = s.rates.plant
    with pytest.raises(ValueError, match=r"push's end at .* is not on a plant step"):
        s.with_set([f"disturbance.duration={0.1 + step / 2!r}"])
    assert s.with_set([f"disturbance.start={0.5 + step!r}"]).disturbance.start == 0.5 + step


def test_monte_carlo_is_seeded_and_spreads_within_its_bounds(client):
    scenario = _scenario(0.5)
    a = sweeps.sweep(scenario, {"controller.kp": [600.0, 700.0]}, monte_carlo=3, spread={"plant.m_b": 10.0}, seed=4,
                     client=client)
    b = sweeps.sweep(scenario, {"controller.kp": [600.0, 700.0]}, monte_carlo=3, spread={"plant.m_b": 10.0}, seed=4,
                     client=client)
    c = sweeps.sweep(scenario, {}, monte_carlo=3, spread={"plant.m_b": 10.0}, seed=5, client=client)
    assert len(a) == 6 and a["controller_kp"].tolist() == [600.0] * 3 + [700.0] * 3
    assert np.array_equal(a["plant_m_b"], b["plant_m_b"]) and not np.array_equal(a["plant_m_b"][:3], c["plant_m_b"])
    assert np.all(np.abs(a["plant_m_b"] / 31.118 - 1.0) <= 0.1) and len(set(a["plant_m_b"])) == 6


@pytest.mark.parametrize("call, message", [
    (lambda s: sweeps.sweep(s, {}), "nothing to sweep"),
    (lambda s: sweeps.sweep(s, {"plant.m_p": [5.0]}, spread={"plant.m_b": 5.0}), "needs --monte-carlo"),
    (lambda s: sweeps.sweep(s, {"plant.m_q": [5.0]}), "unknown parameter plant.m_q"),
    (lambda s: sweeps.sweep(s, {}, monte_carlo=2, spread={"controller.strategy": 5.0}), "not a Real parameter"),
    (lambda s: sweeps.roa_map(s, [45.0], [0.0]), "beyond its limit"),
])
def test_bad_sweeps_are_refused_before_anything_runs(call, message):
    with pytest.raises(ValueError, match=message):
        call(_scenario())


def test_commands_write_their_tables_and_plots(tmp_path, capsys, client):
    scheduler = client.scheduler.address  # the tests' local cluster, instead of one per command
    assert main(["roa", "fig4_04_1khz", "--theta-b-deg=-0.9:0.3:2", "--theta-p-deg", "1.2", "--stop-time", "3",
                 "--scheduler", scheduler, "--out", str(tmp_path)]) == 0
    header = (tmp_path / "roa.csv").read_text().splitlines()[0]
    assert header == "theta_b_deg,theta_p_deg,omega_b,omega_p,balanced,time_to_balance,peak_tau,error"
    assert (tmp_path / "roa.png").stat().st_size > 5000
    assert "1 of 2 runs balanced (50.0 %)" in capsys.readouterr().out
    assert main(["sweep", "fig4_04_1khz", "--vary", "controller.kp=500:700:2", "--stop-time", "0.5",
                 "--scheduler", scheduler, "--out", str(tmp_path)]) == 0
    assert (tmp_path / "sweep.csv").read_text().startswith("controller_kp,balanced,time_to_balance,peak_tau,final_")
    assert (tmp_path / "sweep.png").is_file()
    assert main(["sweep", "fig4_04_1khz", "--spread", "plant.m_b=5%", "--out", str(tmp_path)]) == 2
    assert "needs --monte-carlo" in capsys.readouterr().err


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_started_dask_scheduler_and_worker_give_the_local_result(tmp_path):
    from distributed import Client

    dask = shutil.which("dask", path=str(__import__("pathlib").Path(sys.executable).parent)) or shutil.which("dask")
    assert dask, "the dask command comes with dask[distributed]"
    address = f"tcp://127.0.0.1:{_free_port()}"
    port = address.rsplit(":", 1)[1]
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", port, "--no-dashboard"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:   # the worker waits for the scheduler to listen (it retries its connection), so both start at once
        procs.append(subprocess.Popen([dask, "worker", address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=str(tmp_path)))
        with Client(address, timeout="20s") as client:
            client.wait_for_workers(1, timeout=30)
        scenario = _scenario(1.0)
        remote = sweeps.roa_map(scenario, [0.3, 0.8], [1.0], scheduler=address)
        for row in remote:
            s = scenario.with_set([f"plant.theta_b0_deg={row['theta_b_deg']}",
                                   f"plant.theta_p0_deg={row['theta_p_deg']}"])
            for key, value in sweeps.evaluate(simulate_direct(s.to_setup())).items():
                assert row[key] == pytest.approx(value, nan_ok=True, rel=0, abs=0), key
        assert len(remote) == 2
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            p.wait(timeout=20)


def test_the_sweep_api_is_importable_from_the_package():
    import orchestrator
    from orchestrator.config.scenario import load_scenario as loader

    assert orchestrator.roa_map is sweeps.roa_map and orchestrator.sweep is sweeps.sweep
    assert orchestrator.load_scenario is loader
    with pytest.raises(AttributeError, match="no attribute 'simulate_all'"):
        orchestrator.simulate_all  # noqa: B018
