"""Sweeps: region-of-attraction maps, parameter grids and seeded Monte Carlo, run on Dask.

Each point is one direct simulation of a scenario with ``--set`` assignments applied (the
same models as the FMUs, orchestrator.engines.direct), by one of two engines: ``batch`` (the default,
orchestrator.engines.batch: the kernels' schedule compiled, many runs per task) or ``scalar`` (the blocks as
objects, the classes the FMUs run, ``direct.run_blocks``, one run at a time): the same numbers to the
last bit. The points run on a Dask cluster:
a local one with a process per core by default, or an existing one given by its scheduler
address (its workers need this package installed). A run counts as *balanced* when, over its
last ``criterion.BALANCE_WINDOW`` seconds, both angles stay within ``criterion.BALANCE_ANGLE_DEG`` of upright and
both rates within ``criterion.BALANCE_RATE``; ``time_to_balance`` is the first output instant from which
that holds to the end of the run. A run that the model stops (a non-finite torque or state,
a division by zero in a control law, too many limit events in a sub-step) is a row with
``error`` 1, balanced 0 and NaN numbers. Ctrl-C stops a sweep: the runs not finished are not
waited for (a local cluster's workers are ended), and ``Interrupted`` carries the table of every
point, the finished runs' numbers and the rest as rows with ``error`` 2 (not run), which
``acrobike roa`` and ``sweep`` write as their CSV (no plot) before exiting with code 130.
"""

from __future__ import annotations

import contextlib
import math
import sys
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ..config.parameters import parameters, si_name
from ..config.scenario import Scenario, disturbance_field, parse_value
from ..evaluation import criterion
from ..evaluation.criterion import CRITERION
from ..output import recording

#: Points per Dask task, by engine (and for a user's controller): enough to hide the task overhead, few enough to
#: balance the cores.
POINTS_PER_TASK = {"batch": 100, "scalar": 4, "controller": 1}
ENGINES = ("batch", "scalar")
RESULT_FIELDS = (*criterion.FIELDS, "error")
ROA_AXES = (("theta_b_deg", "plant.theta_b0_deg"), ("theta_p_deg", "plant.theta_p0_deg"),
            ("omega_b", "plant.omega_b0"), ("omega_p", "plant.omega_p0"))


def parse_range(text: str, what: str) -> np.ndarray:
    """``A:B:N`` → N evenly spaced values from A to B (N = 1: A alone); a single number → itself.

    Parameters
    ----------
    text : str
        ``A:B:N`` or a number.
    what : str
        The option, for the message.

    Returns
    -------
    ndarray
    """
    parts = text.split(":")
    try:
        if len(parts) == 1:
            return np.array([float(parts[0])])
        if len(parts) != 3:
            raise ValueError
        a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise ValueError(f"{what} expects A:B:N (N a whole number ≥ 1) or a number, got {text!r}") from None
    if n < 1 or not (math.isfinite(a) and math.isfinite(b)):
        raise ValueError(f"{what} expects A:B:N with finite A, B and N ≥ 1, got {text!r}")
    return np.linspace(a, b, n)


def time_to_balance(rows: np.ndarray) -> float:
    """The first recorded instant from which the state stays balanced to the end; NaN if the end is not."""
    return evaluate(rows)["time_to_balance"]


def evaluate(rows: np.ndarray, with_motor: bool | None = None) -> dict[str, float]:
    """The numbers of one run, as the sweeps record them: the batch engine's criterion
    (orchestrator.evaluation.criterion) applied to its rows.

    Parameters
    ----------
    rows : numpy.ndarray
        ``simulate``'s rows.
    with_motor : bool, optional
        Whether the run had the drive; default: whether the rows have a current that is not all zero.

    Returns
    -------
    dict
        balanced (1 when both angles stay within 0.05° and both rates within 0.01 rad/s over the last
        0.5 s), time_to_balance [s] (NaN if it does not), peak_tau [N m], peak_i_a [A] (NaN without the
        drive), the final angles [deg], the largest |θb| and |θp| over the last 0.5 s (late_*,
        deg, wrapped), error (0).
    """
    ev = criterion.start()
    late_from = criterion.late_from(float(rows["time"][-1]), CRITERION)
    columns = ("time", "theta_b_deg", "theta_p_deg", "omega_b", "omega_p", "tau")
    current = rows["i_a"].tolist() if "i_a" in rows.dtype.names else [0.0] * len(rows)
    for row in zip(*(rows[c].tolist() for c in columns), current, strict=True):
        ev = criterion.observe(ev, *row, late_from, CRITERION)
    result = np.zeros(len(criterion.FIELDS))
    criterion.verdict(ev, CRITERION, result)
    numbers = {name: float(v) for name, v in zip(criterion.FIELDS, result.tolist(), strict=True)}
    if not (with_motor if with_motor is not None else any(current)):
        numbers["peak_i_a"] = math.nan
    return numbers | {"balanced": int(numbers["balanced"]), "error": 0}


def failed() -> dict[str, float]:
    """The result of a run the model stopped: error 1, balanced 0, no numbers."""
    return {name: math.nan for name in RESULT_FIELDS} | {"balanced": 0, "error": 1}


def not_run() -> dict[str, float]:
    """The result of a run a Ctrl-C left undone: error 2, balanced 0, no numbers."""
    return failed() | {"error": 2}


class Interrupted(KeyboardInterrupt):
    """Ctrl-C stopped a sweep; ``results`` (``run_points``) or ``table`` (``roa_map``, ``sweep``) hold every
    point: the finished runs' numbers, the rest ``not_run()`` (error 2).

    Parameters
    ----------
    results : list of dict
        Per point, in the order of the points.
    """

    def __init__(self, results: list[dict[str, float]]):
        self.results = results
        self.table: np.ndarray | None = None
        self.done = sum(r["error"] != 2 for r in results)
        super().__init__(f"interrupted after {self.done} of {len(results)} runs")


def run_point(scenario: Scenario, assignments: Sequence[str]) -> dict[str, float]:
    """One direct simulation of ``scenario`` with ``instance.name=value`` assignments, evaluated.

    A bad assignment raises ValueError; a run the model stops gives ``failed()``.

    Parameters
    ----------
    scenario : Scenario
    assignments : sequence of str
        ``--set`` assignments.

    Returns
    -------
    dict
        ``evaluate``'s numbers and ``error``.
    """
    from ..engines.blocks import build
    from ..engines.direct import run_blocks

    setup = scenario.with_set(list(assignments)).to_setup()
    blocks = build(setup)
    try:
        return evaluate(run_blocks(blocks, setup.disturbance), with_motor=blocks.drive is not None)
    except (ValueError, RuntimeError, ArithmeticError):
        return failed()


def run_batch(scenario: Scenario, points: Sequence[Sequence[str]]) -> list[dict[str, float]]:
    """The points through the batch engine, in one call; results as ``run_point``'s.

    Parameters
    ----------
    scenario : Scenario
    points : sequence of sequence of str
        Each point's ``--set`` assignments.

    Returns
    -------
    list of dict
    """
    from ..engines.batch import simulate_batch

    setups = [scenario.with_set(list(a), check=i == 0).to_setup() for i, a in enumerate(points)]
    table, _ = simulate_batch(setups)
    return [{name: float(row[name]) for name in RESULT_FIELDS[:-1]} | {"balanced": int(row["balanced"]),
                                                                      "error": int(row["status"] != 0)}
            for row in table]


def run_controller_point(scenario: Scenario, assignments: Sequence[str], controller) -> dict[str, float]:
    """One run of a user's controller (``run.simulate``'s ``controller``: an FMU through the master in a watched
    child process, or a Python controller in-process), evaluated; a run that fails, hangs or gives non-finite
    values gives ``failed()``.

    Parameters
    ----------
    scenario : Scenario
    assignments : sequence of str
        ``--set`` assignments.
    controller : str or class
        An FMU's path, ``"FILE.py:Class"`` or a class.

    Returns
    -------
    dict
        ``evaluate``'s numbers and ``error``.
    """
    from ..run import simulate

    setup = scenario.with_set(list(assignments))
    try:
        return evaluate(simulate(setup, controller=controller))
    except Exception:  # noqa: BLE001 - a user's controller may fail in any way: the run counts as failed
        return failed()


def _run_chunk(scenario: Scenario, chunk: list[tuple[str, ...]], engine: str,
               controller=None) -> list[dict[str, float]]:
    if controller is not None:
        return [run_controller_point(scenario, a, controller) for a in chunk]
    if engine == "batch":
        return run_batch(scenario, chunk)
    return [run_point(scenario, a) for a in chunk]


def check_controller(scenario: Scenario, controller) -> None:
    """ControllerInterfaceError (a ValueError) unless the user's controller fits the scenario's loop: an FMU's
    interface, or a Python controller's class."""
    from ..external import check_controller_fmu, is_fmu, python_controller

    if is_fmu(controller):
        check_controller_fmu(controller, "motor" in scenario.instances)
    else:
        python_controller(controller)


@contextlib.contextmanager
def _sigint_ignored():
    """SIGINT ignored while the block runs (in the main thread; elsewhere there are no signal handlers)."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@dataclass
class Cluster:
    """A Dask client: on an existing scheduler (``address``) or on a local cluster, one process per core
    (``workers`` processes). ``processes=False`` (default: ACROBIKE_DASK_PROCESSES=0 in the environment) makes the
    local workers threads of this process: no worker start-up, for small sweeps and tests."""

    address: str | None = None
    workers: int | None = None
    processes: bool | None = None

    def __enter__(self):
        from distributed import Client, LocalCluster

        if self.address:
            try:
                self.client = Client(self.address, timeout="10s")
            except OSError as exc:
                raise ValueError(f"no Dask scheduler at {self.address}: {exc}") from None
            self.cluster = None
        else:
            import logging
            import os

            # the workers start with SIGINT ignored (and keep it so): Ctrl-C on a terminal reaches every process
            # of its group, and only this one is to stop the sweep; no warnings when it stops busy workers
            processes = self.processes
            if processes is None:
                processes = os.environ.get("ACROBIKE_DASK_PROCESSES", "1") != "0"
            with _sigint_ignored():
                self.cluster = LocalCluster(n_workers=self.workers or os.cpu_count() or 1, threads_per_worker=1,
                                            processes=processes, dashboard_address=":0", silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
        return self.client

    def stop_workers(self) -> None:
        """End a local cluster's worker processes at once (SIGTERM), busy or not: after Ctrl-C, the runs they are
        in are not waited for. An existing cluster's workers are left running."""
        import os
        import signal

        if self.cluster is None:
            return
        for nanny in list(self.cluster.workers.values()):
            # the nanny's worker process (an in-process worker has none: it stops with the cluster)
            pid = getattr(getattr(getattr(nanny, "process", None), "process", None), "pid", None)
            if pid is not None:
                with contextlib.suppress(OSError):
                    os.kill(pid, signal.SIGTERM)

    def __exit__(self, *exc):
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def run_points(scenario: Scenario, points: list[tuple[str, ...]], scheduler: str | None = None,
               workers: int | None = None, progress: bool | None = None, client=None,
               engine: str = "batch", controller=None) -> list[dict[str, float]]:
    """Run every point (a tuple of assignments) on Dask with ``engine`` (batch or scalar); results in the
    order of ``points``.

    The cluster: ``client`` (a distributed.Client to reuse), else the scheduler at ``scheduler``,
    else a local one with ``workers`` processes (default: one per core). The first and last points
    (a grid's corners) are checked before anything runs, so a bad name or an out-of-range grid
    raises ValueError at once; a bad Monte Carlo draw raises it from its worker. ``progress``: a
    tqdm bar on stderr (default: when stderr is a terminal). Ctrl-C (SIGINT, in the main thread) stops it:
    ``Interrupted`` with every point's result, ``not_run()`` (error 2) for the runs not finished.

    Parameters
    ----------
    scenario : Scenario
        The base scenario.
    points : list of tuple of str
        Each point's ``--set`` assignments.
    scheduler : str, optional
        Address of a running Dask scheduler.
    workers : int, optional
        Processes of the local cluster (default: one per core).
    progress : bool, optional
        A tqdm bar on stderr; default: when stderr is a terminal.
    client : distributed.Client, optional
        A client to reuse.
    engine : str
        ``batch`` (the kernels' schedule, numba's build; compiled here, once, before any worker starts) or
        ``scalar`` (the blocks as objects, the classes the FMUs run; ``direct.run_blocks``).
    controller : str or class, optional
        A user's controller in place of the Supervisor (``run_controller_point``), one run per task, checked
        before anything runs; ``engine`` does not apply.

    Returns
    -------
    list of dict
        Per point: balanced, time_to_balance, peak_tau, peak_i_a, final angles, late angles, error.

    Raises
    ------
    Interrupted
        On Ctrl-C (a KeyboardInterrupt), with the results so far.
    """
    engine = _checked_engine(scenario, points, engine, controller)
    size = POINTS_PER_TASK[engine]
    chunks = [points[i:i + size] for i in range(0, len(points), size)]
    show = sys.stderr.isatty() if progress is None else progress
    results, stopped = _run_chunks(scenario, chunks, engine, controller, client, scheduler, workers, show)
    done = [r for chunk, result in zip(chunks, results, strict=True) for r in (result or [not_run()] * len(chunk))]
    if stopped:
        raise Interrupted(done)
    return done


def _checked_engine(scenario: Scenario, points: list[tuple[str, ...]], engine: str, controller) -> str:
    """The engine the points run on (``controller`` for a user's controller), once the grid's corners and the
    controller are checked; the batch engine compiled, here, before any worker starts."""
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    for point in points[:1] + points[-1:]:
        scenario.with_set(list(point))
    if controller is not None:
        check_controller(scenario, controller)
        return "controller"
    if engine == "batch":
        from ..engines.batch import prepare

        prepare(announce=lambda text: print(text, file=sys.stderr))
    return engine


def _run_chunks(scenario, chunks, engine, controller, client, scheduler, workers, show):
    """Each chunk of points as one Dask task on ``client`` (else a cluster of its own), until all are done or
    Ctrl-C: (each chunk's results, None where it did not finish; whether Ctrl-C stopped it)."""
    from tqdm import tqdm

    from ..interrupt import StopOnSigint

    results: list[list[dict[str, float]] | None] = [None] * len(chunks)
    cluster = None if client else Cluster(scheduler, workers)
    with StopOnSigint() as stop, contextlib.nullcontext(client) if client else cluster as client, \
            tqdm(total=sum(map(len, chunks)), disable=not show, unit="run") as bar:
        scattered = client.scatter(scenario, broadcast=True, hash=False)
        futures = {client.submit(_run_chunk, scattered, chunk, engine, controller, pure=False): i
                   for i, chunk in enumerate(chunks)}
        for future, i in _completed(futures, stop):
            results[i] = future.result()
            bar.update(len(chunks[i]))
        if stop():
            client.cancel(list(futures))
            if cluster is not None:
                cluster.stop_workers()
    return results, stop()


def _completed(futures: dict, stop: Callable[[], bool], poll: float = 0.2):
    """Yield (future, value) of ``futures`` as each finishes, until all have or ``stop()`` is true (checked every
    ``poll`` seconds)."""
    from distributed import TimeoutError, wait

    pending = set(futures)
    while pending and not stop():
        try:
            done, pending = wait(pending, timeout=poll, return_when="FIRST_COMPLETED")
        except TimeoutError:
            continue
        for future in done:
            yield future, futures[future]


# ----- region of attraction ---------------------------------------------------------------------
def roa_map(scenario: Scenario, theta_b_deg, theta_p_deg, omega_b=(0.0,), omega_p=(0.0,),
            controller_model: str | None = None, **run) -> np.ndarray:
    """Region of attraction: balanced or not from every start of a grid (``acrobike roa``).

    Parameters
    ----------
    scenario : Scenario
        The base scenario; each run starts at rest unless the rates are given.
    theta_b_deg, theta_p_deg : sequence of float
        The start angles [deg].
    omega_b, omega_p : sequence of float
        The start rates [rad/s].
    controller_model : str, optional
        ``nominal`` or ``exact`` (``Scenario.with_controller_model``); default: the scenario's own.
    **run
        client, scheduler, workers, progress, engine, controller (see ``run_points``).

    Returns
    -------
    numpy.ndarray
        A structured array, one row per start: the four start values, then ``evaluate``'s fields.
    """
    scenario = scenario.with_controller_model(controller_model or scenario.controller_model)
    grid = [(tb, tp, wb, wp) for tb in theta_b_deg for tp in theta_p_deg for wb in omega_b for wp in omega_p]
    points = [tuple(f"{key}={float(v)!r}" for (_, key), v in zip(ROA_AXES, start, strict=True)) for start in grid]
    return _run_table([name for name, _ in ROA_AXES], grid, scenario, points, run)


# ----- parameter sweeps and Monte Carlo ---------------------------------------------------------
def scenario_value(scenario: Scenario, name: str) -> float:
    """The scenario's value of a ``--set`` name (``plant.m_p``, ``controller.alpha_deg``), in that name's unit.

    Parameters
    ----------
    scenario : Scenario
    name : str
        ``instance.name`` or ``disturbance.field``.

    Returns
    -------
    float
    """
    if "." not in name:
        raise ValueError(f"expected instance.name, got {name!r}")
    instance, key = name.split(".", 1)
    if instance == "disturbance":
        return float(getattr(scenario.disturbance, disturbance_field(key)))
    if instance not in scenario.instances:
        raise ValueError(f"unknown instance {instance!r} in {name!r}; this system has {', '.join(scenario.instances)}")
    base, in_deg = si_name(instance, key)
    spec = parameters(instance)[base]
    if spec["type"] != "Real":
        raise ValueError(f"{name} is not a Real parameter; only Reals can be spread")
    value = float(scenario.params[instance].get(base, spec["start"]))
    return math.degrees(value) if in_deg else value


def sweep(scenario: Scenario, vary: dict[str, Sequence[float]] | None = None, monte_carlo: int = 0,
          spread: dict[str, float] | None = None, seed: int = 0, controller_model: str | None = None,
          **run) -> np.ndarray:
    """Parameter sweep and Monte Carlo on Dask (``acrobike sweep``).

    Parameters
    ----------
    scenario : Scenario
        The base scenario.
    vary : dict, optional
        ``--set`` name → values: the grid (all combinations).
    monte_carlo : int
        Draws per grid point (0: each point once).
    spread : dict, optional
        ``--set`` name → percent: each draw takes it uniformly within ±percent of the scenario's value.
    seed : int
        Seed of the draws.
    controller_model : str, optional
        ``nominal``: the controller's model stays the scenario's plant, so that the varied and drawn plant
        parameters change the plant only (``Scenario.with_controller_model``); ``exact``: the controller is
        redesigned for each plant. Default: nominal with ``spread``, else the scenario's own.
    **run
        client, scheduler, workers, progress, engine, controller (see ``run_points``).

    Returns
    -------
    numpy.ndarray
        A structured array, one row per run: the varied and drawn values, then ``evaluate``'s fields.
    """
    vary, spread = dict(vary or {}), dict(spread or {})
    scenario = scenario.with_controller_model(controller_model or ("nominal" if spread else scenario.controller_model))
    if spread and not monte_carlo:
        raise ValueError("--spread needs --monte-carlo N")
    if not vary and not (monte_carlo and spread):
        raise ValueError("nothing to sweep: give --vary NAME=A:B:N, or --monte-carlo N with --spread NAME=P%")
    for name in set(vary) & set(spread):
        raise ValueError(f"{name} is both varied and spread")
    names = list(vary) + list(spread)
    grid: list[tuple[float, ...]] = [()]
    for values in vary.values():
        grid = [g + (float(v),) for g in grid for v in values]
    rng = np.random.default_rng(seed)
    centres = {name: scenario_value(scenario, name) for name in spread}
    rows = [g + drawn for g in grid for drawn in monte_carlo_draws(centres, spread, max(1, monte_carlo), rng)]
    points = [tuple(f"{n}={float(v)!r}" for n, v in zip(names, row, strict=True)) for row in rows]
    return _run_table(names, rows, scenario, points, run)


def monte_carlo_draws(centres: dict[str, float], spread: dict[str, float], count: int,
                      rng: np.random.Generator) -> list[tuple[float, ...]]:
    """``count`` draws, each name uniformly within ±spread percent of its centre, in ``spread``'s order.

    Parameters
    ----------
    centres : dict
        ``--set`` name → the scenario's value.
    spread : dict
        ``--set`` name → percent.
    count : int
        Draws.
    rng : numpy.random.Generator
        The seeded generator; ``sweep`` draws every grid point's from one.

    Returns
    -------
    list of tuple
        One tuple of values per draw.
    """
    return [tuple(centres[n] * (1.0 + spread[n] / 100.0 * rng.uniform(-1.0, 1.0)) for n in spread)
            for _ in range(count)]


def parse_assignment_range(text: str) -> tuple[str, np.ndarray]:
    """``NAME=A:B:N`` → (NAME, values)."""
    if "=" not in text:
        raise ValueError(f"--vary expects NAME=A:B:N, got {text!r}")
    name, raw = text.split("=", 1)
    return name.strip(), parse_range(raw, f"--vary {name.strip()}")


def parse_spread(text: str) -> tuple[str, float]:
    """``NAME=P%`` (or ``NAME=P``) → (NAME, P), P > 0."""
    if "=" not in text:
        raise ValueError(f"--spread expects NAME=P%, got {text!r}")
    name, raw = text.split("=", 1)
    value = parse_value(raw.strip().rstrip("%"), text)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 < value < 100.0:
        raise ValueError(f"--spread {text!r}: P must be a percentage between 0 and 100")
    return name.strip(), float(value)


def _run_table(names: list[str], inputs: list[tuple[float, ...]], scenario: Scenario, points: list[tuple[str, ...]],
               run: dict) -> np.ndarray:
    """``run_points`` as a table (``_table``); on Ctrl-C, ``Interrupted`` with the table of every point."""
    try:
        return _table(names, inputs, run_points(scenario, points, **run))
    except Interrupted as exc:
        exc.table = _table(names, inputs, exc.results)
        raise


def _table(names: list[str], inputs: list[tuple[float, ...]], results: list[dict[str, float]]) -> np.ndarray:
    fields = list(results[0]) if results else []
    dtype = [(n.replace(".", "_"), "f8") for n in names] + [(f, "i4" if f in ("balanced", "error") else "f8")
                                                            for f in fields]
    out = np.zeros(len(inputs), dtype=dtype)
    for i, (values, result) in enumerate(zip(inputs, results, strict=True)):
        out[i] = tuple(values) + tuple(result[f] for f in fields)
    return out


def success_fraction(table: np.ndarray) -> float:
    """The fraction of runs of a sweep table that balanced."""
    return float(np.mean(table["balanced"])) if len(table) else math.nan


def write_table(path, table: np.ndarray, drop: Callable[[str], bool] = lambda name: False):
    """CSV of a sweep or map, one header row; ``drop`` names columns to leave out.

    Parameters
    ----------
    path : Path
    table : ndarray
        The sweep's table.
    drop : callable
        Column name → whether to leave it out.

    Returns
    -------
    Path
    """
    return recording.write_table(path, table, [n for n in table.dtype.names if not drop(n)], digits=10)


def summary_line(table: np.ndarray) -> str:
    """One line for the console: how many runs balanced and what fraction."""
    n = len(table)
    line = f"{int(np.sum(table['balanced']))} of {n} runs balanced ({100 * success_fraction(table):.1f} %)"
    errors = int(np.sum(table["error"] == 1)) if "error" in (table.dtype.names or ()) else 0
    return line + (f"; {errors} stopped by the model (error 1: non-finite torque or state, or too many limit "
                   f"events)" if errors else "")


# ----- plots --------------------------------------------------------------------------------------
def plot_roa(table: np.ndarray, path, title: str = "", box_deg: tuple[float, float] = (0.6, 1.2)):
    """The map over (θb, θp) at the first rates of the grid: time to balance as colour, failures as
    crosses, the region of attraction of Eq. 4.18 as a box.

    Parameters
    ----------
    table : ndarray
        ``roa_map``'s table.
    path : Path
        The PNG to write.
    title : str
    box_deg : tuple of float
        The region's half-widths (θb, θp) [deg].

    Returns
    -------
    Path
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    first = (table["omega_b"] == table["omega_b"][0]) & (table["omega_p"] == table["omega_p"][0])
    t = table[first]
    ok = t["balanced"] == 1
    fig, ax = plt.subplots(figsize=(6, 4.8), constrained_layout=True)
    tb, tp = np.unique(t["theta_b_deg"]), np.unique(t["theta_p_deg"])
    if len(t) > 400 and len(tb) * len(tp) == len(t) and len(tb) > 1 and len(tp) > 1:
        # a full grid: cells, failed ones grey
        order = np.lexsort((t["theta_p_deg"], t["theta_b_deg"]))
        ttb = np.where(ok, t["time_to_balance"], np.nan)[order].reshape(len(tb), len(tp)).T
        ax.pcolormesh(tb, tp, np.where(np.isnan(ttb), 1.0, np.nan), cmap="Greys", vmin=0.0, vmax=4.0,
                      shading="nearest")
        sc = ax.pcolormesh(tb, tp, ttb, cmap="viridis", shading="nearest")
        ax.scatter([], [], marker="s", color="0.75", label="failed")
    else:
        sc = ax.scatter(t["theta_b_deg"][ok], t["theta_p_deg"][ok], c=t["time_to_balance"][ok], s=18,
                        cmap="viridis", label="balanced")
        ax.scatter(t["theta_b_deg"][~ok], t["theta_p_deg"][~ok], marker="x", s=14, color="0.5", label="failed")
    if ok.any():
        fig.colorbar(sc, ax=ax, label="time to balance [s]")
    bx, bp = box_deg
    ax.add_patch(matplotlib.patches.Rectangle((-bx, -bp), 2 * bx, 2 * bp, fill=False, color="C3",
                                              label="Eq. 4.18 region"))
    ax.set_xlabel(r"$\theta_b(0)$ [deg]")
    ax.set_ylabel(r"$\theta_p(0)$ [deg]")
    ax.legend(loc="upper right", fontsize=7)
    ax.set_title(f"{title} (ω_b = {t['omega_b'][0]:g}, ω_p = {t['omega_p'][0]:g} rad/s)", fontsize=8)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def plot_sweep(table: np.ndarray, varied: list[str], path, title: str = "", spread: dict[str, float] | None = None):
    """The sweep's plot: for a grid of one varied name the balanced fraction (over the Monte Carlo draws) against
    it, of two a map of it, of more the fraction against each; then, for each spread name, every run's outcome
    against its drawn value. The title gives N and the spreads.

    Parameters
    ----------
    table : ndarray
        ``sweep``'s table.
    varied : list of str
        The varied names.
    path : Path
        The PNG to write.
    title : str
        The scenario, first in the title.
    spread : dict, optional
        The spread names and their percentages (``sweep``'s ``spread``); default: the table's other inputs,
        without their percentages.

    Returns
    -------
    Path
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    inputs = list(table.dtype.names[: table.dtype.names.index("balanced")])
    varied_cols = [v.replace(".", "_") for v in varied]
    if spread is None:
        spread = {n.replace("_", ".", 1): math.nan for n in inputs if n not in varied_cols}
    grid_panels = 1 if len(varied) in (1, 2) else len(varied)
    height = 1.4 + 3.0 * grid_panels + 2.2 * len(spread)
    fig, axes = plt.subplots(grid_panels + len(spread), 1, figsize=(6.4, height), constrained_layout=True,
                             squeeze=False)
    axes = list(axes[:, 0])
    if len(varied) == 2:
        _plot_grid_map(fig, axes[0], table, varied)
    else:
        for ax, name in zip(axes, varied, strict=False):
            _plot_fraction(ax, table, name)
    for ax, name in zip(axes[grid_panels:], spread, strict=True):
        _plot_outcomes(ax, table, name)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.suptitle(sweep_title(table, title, spread), fontsize=9)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def sweep_title(table: np.ndarray, scenario: str, spread: dict[str, float]) -> str:
    """The sweep plot's title: the scenario, N, how many balanced, and the spreads (±P %)."""
    balanced = int(np.sum(table["balanced"]))
    text = f"{scenario}: N = {len(table)} runs, {balanced} balanced ({100 * success_fraction(table):.0f} %)"
    spreads = [name if math.isnan(p) else f"{name} ±{p:g} %" for name, p in spread.items()]
    return text + ("\nuniform spread: " + ", ".join(spreads) if spreads else "")


def axis_label(name: str) -> str:
    """A ``--set`` name with its unit, for an axis: ``plant.m_p [kg]``, ``plant.theta_b0_deg [deg]``."""
    unit = ""
    instance, _, key = name.partition(".")
    with contextlib.suppress(ValueError, KeyError):
        if instance == "disturbance":
            unit = "N m" if disturbance_field(key) == "magnitude" else "s"
        else:
            base, in_deg = si_name(instance, key)
            unit = "deg" if in_deg else parameters(instance)[base]["unit"] or ""
    return f"{name} [{unit}]" if unit and unit != "1" else name


def _column(table: np.ndarray, name: str) -> np.ndarray:
    return table[name.replace(".", "_")]


def _plot_fraction(ax, table: np.ndarray, name: str) -> None:
    """The balanced fraction of the runs at each value of ``name``."""
    values = _column(table, name)
    keys = np.unique(values)
    ax.plot(keys, [np.mean(table["balanced"][values == k]) for k in keys], "o-")
    ax.set_xlabel(axis_label(name))
    ax.set_ylabel("balanced fraction")
    ax.set_ylim(-0.05, 1.05)


def _plot_grid_map(fig, ax, table: np.ndarray, varied: list[str]) -> None:
    """The balanced fraction over a grid of two names, as coloured squares."""
    cols = np.column_stack([_column(table, v) for v in varied])
    keys = np.unique(cols, axis=0)
    frac = np.array([np.mean(table["balanced"][np.all(cols == k, axis=1)]) for k in keys])
    sc = ax.scatter(keys[:, 0], keys[:, 1], c=frac, cmap="viridis", vmin=0.0, vmax=1.0, s=40, marker="s")
    fig.colorbar(sc, ax=ax, label="balanced fraction")
    ax.set_xlabel(axis_label(varied[0]))
    ax.set_ylabel(axis_label(varied[1]))


def _plot_outcomes(ax, table: np.ndarray, name: str) -> None:
    """Each run's outcome (balanced or not, spread a little apart) against its drawn value of ``name``."""
    values = _column(table, name)
    ok = table["balanced"] == 1
    jitter = np.random.default_rng(0).uniform(-0.12, 0.12, len(table))
    ax.scatter(values[ok], 1.0 + jitter[ok], s=12, color="C2", label=f"balanced ({int(ok.sum())})")
    ax.scatter(values[~ok], jitter[~ok], s=12, marker="x", color="C3", label=f"not balanced ({int((~ok).sum())})")
    ax.set_yticks([0.0, 1.0], ["not balanced", "balanced"])
    ax.set_ylim(-0.4, 1.4)
    ax.set_xlabel(axis_label(name) + ", drawn")
    ax.legend(loc="center right", fontsize=7)
