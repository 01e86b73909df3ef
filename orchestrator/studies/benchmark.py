"""A robustness benchmark of swing-up controllers: fixed, seeded cases per category, each scored by the
fraction of its runs up at 10 s (``acrobike benchmark``, docs/benchmark.md).

Every case starts the ``swingup`` scenario (Table 2.1's plant, thesis limits, controller and plant at 1 kHz,
ideal actuator) from rest with the bicycle on a stop; a run scores when it is *up*: over the last 0.5 s of its
10 s, |θb| ≤ ``UP_THETA_B_DEG`` and |θp| ≤ ``UP_THETA_P_DEG`` (held near upright, off the stops). The
sweeps' stricter *balanced* (orchestrator.evaluation.criterion: within 0.05° and 0.01 rad/s) is counted too; sensor
noise keeps a balancing controller from it. The categories:

- ``nominal``: the 46 rest starts of docs/swingup.md (bicycle on either stop, θp = −110°, −100°, …, 110°);
- ``model ±10 %``, ``model ±20 %``: m_b, m_p, r_b, r_p and l each drawn uniformly within ±10 % (±20 %) of
  Table 2.1's, the controller's model left at Table 2.1 (a fixed controller on perturbed plants);
- ``sensors``: the sensors of ``default_sensors`` (potentiometer quantisation and noise, IMU noise, bias
  and drift, a seeded noise draw per run) between plant and controller;
- ``delay``: the measurements delayed by 1 to 20 ms (whole samples, drawn uniformly);
- ``pushes``: a push of 2 to 30 N m on the bicycle for 0.1 s, either way, starting between 1 s and 4 s,
  from rest upright (the balance must hold it or the swing-up win it back);
- ``bicycle drive``: the 46 starts through the bicycle's own drive (72:1, 24 V, 14.7 A, Table 2.2);
- ``swingup_motor drive``: the 46 starts through ``swingup_motor``'s drive (24:1, 48 V);
- ``torque noise``: the torque actuator (system ``ideal_actuator``, motor.actuator) adds a Gaussian torque noise
  of standard deviation σ drawn uniformly within ``TORQUE_NOISE_N_M``, a new draw every 1 ms (the controller's
  sample period) and a noise seed per run;
- ``torque response``: the torque follows τ_ref through a first-order lag of time constant T drawn uniformly
  within ``TORQUE_LAG_S``.

Each drawn category has ``DRAWS`` runs, each from one of the 46 starts drawn with it (seed ``SEED``): a
score's standard error is at most √(0.25/100) = 5 %. Built-in strategies run on the batch engine, a user's
controller (an FMU or a Python class, orchestrator.external) through ``sweeps.run_points`` on the Dask
cluster, one run per task, with the plant compiled (``COMPILED_PLANT``).
"""

from __future__ import annotations

import contextlib
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config.parameters import did_you_mean
from ..config.scenario import Scenario, load_scenario
from ..paths import PROJECT_ROOT
from .sweeps import run_points

#: The runs of each drawn category, and the seed of its draws.
DRAWS = 100
SEED = 2026
#: The run: up at its end [s].
STOP_TIME = 10.0
#: Up: the largest |θb| and |θp| over the last 0.5 s of the run [deg].
UP_THETA_B_DEG, UP_THETA_P_DEG = 1.0, 5.0
BASE = "swingup"
#: The pushes' range [N m], for 0.1 s: the LQR holds up to about 4 N m, the PFL-LQR 6 N m; beyond, a controller
#: must win the pendulum back from the stops.
PUSH_N_M = (2.0, 30.0)
#: The torque noise's standard deviation [N m], drawn every ``TORQUE_NOISE_PERIOD`` [s], and the torque
#: response's time constant [s] (the actuator's categories).
TORQUE_NOISE_N_M = (0.5, 5.0)
TORQUE_NOISE_PERIOD = 1e-3
TORQUE_LAG_S = (1e-3, 20e-3)
#: The plant parameters the model categories perturb.
MODEL_FIELDS = ("m_b", "m_p", "r_b", "r_p", "l")
#: The 46 rest starts (θb0, θp0) [deg].
STARTS = [(b, float(p)) for b in (-30.0, 30.0) for p in np.arange(-110.0, 110.01, 10.0)]
#: The built-in strategies of the leaderboard: name -> ``--set`` assignments on ``swingup``'s controller.
BUILT_IN = {
    "lqr": ("controller.strategy=1",),
    "pfl_lqr": ("controller.strategy=5",),
    "pfl_pd (u0 zero)": ("controller.strategy=4", "controller.u0_mode=0"),
    "pfl_pd (u0 sat)": ("controller.strategy=4", "controller.u0_mode=1"),
    "pfl_pd (u0 atan)": ("controller.strategy=4", "controller.u0_mode=2"),
    "pfl_pd (u0 tanh)": ("controller.strategy=4", "controller.u0_mode=3"),
    "lai": ("controller.strategy=2",),
    "kobayashi": ("controller.strategy=3",),
    "learned_throw": ("controller.strategy=6",),
    "optimal_tracking": ("controller.strategy=7",),
}
CATEGORIES = ("nominal", "model ±10 %", "model ±20 %", "sensors", "delay", "pushes", "bicycle drive",
              "swingup_motor drive", "torque noise", "torque response")
#: A user's controller meets a plant that steps with numba's build of its kernels (plant.compiler: the same
#: numbers to the bit, a run through the FMUs about twice as fast).
COMPILED_PLANT = ("plant.compiled=true",)
#: The torque actuator without lag or noise (motor.ActuatorParams' defaults); the cases set their own.
IDEAL_ACTUATOR = {"T_tau": 0.0, "sigma_tau": 0.0, "noise_period": TORQUE_NOISE_PERIOD, "seed": 0}


@dataclass
class Case:
    """One category's runs: the scenario they start from and each run's ``--set`` assignments."""

    category: str
    scenario: Scenario
    points: list[tuple[str, ...]]


def _start(b: float, p: float) -> tuple[str, ...]:
    return f"plant.theta_b0_deg={b!r}", f"plant.theta_p0_deg={p!r}"


def _drawn_starts(rng: np.random.Generator) -> list[tuple[str, ...]]:
    return [_start(*STARTS[i]) for i in rng.integers(0, len(STARTS), DRAWS)]


def _model_points(scenario: Scenario, spread: float, rng: np.random.Generator) -> list[tuple[str, ...]]:
    """Plants drawn within ±spread of the scenario's (whose controller's model is pinned)."""
    nominal = {name: float(scenario.params["plant"][name]) for name in MODEL_FIELDS}
    factors = rng.uniform(1.0 - spread, 1.0 + spread, (DRAWS, len(MODEL_FIELDS)))
    return [(*start, *(f"plant.{name}={float(nominal[name] * f)!r}" for name, f in zip(MODEL_FIELDS, row, strict=True)))
            for start, row in zip(_drawn_starts(rng), factors, strict=True)]


def _motor_changes(to: Scenario, base: Scenario) -> tuple[str, ...]:
    """``--set`` assignments that give ``base``'s drive the parameters of ``to``'s."""
    target, current = to.params["motor"], base.params["motor"]
    return tuple(f"motor.{name}={value!r}" for name, value in target.items() if current.get(name) != value)


def with_actuator(name: str, stop_time: float) -> Scenario:
    """Scenario ``name`` (an ideal-actuator one) with the torque actuator between controller and plant
    (system ``ideal_actuator``, ``IDEAL_ACTUATOR``: no lag, no noise) and the stop time ``stop_time`` [s]."""
    from ..config.scenario import from_dict, scenario_data

    data = scenario_data(name)
    if data.get("system", "ideal") != "ideal":
        raise ValueError(f"scenario {name}: the torque actuator takes the place of the ideal actuator; "
                         f"system {data['system']!r} has none")
    data["system"], data["actuator"], data["stop_time"] = "ideal_actuator", dict(IDEAL_ACTUATOR), stop_time
    return from_dict(name, data)


def cases(base: str = BASE) -> list[Case]:
    """The benchmark's cases, in ``CATEGORIES`` order: the same every time (seed ``SEED``)."""
    from .sensors_study import IDEAL, scenario_sensor_settings, with_sensors

    rng = np.random.default_rng(SEED)
    scenario = load_scenario(base)
    scenario.stop_time = STOP_TIME
    sensed = with_sensors(base, IDEAL, STOP_TIME)
    realistic = tuple(a for a in scenario_sensor_settings() if not a.startswith("sensors.seed="))
    pushes = []
    for start, size, sign in zip(rng.uniform(1.0, 4.0, DRAWS), rng.uniform(*PUSH_N_M, DRAWS),
                                 rng.choice((-1.0, 1.0), DRAWS), strict=True):
        pushes.append((*_start(0.0, 0.0), f"disturbance.magnitude={float(sign * size)!r}",
                       f"disturbance.start={round(float(start), 3)!r}", "disturbance.duration=0.1"))
    motor = load_scenario("swingup_motor")
    motor.stop_time = STOP_TIME
    every = [_start(*s) for s in STARTS]
    bicycle_drive = _motor_changes(load_scenario("default"), motor)   # Table 2.2's drive on swingup_motor
    fixed = scenario.with_controller_model("nominal")   # one controller, designed for Table 2.1's plant
    actuated = with_actuator(base, STOP_TIME)
    return [
        Case("nominal", scenario, every),
        Case("model ±10 %", fixed, _model_points(scenario, 0.10, rng)),
        Case("model ±20 %", fixed, _model_points(scenario, 0.20, rng)),
        Case("sensors", sensed, [(*start, *realistic, f"sensors.seed={i + 1}")
                                 for i, start in enumerate(_drawn_starts(rng))]),
        Case("delay", sensed, [(*start, f"sensors.delay={int(d)}")
                               for start, d in zip(_drawn_starts(rng), rng.integers(1, 21, DRAWS), strict=True)]),
        Case("pushes", scenario, pushes),
        Case("bicycle drive", motor, [(*start, *bicycle_drive) for start in every]),
        Case("swingup_motor drive", motor, every),
        # drawn after the other categories, so that theirs are as they were
        Case("torque noise", actuated, [(*start, f"actuator.sigma_tau={float(s)!r}", f"actuator.seed={i + 1}")
                                        for i, (start, s) in enumerate(zip(_drawn_starts(rng),
                                                                           rng.uniform(*TORQUE_NOISE_N_M, DRAWS),
                                                                           strict=True))]),
        Case("torque response", actuated, [(*start, f"actuator.T_tau={float(T)!r}")
                                           for start, T in zip(_drawn_starts(rng), rng.uniform(*TORQUE_LAG_S, DRAWS),
                                                               strict=True)]),
    ]


def score(controller, client=None, scheduler: str | None = None, workers: int | None = None,
          progress: bool | None = None, limit: int | None = None, categories=None) -> dict:
    """Run every case with ``controller`` and score each category.

    Parameters
    ----------
    controller : str or class
        A name of ``BUILT_IN``, a controller FMU's path, ``"FILE.py:Class"`` or a class with ``reset`` and
        ``step``.
    client : distributed.Client, optional
        A client to reuse; else the Dask scheduler at ``scheduler``, else a local cluster (``workers``
        processes, default one per core).
    scheduler : str, optional
    workers : int, optional
    progress : bool, optional
        A bar on stderr per category (default: on a terminal).
    limit : int, optional
        Only the first ``limit`` runs of each category: a quick look, not the benchmark's score.
    categories : sequence of str, optional
        Only these of ``CATEGORIES`` (ValueError for another name): a part, not the benchmark's score.

    Returns
    -------
    dict
        ``controller``, and per category its ``runs``, how many ended ``up`` and ``balanced``, ``errors``
        (runs the model or the controller stopped) and ``score`` (up / runs).
    """
    from ..external import is_fmu
    from .sweeps import Cluster

    built_in = BUILT_IN.get(controller) if isinstance(controller, str) else None
    if isinstance(controller, str) and built_in is None and not is_fmu(controller) and ":" not in controller:
        raise ValueError(f"unknown controller {controller!r}: a built-in strategy ({', '.join(BUILT_IN)}), "
                         "FILE.fmu or FILE.py:Class")
    for name in categories or ():
        if name not in CATEGORIES:
            raise ValueError(f"unknown category {name!r}{did_you_mean(name, CATEGORIES)}; "
                             f"known: {', '.join(CATEGORIES)}")
    result = {"controller": str(controller), "draws": DRAWS, "seed": SEED, "stop_time": STOP_TIME,
              "limit": limit, "categories": {}}
    with Cluster(scheduler, workers) if client is None else contextlib.nullcontext(client) as client:
        for case in cases():
            if categories and case.category not in categories:
                continue
            points = case.points[:limit] if limit else case.points
            if built_in is not None:
                points = [(*built_in, *p) for p in points]
                rows = run_points(case.scenario, points, client=client, progress=progress)
            else:
                points = [(*COMPILED_PLANT, *p) for p in points]
                rows = run_points(case.scenario, points, client=client, progress=progress, controller=controller)
            up = int(sum(is_up(r) for r in rows))
            result["categories"][case.category] = {"runs": len(rows), "up": up,
                                                   "balanced": int(sum(r["balanced"] for r in rows)),
                                                   "errors": int(sum(r["error"] for r in rows)),
                                                   "score": up / len(rows)}
    return result


def is_up(result: dict) -> bool:
    """A run ended up: no error, and both late angles within ``UP_THETA_B_DEG`` and ``UP_THETA_P_DEG``."""
    return (not result["error"] and result["late_theta_b_deg"] <= UP_THETA_B_DEG
            and result["late_theta_p_deg"] <= UP_THETA_P_DEG)


def table(result: dict) -> str:
    """The scores as a text table, a line per category."""
    lines = [f"{'category':22s} {'up':>4s} {'balanced':>9s} {'errors':>7s} {'runs':>5s} {'score':>6s}"]
    for category, c in result["categories"].items():
        lines.append(f"{category:22s} {c['up']:4d} {c['balanced']:9d} {c['errors']:7d} {c['runs']:5d} "
                     f"{c['score']:6.0%}")
    return "\n".join(lines)


def plot(result: dict, path: Path) -> Path:
    """A bar per category: its score."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(result["categories"])
    scores = [100.0 * result["categories"][n]["score"] for n in names]
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.barh(names[::-1], scores[::-1], color="C0")
    ax.set_xlim(0, 100)
    ax.set_xlabel(f"up at 10 s (|θb| ≤ {UP_THETA_B_DEG:g}°, |θp| ≤ {UP_THETA_P_DEG:g}° over the last 0.5 s) "
                  "[% of runs]")
    ax.set_title(f"benchmark: {result['controller']} ({result['draws']} draws per drawn category)", fontsize=10)
    ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def write(result: dict, out: Path) -> tuple[Path, Path]:
    """benchmark.json and benchmark.png in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / "benchmark.json"
    path.write_text(json.dumps(result, indent=1) + "\n")
    return path, plot(result, out / "benchmark.png")


def overall(result: dict) -> float:
    """The mean of the category scores."""
    values = [c["score"] for c in result["categories"].values()]
    return float(np.mean(values)) if values else math.nan


# ----- the leaderboard of the built-in strategies (make benchmark) -------------------------------------------------
TEMPLATE = PROJECT_ROOT / "docs" / "benchmark.in.md"
MARKER = "{{ leaderboard }}"


def leaderboard_table(results: list[dict]) -> str:
    """The results as a Markdown table, best mean score first: a column per category."""
    header = ["controller", *CATEGORIES, "mean"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in sorted(results, key=overall, reverse=True):
        cells = [f"`{r['controller']}`", *(f"{100 * r['categories'][c]['score']:.0f} %" for c in CATEGORIES),
                 f"**{100 * overall(r):.0f} %**"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """``python -m orchestrator.studies.benchmark``: score every built-in strategy on one cluster and write
    docs/benchmark.md from its template, with each strategy's benchmark.json under build/benchmark/."""
    import argparse
    import time

    from .sweeps import Cluster

    parser = argparse.ArgumentParser(prog="python -m orchestrator.studies.benchmark", description=main.__doc__)
    parser.add_argument("--workers", type=int)
    parser.add_argument("--out", default=str(PROJECT_ROOT / "docs" / "benchmark.md"))
    args = parser.parse_args(argv)
    template = TEMPLATE.read_text(encoding="utf-8")
    if MARKER not in template:
        raise SystemExit(f"{TEMPLATE} has no {MARKER}")
    results, timings = [], []
    with Cluster(None, args.workers) as client:
        for name in BUILT_IN:
            start = time.perf_counter()
            results.append(score(name, client=client, progress=False))
            timings.append(time.perf_counter() - start)
            folder = name.replace(" ", "_").replace("(", "").replace(")", "")
            write(results[-1], PROJECT_ROOT / "build" / "benchmark" / folder)
            print(f"{name}: mean {overall(results[-1]):.0%} in {timings[-1]:.0f} s", flush=True)
    runs = sum(c["runs"] for c in results[0]["categories"].values())
    text = template.replace(MARKER, leaderboard_table(results)).replace(
        "{{ runs }}", str(runs)).replace("{{ seconds }}", f"{np.median(timings):.0f}")
    Path(args.out).write_text(text, encoding="utf-8")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
