"""acrobike: run the thesis's experiments on the bicycle Acrobot, directly or as FMU co-simulation."""

from __future__ import annotations

import argparse
import math
import re
import sys
import tempfile
from pathlib import Path

from .paths import SCENARIO_DIR


class UsageError(Exception):
    """A user's mistake: reported in one line with exit code 2."""


def _fmu_dir(args) -> Path:
    from .run import DEFAULT_FMU_DIR

    return Path(args.fmu_dir) if getattr(args, "fmu_dir", None) else DEFAULT_FMU_DIR


def _require_fmus(fmu_dir: Path) -> None:
    """Current FMUs in fmu_dir: an installed package builds its default folder when needed (a checkout
    leaves that to `make` or `acrobike build-fmus`); otherwise stale FMUs are a UsageError."""
    import fmus
    from fmus.build import CHECKOUT

    if not fmus.is_stale(fmu_dir):
        return
    if not CHECKOUT and fmu_dir == fmus.DEFAULT_OUT:
        print(f"acrobike: building the FMUs into {fmu_dir}", file=sys.stderr)
        fmus.build_all(fmu_dir)
        return
    raise UsageError(f"the FMUs in {fmu_dir} are missing or older than the sources; run `acrobike build-fmus`")


#: a run shows its progress bar once it has taken this long [s]
PROGRESS_DELAY = 1.0


def _progress_bar(show: bool):
    """A tqdm bar on stderr (percent done, elapsed, ETA) shown once a run has taken PROGRESS_DELAY, when ``show``."""
    from tqdm import tqdm

    bar = tqdm(total=100.0, unit="%", delay=PROGRESS_DELAY, disable=not show, file=sys.stderr,
               bar_format="{l_bar}{bar}| {n:.0f}/100 % [{elapsed}<{remaining}]")

    def update(fraction: float) -> None:
        bar.update(100.0 * fraction - bar.n)

    return update, bar.close


#: the scenario families in the order `acrobike list` shows them: (heading, does a name belong to it)
FAMILIES = (
    ("thesis figures, the thesis's timing (fig4_*: the controller at 1.25-100 µs, as continuous)",
     lambda n: n.startswith("fig") and not n.endswith(("_1khz", "_1ms", "_tuned"))),
    ("the same figures with a 1 kHz controller (*_1khz)", lambda n: n.endswith("_1khz")),
    ("a 1 ms push, as the thesis's text says (*_1ms)", lambda n: n.endswith("_1ms")),
    ("alpha retuned where the thesis's misses the region of attraction (*_tuned)", lambda n: n.endswith("_tuned")),
    ("swing-up from the stops, beyond the thesis (swingup*)", lambda n: n.startswith("swingup")),
    ("the bicycle with its DC motor drive (default, default_sensors)", lambda n: n in ("default", "default_sensors")),
)


def _stem(name: str, tag: str | None) -> str:
    """The stem of a command's files: ``name``, or ``name-TAG`` with ``--tag TAG`` (letters, digits, '.', '_', '-')."""
    if tag is not None and not re.fullmatch(r"[A-Za-z0-9._-]+", tag):
        raise UsageError(f"--tag takes letters, digits, '.', '_' and '-', got {tag!r}")
    return f"{name}-{tag}" if tag else name


def scenario_family(name: str) -> str:
    """The heading of the family a scenario name belongs to (FAMILIES), or ``other``."""
    return next((heading for heading, member in FAMILIES if member(name)), "other")


def scenario_header(path: Path, depth: int = 0) -> dict[str, str]:
    """A scenario file's top-level ``title``, ``source`` and ``system``, those it lacks from its ``base``.

    Reads the TOML only (tomllib): no parameters resolved, no gains designed.

    Parameters
    ----------
    path : Path
        The scenario's TOML file.
    depth : int
        How many ``base`` links led here (a cycle stops after 10).

    Returns
    -------
    dict
        ``title``, ``source`` and ``system``, each where the file or a base has it.
    """
    import tomllib

    data = tomllib.loads(path.read_text(encoding="utf-8"))
    header = {key: str(data[key]) for key in ("title", "source", "system") if key in data}
    if "base" in data and depth < 10:
        base = Path(str(data["base"]))
        base = path.parent / (base if base.suffix else base.with_suffix(".toml"))
        if base.is_file():
            header = {**scenario_header(base, depth + 1), **header}
    return header


def list_lines(folder: Path = SCENARIO_DIR) -> list[str]:
    """The lines `acrobike list` prints: each family's heading, then its scenarios, columns aligned.

    Parameters
    ----------
    folder : Path
        The scenarios' folder.

    Returns
    -------
    list of str
        A heading per family present, then a line per scenario: two spaces, name, system, title (source);
        an empty line between families.
    """
    headers = {p.stem: scenario_header(p) for p in sorted(folder.glob("*.toml"))}
    name_width = max(map(len, headers), default=0)
    system_width = max((len(h.get("system", "ideal")) for h in headers.values()), default=0)
    lines: list[str] = []
    for heading in [h for h, _ in FAMILIES] + ["other"]:
        names = [n for n in headers if scenario_family(n) == heading]
        if not names:
            continue
        lines.extend(([""] if lines else []) + [heading])
        for name in names:
            h = headers[name]
            source = f" ({h['source']})" if h.get("source") else ""
            lines.append(f"  {name:{name_width}s}  {h.get('system', 'ideal'):{system_width}s}  "
                         f"{h.get('title', name)}{source}")
    return lines


def _cmd_list(args) -> int:
    for line in list_lines():
        print(line)
    return 0


def _cmd_run(args) -> int:
    from .config.scenario import load_scenario
    from .output.summary import summarize
    from .run import simulate

    scenario = load_scenario(args.scenario).with_controller_model(args.controller_model or "exact")
    if args.set:
        scenario = scenario.with_set(args.set)
    if args.stop_time is not None:
        scenario.stop_time = args.stop_time
        scenario.check()
    stem = _stem(scenario.name, args.tag)
    from .interrupt import StopOnSigint
    from .output.provenance import describe

    direct = _direct(args)
    if not direct:
        _require_fmus(_fmu_dir(args))
    update, close = _progress_bar((sys.stderr.isatty() or args.progress) and not args.quiet)
    with tempfile.TemporaryDirectory(prefix="acrobike-") as private:
        with StopOnSigint() as stop:
            try:
                ssp = None if direct else Path(private) / f"{stem}.ssp"
                rows = simulate(scenario, direct=direct, fmu_dir=_fmu_dir(args), progress=update, stop=stop,
                                ssp=ssp, controller=args.controller)
            finally:
                close()
        with_motor = "motor" in scenario.instances
        print(summarize(rows, with_motor))
        expected = expected_line(scenario, rows)
        if expected:
            print(expected)
        info = describe(scenario, args.set or [], direct, None if direct else _fmu_dir(args))
        if args.controller is not None:
            from .external import describe_controller

            info["controller"] = describe_controller(args.controller)
        lines = _write_run(Path(args.out), stem, scenario, rows, info, ssp, args)
    print("\n".join(lines))
    return 0


def _write_run(out: Path, stem: str, scenario, rows, info: dict, ssp: Path | None, args) -> list[str]:
    """Write a run's files (trace, sidecar, .ssp and its OMSimulator script, plot, animation) and publish
    them together (recording.Outputs); returns the lines that name them.

    Parameters
    ----------
    out : Path
        The output folder.
    stem : str
        NAME or NAME-TAG.
    scenario : Scenario
        As run.
    rows : ndarray
        The trace.
    info : dict
        The sidecar's content (provenance.describe).
    ssp : Path or None
        The run's system, in a private folder under its final name; None for a direct run.
    args : argparse.Namespace
        ``run``'s options (plot, animate).

    Returns
    -------
    list of str
    """
    from .output.provenance import write_sidecar
    from .output.recording import Outputs, write_csv

    with Outputs(out) as outputs:
        csv = outputs.add(f"{stem}.csv", lambda tmp: write_csv(tmp, rows, with_motor="motor" in scenario.instances,
                                                               with_sensors="sensors" in scenario.instances))
        sidecar = outputs.add(f"{stem}.json", lambda tmp: write_sidecar(tmp, info))
        system = ""
        if ssp is not None:
            import shutil

            from .config.ssp import omsimulator_script, omsimulator_script_path

            outputs.add(ssp.name, lambda tmp: shutil.copyfile(ssp, tmp))
            script = outputs.add(omsimulator_script_path(ssp).name,
                                 lambda tmp: tmp.write_text(omsimulator_script(ssp), encoding="utf-8"))
            system = f", system: {ssp.name} (OMSimulator: {script.name})"
        lines = [f"trace: {csv}, {sidecar.name}{system}"]
        if args.plot:
            from .output.plotting import plot_trace, run_title

            title = run_title(scenario.name, scenario.title, args.set or [], args.tag)
            png = outputs.add(f"{stem}.png", lambda tmp: plot_trace(rows, tmp, title, scenario.to_setup().plant))
            lines.append(f"plot: {png}")
        if args.animate:
            from .output.animation import animate, default_suffix

            movie = outputs.add(f"{stem}{default_suffix()}",
                                lambda tmp: animate(rows, tmp, scenario.to_setup().plant, scenario.name))
            lines.append(f"animation: {movie}")
    return lines


def _direct(args) -> bool:
    """Whether a run goes in-process: ``--direct``, or a Python controller (which runs only there); a controller
    FMU runs through the master (UsageError with ``--direct``)."""
    controller = getattr(args, "controller", None)
    if controller is None:
        return args.direct
    from .external import is_fmu

    if is_fmu(controller):
        if args.direct:
            raise UsageError("a controller FMU runs through the master, with the other FMUs: leave out --direct")
        return False
    return True


def expected_line(scenario, rows) -> str | None:
    """Whether a run ends as its scenario's ``[regression]`` says (orchestrator.evaluation.compare.outcome_problems).

    Parameters
    ----------
    scenario : Scenario
        The scenario as run (its ``--set`` and stop time applied).
    rows : ndarray
        The run's RECORD_DTYPE rows.

    Returns
    -------
    str or None
        ``expected (thesis Fig. 4.24): at −30° — matches``, or ``— differs (…)`` with each failed check;
        the thesis's own outcome added where it is another; None without a ``regression.outcome``.
    """
    from .evaluation.compare import outcome_problems

    regression = scenario.regression
    if "outcome" not in regression:
        return None
    figure = re.search(r"Fig\. [0-9.]+[0-9](\([a-z]\))?", scenario.source)
    thesis = regression.get("thesis_outcome")
    where = f"thesis {figure.group(0)}" if figure and thesis is None else f"the reference run of {scenario.name}"
    end = float(rows["time"][-1])
    numbers = regression.get("numbers", {})
    late = [name for name, spec in numbers.items() if spec.get("after", 0.0) > end]
    problems = outcome_problems(rows, {**regression, "numbers": {n: v for n, v in numbers.items() if n not in late}})
    verdict = "matches" if not problems else f"differs ({'; '.join(problems)})"
    line = f"expected ({where}): {regression['outcome']} — {verdict}"
    if late:
        line += f"; not measured, their window starts after the run's end: {', '.join(late)}"
    if thesis is not None:
        line += f"; the thesis{' (' + figure.group(0) + ')' if figure else ''} says {thesis}"
    return line


def _cmd_animate(args) -> int:
    from .output.animation import animate, default_suffix
    from .output.provenance import sidecar_scenario
    from .output.recording import read_result

    csv = Path(args.csv)
    rows = read_result(csv)
    scenario = sidecar_scenario(csv)
    plant = scenario.to_setup().plant if scenario is not None else None
    if plant is None:
        print(f"acrobike: no usable {csv.with_suffix('.json').name} beside the trace: drawn with Table 2.1's "
              "geometry and stops", file=sys.stderr)
    movie = animate(rows, Path(args.out) if args.out else csv.with_suffix(default_suffix()), plant, csv.stem)
    print(f"animation: {movie}")
    return 0


def _cmd_plot(args) -> int:
    from .output.plotting import plot_csvs

    png = plot_csvs([Path(c) for c in args.csv], Path(args.out) if args.out else None)
    print(f"plot: {png}")
    return 0


def _cmd_build_fmus(args) -> int:
    import fmus

    out = Path(args.out) if args.out else _fmu_dir(args)
    for name, path in fmus.build_all(out).items():
        print(f"{name}: {path}")
    return 0


def _cmd_validate(args) -> int:
    from fmpy.validation import validate_fmu

    fmu_dir = _fmu_dir(args)
    _require_fmus(fmu_dir)
    failures = 0
    for fmu in sorted(fmu_dir.glob("*.fmu")):
        problems = validate_fmu(str(fmu))
        print(f"{fmu.name}: {'valid' if not problems else '; '.join(problems)}")
        failures += bool(problems)
    return 1 if failures else 0


def _cmd_host_env(args) -> int:
    import fmus

    for line in fmus.host_env_lines():
        print(line)
    return 0


def _sweep_scenario(args):
    from .config.scenario import load_scenario

    model = args.controller_model or ("nominal" if getattr(args, "spread", None) else "exact")
    scenario = load_scenario(args.scenario).with_controller_model(model).with_set(args.set or [])
    if args.stop_time is not None:
        scenario.stop_time = args.stop_time
        scenario.check()
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be at least 1, got {args.workers}")
    return scenario


def _sweep_interrupted(exc, out: Path, stem: str, drop) -> int:
    """After Ctrl-C in ``roa`` or ``sweep``: write STEM.csv with every point (the runs not done: error 2),
    no plot, say so in one line; exit code 130.

    Parameters
    ----------
    exc : sweeps.Interrupted
        Holds the table.
    out : Path
        The output folder.
    stem : str
        ``roa``, ``sweep`` or with ``-TAG``.
    drop : callable
        The columns the command leaves out.

    Returns
    -------
    int
        130.
    """
    from .output.recording import write_atomically
    from .studies.sweeps import write_table

    csv = write_atomically(out / f"{stem}.csv", lambda tmp: write_table(tmp, exc.table, drop=drop))
    rest = ", the rest with error 2 (not run)" if exc.done < len(exc.table) else ""
    print(f"acrobike: interrupted (Ctrl-C) after {exc.done} of {len(exc.table)} runs; {csv} has them{rest}; no plot",
          file=sys.stderr)
    return 130


def _cmd_roa(args) -> int:
    from .output.recording import Outputs
    from .studies import sweeps

    scenario = _sweep_scenario(args)
    axes = [sweeps.parse_range(text, option) for text, option in (
        (args.theta_b_deg, "--theta-b-deg"), (args.theta_p_deg, "--theta-p-deg"), (args.omega_b, "--omega-b"),
        (args.omega_p, "--omega-p"))]
    stem = _stem("roa", args.tag)
    motor = "motor" in scenario.instances

    def drop(name: str) -> bool:
        return name.startswith(("final_", "late_")) or (name == "peak_i_a" and not motor)

    try:
        table = sweeps.roa_map(scenario, *axes, scheduler=args.scheduler, workers=args.workers, engine=args.engine,
                               progress=args.progress or None, controller=args.controller)
    except sweeps.Interrupted as exc:
        return _sweep_interrupted(exc, Path(args.out), stem, drop)
    with Outputs(Path(args.out)) as outputs:
        csv = outputs.add(f"{stem}.csv", lambda tmp: sweeps.write_table(tmp, table, drop=drop))
        png = outputs.add(f"{stem}.png", lambda tmp: sweeps.plot_roa(table, tmp, scenario.name))
        outputs.add(f"{stem}.json", lambda tmp: _write_sweep_json(tmp, scenario, args))
    print(sweeps.summary_line(table))
    print(f"map: {csv}, {png}")
    return 0


def _cmd_sweep(args) -> int:
    from .output.recording import Outputs
    from .studies import sweeps

    scenario = _sweep_scenario(args)
    vary = dict(sweeps.parse_assignment_range(text) for text in args.vary or [])
    spread = dict(sweeps.parse_spread(text) for text in args.spread or [])
    if args.monte_carlo is not None and args.monte_carlo < 1:
        raise UsageError(f"--monte-carlo must be at least 1, got {args.monte_carlo}")
    stem = _stem("sweep", args.tag)
    motor = "motor" in scenario.instances

    def drop(name: str) -> bool:
        return name == "peak_i_a" and not motor

    try:
        table = sweeps.sweep(scenario, vary, args.monte_carlo or 0, spread, args.seed, scheduler=args.scheduler,
                             workers=args.workers, engine=args.engine, progress=args.progress or None,
                             controller=args.controller)
    except sweeps.Interrupted as exc:
        return _sweep_interrupted(exc, Path(args.out), stem, drop)
    with Outputs(Path(args.out)) as outputs:
        csv = outputs.add(f"{stem}.csv", lambda tmp: sweeps.write_table(tmp, table, drop=drop))
        png = outputs.add(f"{stem}.png", lambda tmp: sweeps.plot_sweep(table, list(vary), tmp, scenario.name,
                                                                        spread=spread))
        outputs.add(f"{stem}.json", lambda tmp: _write_sweep_json(tmp, scenario, args))
    print(sweeps.summary_line(table))
    print(f"table: {csv}" + (f", plot: {png}" if png else ""))
    return 0


def _cmd_benchmark(args) -> int:
    from .studies import benchmark

    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be at least 1, got {args.workers}")
    if args.limit is not None and args.limit < 1:
        raise UsageError(f"--limit must be at least 1, got {args.limit}")
    result = benchmark.score(args.controller, scheduler=args.scheduler, workers=args.workers, limit=args.limit,
                             categories=args.category)
    print(benchmark.table(result))
    json_path, png = benchmark.write(result, Path(args.out))
    print(f"mean score {benchmark.overall(result):.0%}; results: {json_path}, {png}")
    return 0


def _cmd_export_controller(args) -> int:
    from .config.scenario import load_scenario
    from .external import controller_parameters, export_controller
    from .runtypes import Setup

    setup = load_scenario(args.scenario).to_setup() if args.scenario else Setup()
    fmu = export_controller(args.controller, Path(args.out), args.step, controller_parameters(setup))
    print(f"FMU: {fmu}")
    return 0
CONTROLLER_MODEL_TEXT = {"nominal": "nominal: one controller, designed for the scenario's plant, on every plant",
                         "exact": "exact: the controller redesigned for each run's plant"}


def _write_sweep_json(path: Path, scenario, args) -> Path:
    """``sweep.json`` / ``roa.json`` beside the table: the scenario and its files, the options and the
    controller's model; the latter also printed."""
    from .config.scenario import file_hashes
    from .output.provenance import write_sidecar

    print(f"controller's model: {CONTROLLER_MODEL_TEXT[scenario.controller_model]}")
    options = {k: v for k, v in vars(args).items() if k not in ("func", "command") and not k.startswith("_")}
    return write_sidecar(path, {"scenario": scenario.name, "scenario_files": file_hashes(scenario),
                                "controller_model": scenario.controller_model, "options": options})


def _cmd_show(args) -> int:
    from .config.show import show_lines

    scenario = load_scenario_with(args)
    print("\n".join(show_lines(scenario)))
    return 0


def load_scenario_with(args):
    """The scenario of ``args`` with its controller's model and ``--set`` applied."""
    from .config.scenario import load_scenario

    scenario = load_scenario(args.scenario).with_controller_model(args.controller_model or "exact")
    return scenario.with_set(args.set or [])


def _cmd_optimize(args) -> int:
    from controller.optimal import rocking_phases

    from .config.scenario import load_scenario
    from .studies.optimize import optimize, write

    scenario = load_scenario(args.scenario)
    if args.set:
        scenario = scenario.with_set(args.set)
    if args.phases and args.cycles:
        raise UsageError("give --phases or --cycles, not both")
    if args.cycles is not None and args.cycles < 1:
        raise UsageError(f"--cycles must be at least 1, got {args.cycles}")
    if args.guesses < 1:
        raise UsageError(f"--guesses must be at least 1, got {args.guesses}")
    phases = (tuple(p.strip() for p in args.phases.split(",")) if args.phases
              else rocking_phases(args.cycles or 1))
    summary, solution, runs = optimize(
        scenario, guesses=args.guesses, check=not args.no_check, phases=phases, goal=args.goal,
        objective=args.objective, limit_model=args.limit_model, current_limit=not args.no_current_limit,
        nodes=args.nodes, max_duration=args.max_duration, theta_p_margin=math.radians(args.theta_p_margin_deg),
        drive_margin=args.drive_margin)
    paths = write(Path(args.out), summary, solution, runs)
    what = ("swings up" if summary["goal"] == "upright" else "reaches") if summary["feasible"] else "no solution"
    line = (f"{what}: {summary['solver_status']}, {summary['duration']:.3f} s, closest |θb| "
            f"{summary['closest_theta_b_deg']:.2f}°, peak {summary['peak_i_a']:.1f} A, {summary['peak_v_a']:.1f} V, "
            f"{summary['peak_tau']:.1f} N m")
    if "bound" in summary:
        b = summary["bound"]
        line += (f"; momentum bound: {b['L_available']:.2f} of {b['L_needed']:.2f} N m s needed"
                 f" ({'not excluded' if b['possible'] else 'impossible'})")
    print(line)
    for name, c in summary.get("checks", {}).items():
        extra = f", balanced {c['balanced']}" if "balanced" in c else ""
        print(f"  {name}: max |Δθb| {c['max_dtheta_b_deg']:.3f}°, |Δθp| {c['max_dtheta_p_deg']:.3f}°{extra}")
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0


def _cmd_report(args) -> int:
    from .studies.report import REPORT, write

    workers = args.workers
    if workers is not None and workers < 1:
        raise UsageError(f"--workers must be at least 1, got {workers}")
    path = write(Path(args.out) if args.out else REPORT, halving=not args.no_halving, workers=workers)
    print(f"report: {path}")
    return 0


#: The balance criterion (orchestrator.evaluation.criterion's numbers, which a test holds it to: the parser imports
#: no numpy).
BALANCE_HELP = ("balanced: both angles within 0.05 deg of upright and both rates within 0.01 rad/s over the last 0.5 s "
                "of the run")
CONTROLLER_HELP = ("a controller of your own in place of the Supervisor: FILE.fmu (FMI 2.0 co-simulation; inputs "
                   "theta_b, theta_p, omega_b, omega_p, output tau_ref), or FILE.py:Class / module:Class (a Python "
                   "controller, run in-process); docs/controllers.md")


def build_parser() -> argparse.ArgumentParser:
    """The ``acrobike`` argument parser with its sub-commands."""
    parser = argparse.ArgumentParser(prog="acrobike", description=__doc__)
    parser.add_argument("--fmu-dir", help="where the FMUs are (default: build/fmus of a checkout; installed, "
                                          "~/.cache/acrobike/fmus, built on first use)")
    sub = parser.add_subparsers(dest="command", required=True)
    _add_trace_commands(sub)
    _add_sweep_commands(sub)
    _add_controller_commands(sub)
    _add_optimize_command(sub)
    _add_report_commands(sub)
    return parser


def _add_trace_commands(sub) -> None:
    """list, run, show, plot, animate, build-fmus and validate."""
    p = sub.add_parser("list", help="list the scenarios by family")
    p.set_defaults(func=_cmd_list)
    p = sub.add_parser("run", help="run a scenario and write its CSV trace")
    p.add_argument("scenario", help="a name from `acrobike list`, or a path to a .toml file")
    p.add_argument("--out", default="results", help="output folder (default: results)")
    p.add_argument("--plot", action="store_true", help="also write a PNG plot")
    p.add_argument("--animate", action="store_true", help="also write an animation: NAME.gif, or NAME.mp4 when "
                                                          "ffmpeg is present")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="instance.name=value: SI, or name_deg for an angle; true/false for a Boolean; "
                        "disturbance.magnitude, .start, .duration set the push")
    p.add_argument("--stop-time", type=float, help="override the stop time, s")
    p.add_argument("--direct", action="store_true", help="run the Python models in-process instead of the FMUs")
    p.add_argument("--tag", help="write NAME-TAG.csv/.json/.png, so that runs with other settings do not overwrite "
                                 "each other")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--progress", action="store_true", help="a progress bar also when stderr is not a terminal")
    p.add_argument("--controller", metavar="FILE.fmu|FILE.py:CLASS", help=CONTROLLER_HELP)
    _controller_model_option(p, "exact")
    p.set_defaults(func=_cmd_run)
    p = sub.add_parser("show", help="every resolved parameter of a scenario (unit, bounds, description), what "
                                    "differs from default, the LQR gains and closed-loop poles")
    p.add_argument("scenario", help="a name from `acrobike list`, or a path to a .toml file")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="instance.name=value, as for run")
    _controller_model_option(p, "exact")
    p.set_defaults(func=_cmd_show)
    p = sub.add_parser("plot", help="plot a CSV trace written by `run`, or another FMI tool's result CSV with the "
                                    "FMUs' variable names (angles in rad); several are overlaid")
    p.add_argument("csv", nargs="+", help="one trace, or several to compare: each named by its NAME.json "
                                          "(scenario, --tag, --set) or its file name")
    p.add_argument("--out", help="the image (default: A.png beside the first trace, A_vs_B.png for several)")
    p.set_defaults(func=_cmd_plot)
    p = sub.add_parser("animate", help="animate a CSV trace (bicycle, pendulum, stops, torque, mode) as a GIF, "
                                       "or an MP4 when ffmpeg is present")
    p.add_argument("csv")
    p.add_argument("--out", help="the file, .gif or .mp4 (default: beside the CSV)")
    p.set_defaults(func=_cmd_animate)
    p = sub.add_parser("build-fmus", help="build the four FMUs")
    p.add_argument("--out", help="output folder (default: the --fmu-dir default)")
    p.set_defaults(func=_cmd_build_fmus)
    p = sub.add_parser("validate", help="validate the built FMUs with fmpy")
    p.set_defaults(func=_cmd_validate)


def _add_sweep_commands(sub) -> None:
    """roa and sweep, and the options they share."""
    balanced = BALANCE_HELP
    p = sub.add_parser("roa", help="region of attraction: run the scenario from every start of a grid",
                       description=f"Runs on Dask (a local cluster, a process per core, or --scheduler). {balanced}.")
    p.add_argument("scenario")
    p.add_argument("--theta-b-deg", required=True, metavar="A:B:N",
                   help="initial bicycle tilts [deg]; write --theta-b-deg=-1:1:5 when A is negative")
    p.add_argument("--theta-p-deg", required=True, metavar="A:B:N", help="initial pendulum angles [deg]")
    p.add_argument("--omega-b", default="0", metavar="A:B:N", help="initial bicycle rates [rad/s] (default 0)")
    p.add_argument("--omega-p", default="0", metavar="A:B:N", help="initial pendulum rates [rad/s] (default 0)")
    p.set_defaults(func=_cmd_roa)
    sweep_parsers = [p]
    p = sub.add_parser("sweep", help="parameter grid and seeded Monte Carlo over --set names",
                       description=f"Runs on Dask (a local cluster, a process per core, or --scheduler). {balanced}.")
    p.add_argument("scenario")
    p.add_argument("--vary", action="append", metavar="NAME=A:B:N", help="a --set name and its grid; repeatable")
    p.add_argument("--monte-carlo", type=int, metavar="N", help="draws per grid point")
    p.add_argument("--spread", action="append", metavar="NAME=P%",
                   help="draw NAME uniformly within ±P %% of the scenario's value; repeatable, needs --monte-carlo")
    p.add_argument("--seed", type=int, default=0, help="random seed of the draws (default 0)")
    p.set_defaults(func=_cmd_sweep)
    sweep_parsers.append(p)
    for p in sweep_parsers:
        p.add_argument("--stop-time", type=float, help="override the stop time, s")
        p.add_argument("--out", default="results", help="output folder (default: results)")
        p.add_argument("--tag", help=f"write {p.prog.split()[-1]}-TAG.csv/.png, so that sweeps with other settings "
                                     "do not overwrite each other")
        p.add_argument("--progress", action="store_true", help="the progress bar also when stderr is not a terminal")
        p.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler, e.g. tcp://host:8786")
        p.add_argument("--workers", type=int, help="processes of the local cluster (default: one per core)")
        p.add_argument("--set", action="append", metavar="NAME=VALUE",
                       help="instance.name=value applied to the scenario first, as for run (also "
                            "disturbance.magnitude, .start, .duration)")
        p.add_argument("--controller", metavar="FILE.fmu|FILE.py:CLASS", help=CONTROLLER_HELP + "; a run per task")
        _controller_model_option(p, "nominal with --spread, exact otherwise" if p.prog.endswith("sweep") else "exact")
        p.add_argument("--engine", choices=("batch", "scalar"), default="batch",
                       help="batch: the models' kernels compiled, many runs per task (default); scalar: the "
                            "blocks as objects (the classes the FMUs run), one at a time; the same numbers")


def _add_controller_commands(sub) -> None:
    """benchmark and export-controller."""
    p = sub.add_parser("benchmark", help="score a controller on the robustness benchmark's fixed, seeded cases "
                                         "(docs/benchmark.md)")
    p.add_argument("controller", help="a built-in strategy (lqr, pfl_lqr, 'pfl_pd (u0 atan)', learned_throw, …), "
                                      "FILE.fmu or FILE.py:Class")
    p.add_argument("--out", default="results/benchmark", help="output folder (default: results/benchmark)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler, e.g. tcp://host:8786")
    p.add_argument("--workers", type=int, help="processes of the local cluster (default: one per core)")
    p.add_argument("--limit", type=int, metavar="N", help="only the first N runs of each category: a quick look, "
                                                          "not the benchmark's score")
    p.add_argument("--category", action="append", metavar="NAME",
                   help="only this category (repeatable; 'torque noise', …): a part, not the benchmark's score")
    p.set_defaults(func=_cmd_benchmark)
    p = sub.add_parser("export-controller", help="wrap a Python controller (FILE.py:Class) into an FMI 2.0 "
                                                 "co-simulation FMU (pythonfmu)",
                       description="The FMU has the loop's inputs and outputs; its parameters are what reset(params) "
                                   "is given, their start values from --scenario; docs/controllers.md.")
    p.add_argument("controller", metavar="FILE.py:CLASS")
    p.add_argument("--out", default="results", help="output folder (default: results)")
    p.add_argument("--step", type=float, default=1e-3, help="its communication step, s (default 0.001)")
    p.add_argument("--scenario", help="the scenario whose plant model gives the parameters' start values "
                                      "(default: Table 2.1's plant)")
    p.set_defaults(func=_cmd_export_controller)


def _add_optimize_command(sub) -> None:
    """optimize."""
    p = sub.add_parser("optimize", help="solve the swing-up from the scenario's start as an optimal-control "
                                        "problem on its drive (CasADi, IPOPT) and re-simulate the plan",
                       description="Writes DIR/optimize.json, DIR/trajectory.csv and DIR/trajectory.png; "
                                   "docs/optimal_swingup.md.")
    p.add_argument("scenario")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="as for run")
    p.add_argument("--phases", metavar="P,P,...", help="the phase sequence: rest, flight, rest+ or rest- (a rest on "
                                                       "the +30° or −30° stop), e.g. rest,flight,rest,flight")
    p.add_argument("--cycles", type=int, metavar="N", help="N rest-flight pairs on the start's stop (default 1)")
    p.add_argument("--goal", choices=("upright", "reach"), default="upright",
                   help="upright: end at rest upright; reach: end the last flight as close to upright as possible")
    p.add_argument("--objective", choices=("time", "energy"), default="time",
                   help="with --goal upright: minimum time, or minimum electrical energy ∫ v_a·i_a dt")
    p.add_argument("--limit-model", choices=("contact", "thesis"), default="contact",
                   help="the stops' law in the problem (default contact); the plan is re-simulated on both")
    p.add_argument("--no-current-limit", action="store_true",
                   help="drop |i_a| <= I_max: only the voltage bounds the current (any converter, diodes included)")
    p.add_argument("--guesses", type=int, default=3, help="initial guesses (default 3)")
    p.add_argument("--nodes", type=int, default=40, help="intervals per phase (default 40)")
    p.add_argument("--max-duration", type=float, default=10.0, help="the longest swing-up, s (default 10)")
    p.add_argument("--theta-p-margin-deg", type=float, default=0.0,
                   help="in flight, keep the pendulum this far from its stop [deg] (default 0)")
    p.add_argument("--drive-margin", type=float, default=1.0, metavar="SHARE",
                   help="plan on this share of V_batt and I_max, leaving the rest to the tracking (default 1)")
    p.add_argument("--no-check", action="store_true", help="skip the re-simulations")
    p.add_argument("--out", default="results/optimize", help="output folder (default: results/optimize)")
    p.set_defaults(func=_cmd_optimize)


def _add_report_commands(sub) -> None:
    """report and host-env."""
    p = sub.add_parser("report", help="run every claim and scenario and write docs/reproduction.md")
    p.add_argument("--out", help="the report's path (default: docs/reproduction.md of the source checkout; plots "
                                 "beside it in figures/); an installed package has no template and refuses")
    p.add_argument("--workers", type=int, help="worker processes (default: one per core)")
    p.add_argument("--no-halving", action="store_true", help="skip the runs at half the thesis-timing period")
    p.set_defaults(func=_cmd_report)
    p = sub.add_parser("host-env", help="print LD_PRELOAD and PYTHONPATH for non-Python FMI hosts")
    p.set_defaults(func=_cmd_host_env)


#: the options that take a number or an A:B:N range, which may start with a minus sign
RANGE_OPTIONS = ("--theta-b-deg", "--theta-p-deg", "--omega-b", "--omega-p")
_NEGATIVE = re.compile(r"-(\d|\.\d|inf|nan)", re.IGNORECASE)


def _controller_model_option(p: argparse.ArgumentParser, default: str) -> None:
    p.add_argument("--controller-model", choices=("nominal", "exact"),
                   help="nominal: the controller's model of the plant stays the scenario's, so --set/--vary/"
                        "--spread of plant parameters change the plant only; exact: it follows the plant, the "
                        f"controller redesigned for it (default: {default})")


def joined_ranges(argv: list[str]) -> list[str]:
    """``argv`` with a negative value after a range option joined to it (``--theta-b-deg -1:1:21`` →
    ``--theta-b-deg=-1:1:21``), which argparse would otherwise take for an option."""
    out: list[str] = []
    for token in argv:
        if out and out[-1] in RANGE_OPTIONS and _NEGATIVE.match(token):
            out[-1] = f"{out[-1]}={token}"
        else:
            out.append(token)
    return out


def _stopped_errors() -> tuple[type[Exception], ...]:
    """The exceptions of an FMU that stops a run; imported only when an exception reaches ``main``
    (an ``except`` clause is evaluated then), so that `acrobike list` loads neither fmpy nor the master."""
    from fmpy.fmi1 import FMICallException

    from .engines.master import CoSimulationError

    return CoSimulationError, FMICallException


def _interrupted() -> type[Exception]:
    """orchestrator.interrupt.Interrupted, imported when an exception reaches ``main``."""
    from .interrupt import Interrupted

    return Interrupted


def main(argv: list[str] | None = None) -> int:
    """Run ``acrobike ARGV``.

    Returns
    -------
    int
        The exit code: 0, 2 for a user's mistake, 1 when an FMU stops the run, 130 for Ctrl-C,
        141 when the reader of stdout went away.
    """
    parser = build_parser()
    args = parser.parse_args(joined_ranges(sys.argv[1:] if argv is None else list(argv)))
    try:
        code = args.func(args)
        sys.stdout.flush()   # a closed pipe shows here, inside the try, not at exit
        return code
    except (UsageError, ValueError) as exc:
        print(f"acrobike: error: {exc}", file=sys.stderr)
        return 2
    except _stopped_errors() as exc:
        print(f"acrobike: the co-simulation stopped: {exc}", file=sys.stderr)
        return 1
    except _interrupted() as exc:
        print(f"acrobike: {exc} (Ctrl-C); no trace was written", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print("acrobike: interrupted (Ctrl-C); no trace was written", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader of stdout went away (`acrobike list | head -1`): stop quietly, as other tools do
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
