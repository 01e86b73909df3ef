"""Time-response plots laid out like the thesis's figures: angles with the stops, torques, mode, current, voltage.

One trace or several overlaid (``acrobike plot A.csv B.csv``, the report's figure and its 1 kHz twin):
each run in its own line style, each signal in its own colour, a legend naming the runs.
"""

from __future__ import annotations

import json
import re
import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from plant import PlantParams

from .animation import MODE_NAMES
from .recording import UNITS

#: The line style of the first, second, … run of an overlay.
LINESTYLES = ("-", "--", ":", "-.")
#: A stop is inside the angle panel's view once the run comes within this share of it.
STOP_IN_VIEW = 0.5
#: The panels' heights relative to the angles'.
PANEL_HEIGHTS = {"angles": 1.0, "torque": 1.0, "mode": 0.5, "current": 0.8, "voltage": 0.8}
#: Font size of the title [pt].
TITLE_FONTSIZE = 10.0


@dataclass
class Trace:
    """One run to plot.

    Attributes
    ----------
    rows : numpy.ndarray
        ``simulate``'s or ``read_result``'s rows.
    label : str
        The run's name in the legend (unused for a single run).
    params : PlantParams or None
        The run's plant, for its stops; Table 2.1 when None.
    """

    rows: np.ndarray
    label: str = ""
    params: PlantParams | None = None


def plot_trace(rows: np.ndarray, path: Path, title: str = "", params: PlantParams | None = None) -> Path:
    """Plot a trace: stacked panels sharing the time axis.

    Parameters
    ----------
    rows : numpy.ndarray
        ``simulate``'s or ``read_result``'s rows. The angles (with the stops) are drawn always; the torques,
        the mode and the drive's current and voltage where the rows have them.
    path : Path
        The image to write (PNG, or any format matplotlib knows by the suffix).
    title : str
        The figure's title, wrapped at its phrases to fit; a newline starts a line.
    params : PlantParams, optional
        The run's plant, whose stops are drawn; Table 2.1's when None.

    Returns
    -------
    Path
        ``path``.
    """
    return plot_runs([Trace(rows, params=params)], path, title)


def plot_runs(traces: list[Trace], path: Path, title: str = "", figsize: tuple[float, float] | None = None,
              dpi: float = 110, fontsize: float = 8.0) -> Path:
    """Plot one or more traces overlaid, the run named by its line style in a legend.

    Panels: the angles with the stops (a stop the runs stay far from is named, not drawn); the torques
    (τ, and τ_ref, the drive's reference, with the drive; τ_d when pushed); the modes the runs used; the
    drive's current and its voltage, each on its own axis.

    Parameters
    ----------
    traces : list of Trace
        The runs; at most four are told apart by their line styles, more repeat them.
    path : Path
        The image to write.
    title : str
        The figure's title (``fit_title``).
    figsize : tuple of float, optional
        Width and height [in]; default 8 wide, 2.2 per panel.
    dpi : float
        Resolution of the written image.
    fontsize : float
        Font size of the legends [pt].

    Returns
    -------
    Path
        ``path``.
    """
    import matplotlib.pyplot as plt

    fig = draw_runs(traces, title, figsize, fontsize)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def draw_runs(traces: list[Trace], title: str = "", figsize: tuple[float, float] | None = None,
              fontsize: float = 8.0):
    """The figure ``plot_runs`` writes.

    Parameters
    ----------
    traces : list of Trace
    title : str
    figsize : tuple of float, optional
    fontsize : float

    Returns
    -------
    matplotlib.figure.Figure
        Its axes are the panels, top to bottom (``panel_kinds``).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kinds = panel_kinds([t.rows for t in traces])
    n = len(kinds)
    ratios = [PANEL_HEIGHTS[k] for k in kinds]
    fig, axes = plt.subplots(n, 1, sharex=True, figsize=figsize or (8, 2.2 * max(sum(ratios), 2)),
                             constrained_layout=True, squeeze=False, height_ratios=ratios)
    axes = list(axes[:, 0])
    draw = {"angles": _draw_angles, "torque": _draw_torque, "mode": _draw_mode, "current": _draw_current,
            "voltage": _draw_voltage}
    for ax, kind in zip(axes, kinds, strict=True):
        draw[kind](ax, traces)
        ax.grid(True, alpha=0.3)
        _signal_legend(ax, fontsize)
    axes[-1].set_xlabel(f"time [{UNITS['time']}]")
    if title:
        fit_title(fig, title)
    if len(traces) > 1:
        _run_legend(fig, traces, fontsize)
    return fig


def with_motor(rows: np.ndarray) -> bool:
    """Whether a trace has the drive: a current column that is not all zero."""
    return "i_a" in rows.dtype.names and bool(np.any(rows["i_a"] != 0.0))


def panel_kinds(rows_list: list[np.ndarray]) -> list[str]:
    """The panels of a plot of these traces, top to bottom: angles, torque, mode, current, voltage."""
    names = set().union(*(r.dtype.names for r in rows_list))
    kinds = ["angles"]
    if names & {"tau", "tau_ref", "tau_d"}:
        kinds.append("torque")
    if "mode" in names:
        kinds.append("mode")
    if any(with_motor(r) for r in rows_list):
        kinds.append("current")
        if "v_a" in names:
            kinds.append("voltage")
    return kinds


def _style(i: int) -> str:
    return LINESTYLES[i % len(LINESTYLES)]


def _labelled(ax, label: str) -> str:
    """A signal's label in the panel's legend once, on its first line: the line style names the run."""
    return "_nolegend_" if label in ax.get_legend_handles_labels()[1] else label


def _draw_angles(ax, traces: list[Trace]) -> None:
    """θb and θp with the stops of each run's plant; the view includes a stop the runs come near."""
    peaks = {"theta_b_deg": 0.0, "theta_p_deg": 0.0}
    for i, tr in enumerate(traces):
        for name, colour, label in (("theta_b_deg", "C0", r"$\theta_b$"), ("theta_p_deg", "C1", r"$\theta_p$")):
            ax.plot(tr.rows["time"], tr.rows[name], _style(i), color=colour, lw=1, label=_labelled(ax, label))
            peaks[name] = max(peaks[name], float(np.nanmax(np.abs(tr.rows[name]), initial=0.0)))
    low, high = ax.get_ylim()
    hidden = []
    for name, colour, what, lims in (("theta_b_deg", "C0", "bicycle", stops_deg(traces)[0]),
                                     ("theta_p_deg", "C1", "pendulum", stops_deg(traces)[1])):
        for lim in lims:
            if peaks[name] >= STOP_IN_VIEW * lim:
                low, high = min(low, -1.05 * lim), max(high, 1.05 * lim)
                for side in (-1.0, 1.0):
                    ax.axhline(side * lim, color=colour, ls=(0, (1, 3)), lw=1.2,
                               label=f"{what} stop ±{lim:g}°" if side > 0 else "_nolegend_")
            else:
                hidden.append(f"{what} ±{lim:g}°")
    ax.set_ylim(low, high)
    if hidden:
        ax.text(0.01, 0.03, "stops beyond the view: " + ", ".join(hidden), transform=ax.transAxes, va="bottom",
                fontsize=7, color="0.35")
    ax.set_ylabel(f"angle [{UNITS['theta_b_deg']}]")


def stops_deg(traces: list[Trace]) -> tuple[list[float], list[float]]:
    """The distinct stops of the runs' plants [deg]: (bicycle's, pendulum's), Table 2.1's for a run without."""
    b, p = set(), set()
    for tr in traces:
        params = tr.params or PlantParams()
        b.add(round(float(np.degrees(params.theta_b_lim)), 9))
        p.add(round(float(np.degrees(params.theta_p_lim)), 9))
    return sorted(b), sorted(p)


def _draw_torque(ax, traces: list[Trace]) -> None:
    """τ; τ_ref, the drive's reference, against it when the run has the drive; τ_d when there is a push."""
    signals = (("tau", "C2", r"$\tau$"), ("tau_ref", "C4", r"$\tau_{ref}$ (to the drive)"),
               ("tau_d", "C5", r"$\tau_d$ (push)"))
    for i, tr in enumerate(traces):
        names = tr.rows.dtype.names
        for name, colour, label in signals:
            if name not in names or (name == "tau_ref" and "tau" in names and not with_motor(tr.rows)):
                continue
            if name == "tau_d" and not np.any(tr.rows[name] != 0.0):
                continue
            ax.plot(tr.rows["time"], tr.rows[name], _style(i), color=colour, lw=1, label=_labelled(ax, label))
    ax.set_ylabel(f"torque [{UNITS['tau']}]")


def _draw_mode(ax, traces: list[Trace]) -> None:
    """The Supervisor's mode, ticks for the modes the runs used only."""
    used = set()
    for i, tr in enumerate(traces):
        if "mode" in tr.rows.dtype.names:
            ax.step(tr.rows["time"], tr.rows["mode"], _style(i), color="C3", lw=1, where="post")
            used |= {int(m) for m in np.unique(tr.rows["mode"])}
    ticks = sorted(used)
    ax.set_yticks(ticks, [MODE_NAMES.get(m) or f"mode {m}" for m in ticks])
    ax.set_ylim(min(ticks, default=0) - 0.5, max(ticks, default=0) + 0.5)
    ax.set_ylabel("mode")


def _draw_drive(ax, traces: list[Trace], name: str, colour: str, what: str) -> None:
    for i, tr in enumerate(traces):
        if name in tr.rows.dtype.names and with_motor(tr.rows):
            ax.plot(tr.rows["time"], tr.rows[name], _style(i), color=colour, lw=1)
    ax.set_ylabel(f"{what} [{UNITS[name]}]")


def _draw_current(ax, traces: list[Trace]) -> None:
    """The drive's armature current."""
    _draw_drive(ax, traces, "i_a", "C6", "current $i_a$")


def _draw_voltage(ax, traces: list[Trace]) -> None:
    """The drive's armature voltage."""
    _draw_drive(ax, traces, "v_a", "C7", "voltage $v_a$")


def _signal_legend(ax, fontsize: float) -> None:
    """The panel's signals by colour, drawn solid whichever run drew them first; the stops as drawn."""
    from matplotlib.lines import Line2D

    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return
    proxies = [h if "stop" in label else Line2D([], [], color=h.get_color(), lw=1)
               for h, label in zip(handles, labels, strict=True)]
    ax.legend(proxies, labels, loc="upper right", fontsize=fontsize, ncol=2)


def _run_legend(fig, traces: list[Trace], fontsize: float) -> None:
    """A legend of the runs by line style, under the title."""
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color="k", ls=_style(i), lw=1) for i in range(len(traces))]
    fig.legend(handles, [t.label for t in traces], loc="outside lower center", fontsize=fontsize,
               ncol=1 if len(traces) > 2 else len(traces), frameon=False)


def wrap_phrases(text: str, chars: int) -> list[str]:
    """``text`` in lines of at most ``chars`` characters, broken after ', ', '; ', ': ' or before ' (' where one
    fits, inside a phrase only when the phrase alone is longer than a line (then filling the line before it);
    a newline always breaks.

    Parameters
    ----------
    text : str
    chars : int
        The longest line.

    Returns
    -------
    list of str
    """
    lines: list[str] = []
    for paragraph in text.split("\n"):
        line = ""
        for phrase in re.split(r"(?<=[,;:]) | (?=\()", paragraph):
            candidate = f"{line} {phrase}" if line else phrase
            if len(candidate) <= chars:
                line = candidate
                continue
            if len(phrase) > chars:   # broken inside anyway: fill the line first
                pieces = textwrap.wrap(candidate, chars)
            else:
                pieces = [line, phrase] if line else [phrase]
            lines += pieces[:-1]
            line = pieces[-1]
        lines.append(line)
    return lines


def fit_title(fig, title: str):
    """The figure's title, broken at its phrases into lines that fit its width (about 0.6 em per character).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    title : str

    Returns
    -------
    matplotlib.text.Text
    """
    width_pt = fig.get_figwidth() * 72.0
    chars = max(20, int(width_pt / (0.6 * TITLE_FONTSIZE)))
    return fig.suptitle("\n".join(wrap_phrases(title, chars)), fontsize=TITLE_FONTSIZE)


def run_title(scenario: str, title: str, assignments: list[str] = (), tag: str | None = None) -> str:
    """A run's title: ``scenario: title``, then a line with its ``--set`` and ``--tag`` when it has them.

    Parameters
    ----------
    scenario : str
        The scenario's name.
    title : str
        The scenario's title.
    assignments : list of str
        The run's ``--set`` assignments.
    tag : str, optional
        The run's ``--tag``.

    Returns
    -------
    str
    """
    extra = ([f"--set {', '.join(assignments)}"] if assignments else []) + ([f"--tag {tag}"] if tag else [])
    return f"{scenario}: {title}" + ("\n" + "; ".join(extra) if extra else "")


def read_sidecar(csv: Path) -> dict | None:
    """NAME.json beside a trace, or None when there is none or it is not JSON."""
    try:
        info = json.loads(Path(csv).with_suffix(".json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return info if isinstance(info, dict) and isinstance(info.get("scenario"), str) else None


def run_tag(csv: Path, scenario: str) -> str | None:
    """The ``--tag`` of a trace written as ``SCENARIO-TAG.csv``, or None."""
    stem = Path(csv).stem
    return stem[len(scenario) + 1:] or None if stem.startswith(f"{scenario}-") else None


def run_label(csv: Path, info: dict | None) -> str:
    """A run's name in a legend: its scenario, --tag and --set from NAME.json, else the file's name.

    Parameters
    ----------
    csv : Path
        The trace.
    info : dict or None
        Its NAME.json (``read_sidecar``).

    Returns
    -------
    str
    """
    csv = Path(csv)
    if info is None:
        return csv.name
    name = info["scenario"]
    tag = run_tag(csv, name)
    if tag:
        label = f"{name} --tag {tag}"
    else:
        label = name if csv.stem == name else f"{csv.stem} ({name})"
    sets = [str(s) for s in info.get("set", [])]
    return label + (f" --set {', '.join(sets)}" if sets else "")


def trace_from_csv(csv: Path) -> tuple[Trace, str]:
    """A trace read back with its name and plant from NAME.json, and its title.

    Parameters
    ----------
    csv : Path
        A trace of ``acrobike run`` or of another tool (``read_result``).

    Returns
    -------
    (Trace, str)
        The trace, and its title: ``run_title`` of the run, or the file's stem without NAME.json.
    """
    from .provenance import sidecar_scenario
    from .recording import read_result

    csv = Path(csv)
    rows = read_result(csv)
    info = read_sidecar(csv)
    scenario = sidecar_scenario(csv) if info is not None else None
    params = scenario.to_setup().plant if scenario is not None else None
    if info is None:
        return Trace(rows, csv.name, params), csv.stem
    name = info["scenario"]
    title = run_title(name, str(info.get("title", "")), [str(s) for s in info.get("set", [])], run_tag(csv, name))
    return Trace(rows, run_label(csv, info), params), title


def plot_csvs(csvs: list[Path], path: Path | None = None) -> Path:
    """Plot one trace, or overlay several, from their CSVs (``acrobike plot``).

    Parameters
    ----------
    csvs : list of Path
        The traces; each one's NAME.json, where there is one, names it and gives its stops.
    path : Path, optional
        The image; default beside the first trace: ``A.png``, or ``A_vs_B.png`` for several.

    Returns
    -------
    Path
    """
    csvs = [Path(c) for c in csvs]
    read = [trace_from_csv(c) for c in csvs]
    traces = [t for t, _ in read]
    titles = {t.split("\n")[0] for _, t in read}
    if len(read) == 1:
        title = read[0][1]
    elif len(titles) == 1:
        title = f"{titles.pop()}\n{len(read)} runs"
    else:
        title = f"{len(read)} runs"
    default = csvs[0].with_name("_vs_".join(c.stem for c in csvs) + ".png")
    return plot_runs(traces, Path(path) if path else default, title)
