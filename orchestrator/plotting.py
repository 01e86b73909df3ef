"""Time-response plots laid out like the thesis's figures: angles, torque, mode, motor."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np


def plot_trace(rows: np.ndarray, path: Path, title: str = "") -> Path:
    """Plot a trace: stacked panels sharing the time axis.

    Parameters
    ----------
    rows : numpy.ndarray
        ``simulate``'s or ``read_result``'s rows. The angles are drawn always; the torques, the mode
        and the drive's current and voltage where the rows have them.
    path : Path
        The image to write (PNG, or any format matplotlib knows by the suffix).
    title : str
        The figure's title, wrapped to fit.

    Returns
    -------
    Path
        ``path``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = rows.dtype.names
    torques = ["tau"] if "tau" in names else ["tau_ref"] if "tau_ref" in names else []
    if "tau_d" in names and np.any(rows["tau_d"] != 0.0):
        torques.append("tau_d")
    with_torque = bool(torques)
    with_mode = "mode" in names
    with_motor = "i_a" in names and np.any(rows["i_a"] != 0.0)
    n = 1 + with_torque + with_mode + with_motor
    fig, axes = plt.subplots(n, 1, sharex=True, figsize=(8, 2.2 * max(n, 2)), constrained_layout=True, squeeze=False)
    axes = list(axes[:, 0])
    panels = iter(axes)
    t = rows["time"]
    ax = next(panels)
    ax.plot(t, rows["theta_b_deg"], label=r"$\theta_b$")
    ax.plot(t, rows["theta_p_deg"], label=r"$\theta_p$")
    ax.set_ylabel("angle [deg]")
    ax.legend(loc="upper right")
    if with_torque:
        ax = next(panels)
        labels = {"tau": r"$\tau$", "tau_ref": r"$\tau_{ref}$", "tau_d": r"$\tau_d$"}
        for name in torques:
            ax.plot(t, rows[name], label=labels[name])
        ax.set_ylabel("torque [N m]")
        ax.legend(loc="upper right")
    if with_mode:
        ax = next(panels)
        ax.step(t, rows["mode"], where="post")
        ax.set_ylabel("mode")
        ax.set_yticks([1, 2, 3])
        ax.set_yticklabels(["swing-up", "Lai 2", "LQR"])
    if with_motor:
        ax = next(panels)
        ax.plot(t, rows["i_a"], label=r"$i_a$ [A]")
        if "v_a" in names:
            ax.plot(t, rows["v_a"], label=r"$v_a$ [V]")
        ax.set_ylabel("motor")
        ax.legend(loc="upper right")
    axes[-1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    if title:
        fit_title(fig, title)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fit_title(fig, title: str):
    """The figure's title, wrapped to lines that fit its width (about 0.6 em per character).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    title : str

    Returns
    -------
    matplotlib.text.Text
    """
    width_pt = fig.get_figwidth() * 72.0
    fontsize = 10.0
    chars = max(20, int(width_pt / (0.6 * fontsize)))
    return fig.suptitle(textwrap.fill(title, chars), fontsize=fontsize)
