"""The reproduction report: every claim of the thesis and every scenario, run and written out.

``acrobike report`` (``make report``) runs the claims below and every scenario (the direct
simulation: the co-simulation of the FMUs agrees with it to 1e-9, `tests/test_scenarios.py`),
each figure at the thesis's timing and as its ``_1khz`` twin, the period-halving check and
the readings of sat2, and writes ``docs/reproduction.md`` from ``docs/reproduction.in.md``
(the prose) with one plot per figure in ``docs/figures/``. ``tests/test_report.py`` checks
that rows of the written report equal what the runs give now.
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable

import numpy as np

from ..config.scenario import Scenario, load_scenario, scenario_names
from ..evaluation.numbers import label, measure, outcome, outcome_matches
from ..output.recording import write_atomically
from ..paths import PROJECT_ROOT

TEMPLATE = PROJECT_ROOT / "docs" / "reproduction.in.md"
REPORT = PROJECT_ROOT / "docs" / "reproduction.md"
FIGURES = PROJECT_ROOT / "docs" / "figures"
TWIN_SUFFIX = "_1khz"
#: The readings of Eq. 4.48's sat2 run on Fig. 4.32-4.34: (name, u0_mode code, u0_limit).
SAT2_READINGS = (("unit saturation ±1 (sat of Sec. 4.1.2)", 1, 1.0), ("saturation at ±2", 1, 2.0),
                 ("smooth: tanh", 3, 1.0), ("no saturation", 1, 1e9))
SAT2_SCENARIOS = ("fig4_32", "fig4_33a", "fig4_33b", "fig4_34")


def _fmt(value: float, digits: int = 4) -> str:
    """A number as the report prints it: ``digits`` significant digits, a true minus sign, NaN as never."""
    if isinstance(value, float) and math.isnan(value):
        return "never"
    text = f"{value:.{digits}g}"
    return text.replace("-", "−")


def _vector(values, digits: int = 6) -> str:
    return "[" + ", ".join(_fmt(float(v), digits) for v in values) + "]"


def _cells(*cells: str) -> str:
    """A markdown table row; a '|' inside a cell (|θb|) is escaped."""
    return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"


def _yes(ok: bool) -> str:
    return "yes" if ok else "**no**"


# ----- claims that need no scenario: model, actuator, controller design ------------------------
@dataclass(frozen=True)
class Claim:
    """One claim: what the thesis says, where, and a function giving (value here, match)."""

    key: str
    section: str
    claim: str
    where: str
    thesis: str
    measure: Callable[[], tuple[str, bool]]
    test: str

    def row(self) -> str:
        """The claim as a Markdown table row."""
        value, ok = self.measure()
        return _cells(self.claim, self.where, self.thesis, value, _yes(ok), f"`{self.test}`")


def _model():
    from plant import Acrobot

    return Acrobot()


def _eig(A) -> list[float]:
    return sorted(np.linalg.eigvals(A), key=lambda z: (-z.real, z.imag))


def _upright_eig():
    from plant import linearize_upright

    ev = _eig(linearize_upright(_model())[0])
    ok = np.allclose(sorted(abs(e.real) for e in ev), [4.1809, 4.1809, 9.4193, 9.4193], atol=5e-5)
    return "±" + ", ±".join(_fmt(abs(e.real), 6) for e in ev[:2]), ok


def _pfl_eig():
    from plant import linearize_pfl

    ev = _eig(linearize_pfl(_model())[0])
    ok = np.allclose(sorted(e.real for e in ev), [-4.2610, 0.0, 0.0, 4.2610], atol=5e-5)
    return f"±{_fmt(ev[0].real, 6)}, 0, 0", ok


def _states(n: int = 50):
    rng = np.random.default_rng(7)
    for _ in range(n):
        x = tuple(rng.uniform([-0.6, -2.0, -3.0, -8.0], [0.6, 2.0, 3.0, 8.0]))
        yield x, rng.uniform(-60, 60), rng.uniform(-10, 10)


def _matrix_vs_expanded():
    m = _model()
    worst = 0.0
    for x, tau, tau_d in _states():
        ab, ap = m.accelerations(x, tau, tau_d)
        t = m.torque_terms(x, tau, tau_d)
        j = m.j_tot(x[1])
        for lhs, rhs in ((j * ab, t["T_bc"] + t["T_bg"] + t["T_btau"] + t["T_bd"]),
                         (j * ap, t["T_pc"] + t["T_pg"] + t["T_ptau"] + t["T_pd"])):
            worst = max(worst, abs(lhs - rhs) / max(1.0, abs(rhs)))
    return f"largest relative difference {_fmt(worst, 2)} over 50 random states", worst < 1e-11


def _j_tot():
    m = _model()
    p = m.params
    worst = max(abs(m.j_tot(tp) - np.linalg.det(m.mass_matrix(tp)) / (p.m_p * p.r_p**2)) / m.j_tot(tp)
                for tp in np.linspace(-2, 2, 41))
    return f"equal to {_fmt(worst, 2)} (relative); the listings' J_tot is not (errata 5)", worst < 1e-12


def _lqr_region():
    from controller import ControllerParams

    from ..engines.direct import simulate_direct
    from ..runtypes import Setup

    ends = {}
    for theta_b in (0.6, 0.7):
        x0 = (math.radians(theta_b), math.radians(1.2), 0.0, 0.0)
        rows = simulate_direct(Setup(controller=ControllerParams(strategy="lqr"), x0=x0, stop_time=4.0))
        ends[theta_b] = outcome(rows)
    return (f"from (0.6°, 1.2°): {ends[0.6]}; from (0.7°, 1.2°): {ends[0.7]} (1 kHz)",
            ends[0.6] == "balanced" and ends[0.7] != "balanced")


def _a42():
    from plant import linearize_upright

    a = linearize_upright(_model())[0][3, 1]
    return f"A(4,2) = +{_fmt(a, 5)}", abs(a - 81.68) < 0.005


def _lqr():
    from controller import upright_lqr

    K, poles = upright_lqr(_model())
    ok = np.allclose(K.ravel(), [-975.63, -57.24, -227.34, -19.74], atol=0.006)
    return f"K = {_vector(K.ravel())}", ok


def _lqr_poles():
    from controller import upright_lqr

    poles = np.sort(upright_lqr(_model())[1].real)
    return _vector(poles, 5), np.allclose(poles, [-10.99, -8.09, -4.20, -4.16], atol=0.006)


def _pfl_lqr():
    from controller import pfl_lqr

    K = pfl_lqr(_model())[0].ravel()
    ok = np.allclose(K, [-918.05, -57.02, -215.48, -17.39], atol=0.006)
    return f"K = {_vector(K)}" + ("" if ok else " — ten times the print, as the listing (errata 2)"), ok


def _pfl_lqr_poles():
    from controller import pfl_lqr

    poles = sorted(pfl_lqr(_model())[1], key=lambda z: (z.real, z.imag))
    text = ", ".join(_fmt(z.real, 5) + (f" ± {_fmt(abs(z.imag), 3)}j" if abs(z.imag) > 1e-9 else "")
                     for z in poles if z.imag >= 0.0)
    ok = np.allclose(sorted(p.real for p in poles), [-31.767, -4.253, -4.253, -1.001], atol=6e-4)
    return text, ok


def _motor():
    from motor import MotorParams

    return MotorParams()


def _ra_phi():
    m = _motor()
    return (f"R_a = {_fmt(m.R_a, 5)} Ω, φ_m = {_fmt(m.phi_m, 5)} Vs",
            abs(m.R_a - 0.435) < 0.0005 and abs(m.phi_m - 0.062) < 0.0005)


def _k():
    m = _motor()
    return f"{_fmt(m.k * 1e4, 5)}·10⁻⁴ Nms", abs(m.k - 1.01e-4) < 0.005e-4


def _t_a():
    m = _motor()
    return f"{_fmt(m.T_a * 1e3, 3)} ms", abs(m.T_a - 0.9e-3) < 0.05e-3


def _tau_pn():
    m = _motor()
    return f"{_fmt(m.tau_pn, 4)} Nm", abs(m.tau_pn - 19.44) < 0.005


def _uncontrolled():
    m = _motor()
    return f"{_fmt(m.I_a_max_uncontrolled, 4)} A", abs(m.I_a_max_uncontrolled - 120.0) < 1.0


def _full_current_speed():
    m = _motor()
    return (f"{_fmt(m.omega_m_full_current, 4)} rad/s at the motor, {_fmt(m.omega_p_full_current, 3)} rad/s at the "
            "pendulum", True)


def _current_step():
    from motor import DCMotorDrive

    m = _motor()
    drive, target, h = DCMotorDrive(m), 5.0, m.T_s / 20
    n = round(0.012 / h)
    i = np.array([drive.step(h, target * m.R * m.phi_m, 0.0).i_a for _ in range(n)])
    t = h * np.arange(1, n + 1)
    t10, t90, t100 = (t[np.argmax(i >= f * target)] for f in (0.1, 0.9, 1.0))
    overshoot = i.max() / target - 1.0
    return (f"5 A step: rise 10–90 % {_fmt((t90 - t10) * 1e3, 2)} ms, at 100 % after {_fmt(t100 * 1e3, 3)} ms, "
            f"overshoot {_fmt(overshoot * 100, 2)} %", t100 < 2e-3 and overshoot < 0.1)


CLAIMS = [
    Claim("matrix_form", "model", "Matrix form Eq. 3.8–3.11 and expanded Eq. 3.20a/b are the same model", "Sec. 3.8.1",
          "the same", _matrix_vs_expanded, "test_plant_model.py::test_matrix_form_matches_expanded_eq_3_20"),
    Claim("j_tot", "model", "J_tot = det M/(m_p r_p²)", "Eq. 3.19", "the same", _j_tot,
          "test_plant_model.py::test_j_tot_is_det_m_over_mp_rp2_eq_3_19"),
    Claim("eig_upright", "model", "eig(A) of the upright linearisation", "Eq. 3.29", "±9.4193, ±4.1809",
          _upright_eig, "test_linearize.py::test_upright_eigenvalues_eq_3_29"),
    Claim("a42", "model", "A(4,2) of Eq. 3.28a, derived", "Eq. 3.28a (printed −81.68)", "+81.68 (errata 1)", _a42,
          "test_linearize.py::test_upright_entries_eq_3_28"),
    Claim("eig_pfl", "model", "eig(A) of the PFL linearisation", "Eq. 3.33", "±4.2610, 0, 0", _pfl_eig,
          "test_linearize.py::test_pfl_entries_and_eigenvalues_eq_3_32_3_33"),
    Claim("ra_phi", "actuator", "Armature resistance and flux from the data sheet", "Eq. 2.13",
          "R_a = 0.435 Ω, φ_m = 0.062 Vs", _ra_phi, "test_motor.py::test_eq_2_13_R_a_phi_m_printed_values"),
    Claim("k", "actuator", "Friction coefficient", "Eq. 2.17", "1.01·10⁻⁴ Nms", _k,
          "test_motor.py::test_eq_2_14_to_2_17_losses"),
    Claim("t_a", "actuator", "Armature time constant", "Sec. 2.5.1", "≈ 0.9 ms", _t_a,
          "test_motor.py::test_sec_2_5_1_T_a"),
    Claim("tau_pn", "actuator", "Nominal torque at the pendulum", "Eq. 2.7", "19.44 Nm", _tau_pn,
          "test_motor.py::test_eq_2_7_tau_pn"),
    Claim("uncontrolled", "actuator", "Uncontrolled worst-case current", "Eq. 2.21 / text", "120 A (text)",
          _uncontrolled, "test_motor.py::test_eq_2_21_uncontrolled_current"),
    Claim("full_current", "actuator", "Upper speed for full current at 24 V", "Sec. 2.5.3", "not given",
          _full_current_speed, "test_motor.py::test_eq_2_20_full_current_speed_limit"),
    Claim("current_step", "actuator", "Current loop responds within the ms area, damping 0.7", "Fig. 2.8, Sec. 2.5.3",
          "within a ms", _current_step, "test_motor.py::test_sec_2_5_3_current_step_response_fig_2_8"),
    Claim("lqr", "controllers", "LQR gain", "Eq. 4.16", "K = [−975.63, −57.24, −227.34, −19.74]", _lqr,
          "test_controller.py::test_lqr_on_eq_3_28_gives_eq_4_16_and_poles_eq_4_17"),
    Claim("lqr_poles", "controllers", "LQR closed-loop poles", "Eq. 4.17", "−10.99, −8.09, −4.20, −4.16", _lqr_poles,
          "test_controller.py::test_lqr_on_eq_3_28_gives_eq_4_16_and_poles_eq_4_17"),
    Claim("lqr_region", "controllers", "LQR region of attraction at rest", "Eq. 4.18", "(0.6°, 1.2°)", _lqr_region,
          "test_direct_simulation.py::test_lqr_from_the_edge_of_its_region_of_attraction_stabilises_eq_4_18"),
    Claim("pfl_lqr", "controllers", "PFL-LQR gain", "Eq. 4.40b", "K = [−918.05, −57.02, −215.48, −17.39]", _pfl_lqr,
          "test_controller.py::test_pfl_lqr_on_eq_3_32_gives_ten_times_eq_4_40b_and_poles_eq_4_42"),
    Claim("pfl_lqr_poles", "controllers", "PFL-LQR closed-loop poles", "Eq. 4.42", "−31.767, −4.253 ± 0.088j, −1.001",
          _pfl_lqr_poles, "test_controller.py::test_pfl_lqr_on_eq_3_32_gives_ten_times_eq_4_40b_and_poles_eq_4_42"),
]

CLAIM_HEADER = "| claim | where | thesis | here | match | test |\n|---|---|---|---|---|---|"


def _claims_table(section: str) -> str:
    """The Markdown table of the claims of one section."""
    return "\n".join([CLAIM_HEADER] + [c.row() for c in CLAIMS if c.section == section])


# ----- scenarios ---------------------------------------------------------------------------------
#: Scenarios of designs beyond the thesis, reported in docs/swingup.md, docs/optimal_swingup.md and docs/sensors.md
#: rather than here.
BEYOND_THESIS = ("swingup", "swingup_motor", "swingup_optimal", "default_sensors")


def _thesis_scenario_names() -> list[str]:
    """The scenarios named after thesis figures, in report order."""
    return [n for n in scenario_names() if n not in BEYOND_THESIS]


def figure_names() -> list[str]:
    """The scenarios the report shows in its own rows: all but the 1 kHz twins (shown beside them) and
    the designs beyond the thesis."""
    return [n for n in _thesis_scenario_names() if not n.endswith(TWIN_SUFFIX)]


def twin_of(name: str) -> str | None:
    """The 1 kHz twin of a thesis-timing scenario, or None."""
    twin = name + TWIN_SUFFIX
    return twin if twin in scenario_names() else None


def _period_text(scenario: Scenario) -> str:
    """The controller's sample period in words for the report."""
    period = scenario.to_setup().controller.sample_period
    return f"{_fmt(period * 1e6, 3)} µs" if period < 1e-3 else f"{_fmt(period * 1e3, 3)} ms"


def run_rows(scenario: Scenario) -> np.ndarray:
    """The rows of a scenario's run as the report measures it (direct simulation)."""
    from ..engines.direct import simulate_direct

    return simulate_direct(scenario.to_setup())


def _run_named(job: tuple[str, dict]) -> tuple[str, dict, np.ndarray]:
    """A worker's job: (scenario name, changes) → rows. Changes: sample period factor and --set assignments."""
    name, changes = job
    return name, changes, run_rows(changed(load_scenario(name), **changes))


def changed(scenario: Scenario, period_factor: float = 1.0, assignments: tuple[str, ...] = ()) -> Scenario:
    """The scenario with its controller and plant periods scaled by ``period_factor`` and ``assignments`` set.

    Parameters
    ----------
    scenario : Scenario
    period_factor : float
        Scales the plant's, the drive's and the controller's steps and the sample period.
    assignments : tuple of str
        ``--set`` assignments applied first.

    Returns
    -------
    Scenario
        A changed copy.
    """
    out = scenario.with_set(list(assignments)) if assignments else scenario
    if period_factor != 1.0:
        r = out.rates
        out = replace(out, rates=replace(r, plant=r.plant * period_factor, controller=r.controller * period_factor,
                                         motor=r.motor * period_factor))
        out.params = {k: dict(v) for k, v in out.params.items()}
        out.params["controller"]["sample_period"] = out.rates.controller
        out.check()
    return out


def _number_cells(scenario: Scenario, rows: np.ndarray, twin_rows: np.ndarray | None) -> list[tuple[str, ...]]:
    """(quantity, thesis, thesis timing, 1 kHz, match) for the outcome and each number of the scenario."""
    reg = scenario.regression
    thesis_outcome = reg.get("thesis_outcome", reg.get("outcome"))
    is_figure = scenario.name.startswith("fig")
    here = outcome(rows)
    cells = [("outcome", thesis_outcome if is_figure else "—", here,
              outcome(twin_rows) if twin_rows is not None else "—",
              _yes(outcome_matches(thesis_outcome, here)) if is_figure else "—")]
    for name, spec in reg.get("numbers", {}).items():
        value = measure(rows, name, spec.get("after"), spec.get("before"))
        twin = _fmt(measure(twin_rows, name, spec.get("after"), spec.get("before"))) if twin_rows is not None else "—"
        window = f" after {_fmt(spec['after'])} s" if "after" in spec else ""
        if "thesis" in spec:
            thesis, ok = f"{_fmt(spec['thesis'])} ± {_fmt(spec['tolerance'])}", _yes(abs(value - spec["thesis"]) <=
                                                                                 spec["tolerance"])
        else:
            thesis, ok = "—", "—"
        cells.append((label(name) + window, thesis, _fmt(value), twin, ok))
    return cells


SCENARIO_HEADER = ("| scenario | quantity | thesis | thesis timing | 1 kHz | match | test |\n"
                   "|---|---|---|---|---|---|---|")


def scenario_lines(name: str, rows: np.ndarray, twin_rows: np.ndarray | None) -> list[str]:
    """The scenario's rows of the table; the test column names the parameters of tests/test_scenarios.py.

    Parameters
    ----------
    name : str
        The scenario.
    rows, twin_rows : ndarray
        Its run and its 1 kHz twin's (None without one).

    Returns
    -------
    list of str
    """
    scenario = load_scenario(name)
    first = f"[{name}](figures/{name}.png) ({_period_text(scenario)})"
    test = "`test_scenarios.py` " + ", ".join(f"[{n}]" for n in (name, twin_of(name)) if n)
    lines = []
    for i, cells in enumerate(_number_cells(scenario, rows, twin_rows)):
        lines.append(_cells(first if i == 0 else "", *cells, test if i == 0 else ""))
    return lines


def _plot_figure(name: str, rows: np.ndarray, twin_rows: np.ndarray | None, folder: Path = FIGURES) -> Path:
    """Angles, torque and mode of the scenario, its 1 kHz twin dashed (plotting.plot_runs); a small PNG."""
    from ..output.plotting import Trace, plot_runs

    scenario = load_scenario(name)
    plant = scenario.to_setup().plant
    traces = [Trace(rows, _period_text(scenario), plant)]
    if twin_rows is not None:
        traces.append(Trace(twin_rows, "1 kHz", load_scenario(twin_of(name)).to_setup().plant))
    folder.mkdir(parents=True, exist_ok=True)
    return plot_runs(traces, folder / f"{name}.png", f"{name}: {scenario.title}", figsize=(6.4, 5.0), dpi=72,
                     fontsize=6)


# ----- the period-halving check and the sat2 readings -------------------------------------------
HALVING_HEADER = ("| scenario | period | quantity | at the period | at half of it | change | tolerance | within |\n"
                  "|---|---|---|---|---|---|---|---|")


def halving_lines(name: str, rows: np.ndarray, half_rows: np.ndarray) -> list[str]:
    """Report lines on how the numbers move when the period is halved.

    Parameters
    ----------
    name : str
        The scenario.
    rows, half_rows : ndarray
        Its run and the run at half its period.

    Returns
    -------
    list of str
    """
    scenario = load_scenario(name)
    lines = [_cells(name, _period_text(scenario), "outcome", outcome(rows), outcome(half_rows), "", "",
                    _yes(outcome(rows) == outcome(half_rows)))]
    for number, spec in scenario.regression.get("numbers", {}).items():
        a = measure(rows, number, spec.get("after"), spec.get("before"))
        b = measure(half_rows, number, spec.get("after"), spec.get("before"))
        change = abs(b - a) if not (math.isnan(a) and math.isnan(b)) else 0.0
        lines.append(_cells("", "", label(number), _fmt(a), _fmt(b), _fmt(change, 2), _fmt(spec["tolerance"]),
                            _yes(change <= spec["tolerance"])))
    return lines


SAT2_HEADER = ("| scenario | reading of sat2 | min θp [deg] | max θp after 0.5 s [deg] | outcome |\n"
               "|---|---|---|---|---|")


def _sat2_assignments(mode: int, level: float) -> tuple[str, ...]:
    """The --set assignments of the sat2 variant with ``mode`` and ``level``."""
    return (f"controller.u0_mode={mode}", f"controller.u0_limit={level!r}")


def _sat2_line(name: str, reading: str, rows: np.ndarray) -> str:
    """A report table row of one sat2 run."""
    return _cells(name, reading, _fmt(measure(rows, "min_theta_p_deg")),
                  _fmt(measure(rows, "max_theta_p_deg", after=0.5)),
                  outcome(rows))


# ----- the whole report --------------------------------------------------------------------------
def _cost(name: str) -> float:
    s = load_scenario(name)
    return s.stop_time / s.rates.base


def _run_all(jobs: list[tuple[str, dict]], workers: int | None = None, log=None) -> dict:
    """Run the jobs on a local Dask cluster (``sweeps.Cluster``, ``workers`` processes), longest first; returns
    {(name, changes as key): rows}. Progress lines go to ``log`` (default: the current sys.stderr)."""
    log = log or sys.stderr
    from distributed import as_completed

    from ..engines.batch import prepare
    from .sweeps import Cluster

    order = sorted(jobs, key=lambda j: -_cost(j[0]) / j[1].get("period_factor", 1.0))
    results = {}
    prepare(announce=lambda text: print(text, file=log, flush=True))   # once, before the workers load its build
    with Cluster(workers=workers) as client:   # the sweeps' local Dask cluster, a process per core
        futures = client.map(_run_named, order, pure=False)
        for i, future in enumerate(as_completed(futures), 1):
            name, changes, rows = future.result()
            results[_key(name, changes)] = rows
            print(f"[{i}/{len(order)}] {name} {changes or ''}", file=log, flush=True)
    return results


def _key(name: str, changes: dict) -> tuple:
    return name, tuple(sorted((k, tuple(v) if isinstance(v, (list, tuple)) else v) for k, v in changes.items()))


def _build(halving: bool = True, workers: int | None = None, figures: Path = FIGURES, log=None) -> str:
    """Run everything and return the report's text (plots written to ``figures``)."""
    names = _thesis_scenario_names()
    jobs = [(n, {}) for n in names]
    figures_only = [n for n in figure_names() if n.startswith("fig")]
    if halving:
        jobs += [(n, {"period_factor": 0.5}) for n in figures_only]
    jobs += [(n, {"assignments": _sat2_assignments(mode, level)}) for n in SAT2_SCENARIOS
             for _, mode, level in SAT2_READINGS[1:]]
    results = _run_all(jobs, workers, log)

    def rows_of(name, **changes):
        return results[_key(name, changes)]

    scenario_table = [SCENARIO_HEADER]
    for name in figure_names():
        twin = twin_of(name)
        twin_rows = rows_of(twin) if twin else None
        scenario_table += scenario_lines(name, rows_of(name), twin_rows)
        _plot_figure(name, rows_of(name), twin_rows, figures)
    halving_table = [HALVING_HEADER]
    if halving:
        for name in figures_only:
            halving_table += halving_lines(name, rows_of(name), rows_of(name, period_factor=0.5))
    else:
        halving_table.append("| (not run: `acrobike report --no-halving`) | | | | | | | |")
    sat2_table = [SAT2_HEADER]
    for name in SAT2_SCENARIOS:
        sat2_table.append(_sat2_line(name, SAT2_READINGS[0][0], rows_of(name)))
        for reading, mode, level in SAT2_READINGS[1:]:
            sat2_table.append(_sat2_line(name, reading, rows_of(name, assignments=_sat2_assignments(mode, level))))
    text = TEMPLATE.read_text(encoding="utf-8")
    for marker, table in (("model", _claims_table("model")), ("actuator", _claims_table("actuator")),
                          ("controllers", _claims_table("controllers")), ("scenarios", "\n".join(scenario_table)),
                          ("halving", "\n".join(halving_table)), ("sat2", "\n".join(sat2_table))):
        text = text.replace(f"{{{{ table: {marker} }}}}", table)
    return text


def check_inputs(path: Path) -> None:
    """Refuse, before anything runs, a report that cannot be written: no template (``docs/reproduction.in.md``
    is in a source checkout, not in an installed package, whose folder the report must not write into either),
    or a destination folder that cannot be made or written.

    Parameters
    ----------
    path : Path
        Where the report is to go.

    Raises
    ------
    ValueError
        With the reason, in one line.
    """
    if not TEMPLATE.is_file():
        raise ValueError(f"the report is written from {TEMPLATE.name} in docs/ of a source checkout, and there is "
                         f"none here ({TEMPLATE.parent}): run `acrobike report` from a clone of the repository")
    folder = Path(path).resolve().parent
    existing = next(p for p in (folder, *folder.parents) if p.exists())
    if not existing.is_dir() or not os.access(existing, os.W_OK | os.X_OK):
        raise ValueError(f"cannot write the report into {folder}: {existing} is not a writable folder")


def write(path: Path = REPORT, halving: bool = True, workers: int | None = None, log=None) -> Path:
    """Run every scenario and write docs/reproduction.md (with the period-halving runs when ``halving``), after
    ``check_inputs`` (ValueError before any run).

    Parameters
    ----------
    path : Path
        docs/reproduction.md by default.
    halving : bool
        Also run every thesis-timing scenario at half its period.
    workers : int, optional
        Processes for the runs (default: one per core).
    log : file, optional
        Where progress lines go (default: the current sys.stderr).

    Returns
    -------
    Path
    """
    check_inputs(path)
    text = _build(halving, workers, path.parent / "figures", log)
    return write_atomically(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))
